"""The quick validation: every claim of the notes checked by a render (slow tier: ``make validate``).

Runs `imageform validate --quick` once (about 3 minutes on 2 cores) and asserts its checks. The fast tier
runs the report machinery on a few cheap experiments instead (``test_report.py``).
"""

import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from imageform.validate import experiments, registry
from imageform.validate.report import draw_figures, validate

pytestmark = pytest.mark.slow

EXPECTED_ERRATA = {"offaxis_blur_shape", "eq9", "eq14", "eq17", "eq17_edge", "eq18b", "eq19a_near", "eq19a_far", "eq21",
                   "eq22b",
                   "eq23c", "eq25e", "eq26a", "eq26b", "eq26c", "eq29a", "eq30a"}
EXPECTED_APPROXIMATIONS = {"eq7", "eq29b", "eq30b", "eq18a_near", "eq18a_far", "eq27_f2.8", "eq28_f2.8", "example3",
                           "example6",
                           "falloff_wide_aperture"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("validation")
    result = validate(quick=True, folder=folder, progress=None)
    return result, folder


def checks(report):
    return {c["id"]: c for c in report[0]["checks"]}


def test_nothing_failed(report):
    failed = {k: (c["measured"], c["predicted"], c["tolerance"]) for k, c in checks(report).items()
              if c["status"] == "failed"}
    assert not failed


def test_nothing_skipped(report):
    """The tests run with the test extra installed: every outside reference is there, so a skipped row here
    is coverage lost, never a pass."""
    assert not {k: c["evidence_note"] for k, c in checks(report).items() if c["status"] == "skipped"}


def test_every_equation_and_example(report):
    ids = set(checks(report))
    for n in range(1, 36):
        assert any(re.fullmatch(fr"eq{n}[a-z]?(_.*)?", i) for i in ids), f"equation {n} has no check"
    for n in range(1, 7):
        assert f"example{n}" in ids


def test_prose_claims(report):
    ids = set(checks(report))
    for claim in ("offaxis_blur_shape", "pinhole_blur_slow", "lateral_shift_distortion_free",
                  "similar_parallel_planes", "lines_map_to_lines", "tilted_not_similar", "skew_rays_focused",
                  "compound_thick_equivalent", "scheimpflug", "compound_focal_length", "thick_lens_positive",
                  "thick_lens_crossed", "thick_lens_crossed_sharp", "thick_lens_positive_sharp", "eq17_edge",
                  "dof_band"):
        assert claim in ids


def test_errata_found(report):
    statuses = {k: c["status"] for k, c in checks(report).items()}
    assert {k for k in EXPECTED_ERRATA if statuses.get(k) != "erratum"} == set()
    assert {k for k, s in statuses.items() if s == "erratum"} == EXPECTED_ERRATA


def test_approximations_measured(report):
    statuses = checks(report)
    for k in EXPECTED_APPROXIMATIONS:
        assert statuses[k]["status"] == "approximation", k
        assert statuses[k]["approximation_error"] is not None
    # golden values, derived by hand: the paraxial illuminance pi L D^2 / (4 S_I^2) over the exact
    # pi L sin^2(alpha) is 1 + tan^2(alpha), tan(alpha) = D / (2 S_I). Eq. (7): d = 10 mm, S_I = 25 mm;
    # eq. (27): a 50 mm lens focused at 1 m (S_I = 50000/950 mm) at f/2.8 and f/1.4. The printed value over
    # the model's must be that ratio (both are formulas: to rounding), and the measured error of the printed
    # form must be it within the measurement's relative bound
    s_i = 50.0 * 1000.0 / 950.0
    golden = {"eq7": (10.0 / 50.0) ** 2, "eq27_f2.8": (50.0 / 2.8 / (2 * s_i)) ** 2,
              "eq27_f1.4": (50.0 / 1.4 / (2 * s_i)) ** 2}
    assert golden["eq27_f1.4"] == pytest.approx(0.115115, abs=1e-6)
    for k, expected in golden.items():
        c = statuses[k]
        assert c["printed_value"] / c["predicted"] - 1 == pytest.approx(expected, rel=1e-9), k
        relative_bound = (c["k"] * c["stderr"] + c["model_error"]) / c["measured"] * (1 + expected) * 1.001
        assert abs(c["approximation_error"] - expected) <= relative_bound, (k, c["approximation_error"], expected)


# The printed forms' predictions, derived by hand from the printed formulas (value, allowed difference, why):
# the measured printed value must be this number, and far (> 10 bounds) from what the render measures
GOLDEN_PRINTED = {
    "eq14": (1 / 3, 1e-12, "f/(S_O - f) with f = 25 mm, S_O = 100 mm: +1/3 (the image is inverted: -1/3)"),
    "eq25e": (37.5, 1e-9, "S_O = -150 mm (the hinge height) in 1/S_I = 1/f - 1/S_O, f = 50 mm: 37.5 mm"),
    "eq17": (0.0, 0.0, "the printed sign puts the film where the image is sharp: no blur"),
    "eq17_edge": (0.0, 0.0, "as eq17, measured on an edge"),
    "eq9": (3.0, 0.005, "the printed cos^3 law; pixel averaging of the film moves the fitted exponent < 0.005"),
    "eq29a": (3.0, 0.005, "as eq9, through a lens"),
    "eq30a": (3.0, 0.005, "as eq9, through a lens"),
    "offaxis_blur_shape": (0.8660254, 0.001, "minor/major = cos(30 deg) of the printed ellipse"),
    "eq21": (2.7778, 0.02, "the printed map's film at 44.444 mm: the geometric blur circle, 2.7778 mm"),
    "eq22b": (2.7778, 0.02, "as eq21"),
}
GOLDEN_MEASURED = {
    "eq14": (-1 / 3, "a source 3 mm right at 100 mm images 1 mm left of the axis (f = 25 mm)"),
    "eq25e": (1500 / 29, "the axial point at 1500 mm: 1/S_I = 1/50 - 1/1500"),
}


def test_errata_carry_evidence(report):
    """A render erratum measures the printed form's prediction of the same quantity, which must be the number
    derived by hand from the printed formula, and decisively far from the measurement; a derivation says why
    there is nothing to render. No erratum rests on a missing number."""
    rows = checks(report)
    for c in rows.values():
        assert c["evidence"] in ("render", "derivation", "outside"), c["id"]
        if c["evidence"] == "outside":
            assert c["id"].startswith("lens_") and c["status"] == "confirmed", c["id"]
        if c["status"] == "erratum" and c["evidence"] == "derivation":
            assert c["printed_value"] is None and c["correct"] and c["evidence_note"], c["id"]
    for key, (printed, allowed, why) in GOLDEN_PRINTED.items():
        c = rows[key]
        assert c["status"] == "erratum" and c["evidence"] == "render", key
        assert abs(c["printed_value"] - printed) <= allowed, (key, c["printed_value"], why)
        assert abs(c["measured"] - c["printed_value"]) > 10 * c["tolerance"], (key, "not decisive")
    for key, (value, why) in GOLDEN_MEASURED.items():
        c = rows[key]
        assert abs(c["measured"] - value) <= c["k"] * c["stderr"] + c["model_error"], (key, c["measured"], why)
    # the printed half-width of eq. (18b) is |M| = 0.1 times the first-order one (eq. 18a's printed value)
    assert rows["eq18b"]["printed_value"] == pytest.approx(0.1 * rows["eq18a_near"]["printed_value"], rel=1e-9)
    derivations = {k for k, c in checks(report).items() if c["evidence"] == "derivation"}
    assert derivations == {"eq19a_near", "eq19a_far", "eq23c", "eq26a", "eq26b", "eq26c"}


def test_real_lens_rows(report):
    """The real-lens rows of the report: first order against optiland on four prescriptions, and the renders
    against the lens models; the cos^4 law is an approximation for the double Gauss (its rims vignette: at 19 mm
    the film gets less than 40 % of what cos^4 says)."""
    ids = checks(report)
    for key in ("dgauss50", "telephoto250", "fisheye10", "achromat100"):
        row = ids[f"lens_first_order_{key}"]
        assert row["evidence"] == "outside" and row["measured"] < 1e-9
    for name in ("lens_best_focus_dgauss50", "lens_image_height_dgauss50", "lens_spot_rms_dgauss50_0deg",
                 "lens_spot_rms_dgauss50_10deg_optiland", "lens_flux_dgauss50", "lens_distortion_fisheye10_70deg",
                 "lens_longitudinal_colour_nbk7", "lens_thick_equivalent_dgauss50", "lens_calibration_k1_dgauss50"):
        assert ids[name]["status"] == "confirmed", name
    ri = ids["lens_relative_illumination_dgauss50_19mm"]
    assert ri["status"] == "approximation" and ri["measured"] < 0.4 * ri["printed_value"]
    assert ids["lens_calibration_k1_dgauss50"]["measured"] < 0        # barrel distortion


def test_measurements_counted_apart(report):
    result, folder = report
    summary = result["summary"]
    judged = [c for c in result["checks"] if c["status"] != "skipped"]
    assert summary["claims"] == len(judged) and summary["skipped"] == len(result["checks"]) - len(judged)
    assert summary["measurements"] == len({c["measurement"] for c in judged})
    # eq1-eq3 rest on one centroid; Example 4's construction steps on one worst excess variance
    ids = checks(report)
    assert ids["eq1"]["measurement"] == ids["eq2"]["measurement"] == ids["eq3"]["measurement"]
    assert ids["eq25a"]["measurement"] == ids["eq24a"]["measurement"]
    assert ids["eq25e"]["measurement"] != ids["eq25a"]["measurement"]
    assert summary["measurements"] < summary["claims"]
    assert "claims on" in (folder / "report.md").read_text()


def test_report_files(report):
    result, folder = report
    data = json.loads((folder / "report.json").read_text())
    assert data["checks"] and {"id", "title", "status", "predicted", "measured", "unit", "tolerance", "stderr",
                               "as_printed", "correct", "printed_value", "evidence",
                               "evidence_note"} <= set(data["checks"][0])
    text = (folder / "report.md").read_text()
    assert "| `eq5` |" in text
    figures = {p.stem for p in (folder / "figures").glob("*.png")}
    for name in ("falloff", "blur_vs_distance", "depth_of_field", "illuminance_f_number", "scheimpflug_sharpness",
                 "compound_focal_length", "figure03", "figure04", "figure07", "figure09", "figure10", "figure11",
                 "figure12", "figure13", "figure15", "figure19"):
        assert name in figures, name
        assert (folder / "figures" / f"{name}.pdf").is_file()


def test_figures_command(report, tmp_path):
    from imageform.cli import main

    _, folder = report
    out = tmp_path / "figures"
    assert main(["figures", "--output", str(out), "--data", str(folder / "figure_data.json")]) == 0
    names = {p.stem for p in out.glob("*.png")}
    assert {"falloff", "depth_of_field", "figure19", "scheimpflug_sharpness"} <= names
    assert len(list(out.glob("*.pdf"))) == len(names)


def test_each_claims_figure_shows_it(report, tmp_path):
    """The figures redrawn from the run's series and rows: each row's figure is among the claims that figure read,
    the experiments' declared figures agree with what the figures read, and the run's claims are the declared
    ones, in order."""
    result, folder = report
    rows = [SimpleNamespace(figure="", **{k: c[k] for k in ("id", "title", "measured", "stderr", "predicted", "unit",
                                                               "status")}) for c in result["checks"]]
    shown = draw_figures(rows, json.loads((folder / "figure_data.json").read_text()), tmp_path)
    for c in result["checks"]:
        if c["figure"]:
            assert c["id"] in shown[Path(c["figure"]).stem], (c["id"], c["figure"])
    assert [r.figure for r in rows] == [c["figure"] for c in result["checks"]]
    assert registry.check_figures(shown, experiments.planned(quick=True)) == []
    assert [c["id"] for c in result["checks"]] == registry.claim_ids(quick=True, topics=experiments.TOPICS)
