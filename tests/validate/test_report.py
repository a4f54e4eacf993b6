"""The validation report on a few cheap experiments (fast tier).

The whole quick validation takes about 3 minutes and lives in the slow tier (``test_quick.py``); here five
experiments (24 claims, a few seconds of renders) go through the same loop, report writer and figures, and
their verdicts are checked against values derived by hand.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from imageform.validate import experiments, registry
from imageform.validate.claims import Outcome, claim
from imageform.validate.report import validate

CHEAP = ["pinhole_illuminance", "pinhole_falloff", "lens_focal_plane", "lens_illuminance", "lens_falloff"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The report of the cheap experiments; the notes' ray diagrams (drawn from the model, no data) are left to
    ``test_figures_command``, which draws every figure."""
    from imageform.figures import raydiagrams

    folder = tmp_path_factory.mktemp("validation")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(raydiagrams, "draw_all", lambda folder, claims=None: {})
        return validate(quick=True, folder=folder, only=CHEAP, progress=None), folder


def rows(report):
    return {c["id"]: c for c in report[0]["checks"]}


def strict_json(path):
    def refuse(name):
        raise ValueError(f"{path}: {name} is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def test_verdicts(report):
    statuses = {k: c["status"] for k, c in rows(report).items()}
    assert "failed" not in statuses.values()
    assert {k for k, s in statuses.items() if s == "erratum"} == {"eq9", "eq29a", "eq30a"}
    assert {"eq7", "eq27_f1.4", "eq27_f2.8", "eq28_f2.8", "eq16", "example6", "eq29b", "eq30b",
            "falloff_wide_aperture"} <= {k for k, s in statuses.items() if s == "approximation"}
    assert {"eq6a", "eq6b", "eq6c", "eq10", "eq11", "eq12", "eq13", "example1", "example5"} <= {
        k for k, s in statuses.items() if s == "confirmed"}


def test_approximations_against_hand_derivations(report):
    """Paraxial over exact illuminance is 1 + tan^2(alpha), tan(alpha) = D / (2 S_I): eq. (7) d = 10 mm at
    S_I = 25 mm; eq. (27) a 50 mm lens focused at 1 m (S_I = 50000/950 mm). Eq. (16)'s printed N^2 law gives
    (8 / 1.4)^2 for the f/1.4 over f/8 illuminance."""
    c = rows(report)
    s_i = 50.0 * 1000.0 / 950.0
    golden = {"eq7": 0.04, "eq27_f2.8": (50.0 / 2.8 / (2 * s_i)) ** 2, "eq27_f1.4": (50.0 / 1.4 / (2 * s_i)) ** 2}
    for key, tan2 in golden.items():
        assert c[key]["printed_value"] / c[key]["predicted"] - 1 == pytest.approx(tan2, rel=1e-9), key
    assert c["eq16"]["printed_value"] == pytest.approx((8 / 1.4) ** 2, rel=1e-12)
    # the measured error of a printed form: (printed - measured) / measured
    for key in ("eq7", "eq16", "example6"):
        row = c[key]
        assert row["approximation_error"] == pytest.approx((row["printed_value"] - row["measured"])
                                                           / row["measured"], rel=1e-12)
    assert c["example6"]["printed_value"] == 15.9


def test_errata_against_hand_derivations(report):
    """The printed cos^3 laws (eqs. 9, 29a, 30a) predict a fitted exponent of 3, the renders measure about 4
    (a Lambertian wall). The film's pixel averaging moves a fitted exponent by less than 0.005; through the
    f/16 lens the aperture's finite view factor moves it further (measured 3.994), so the golden 4 is checked
    on the pinhole."""
    c = rows(report)
    for key in ("eq9", "eq29a", "eq30a"):
        assert abs(c[key]["printed_value"] - 3.0) <= 0.005, key
        assert c[key]["measured"] > 3.99, key
        assert abs(c[key]["measured"] - c[key]["printed_value"]) > 10 * c[key]["tolerance"], key
    assert abs(c["eq9"]["measured"] - 4.0) <= 0.005 + c["eq9"]["tolerance"]


def test_one_k_for_the_run(report):
    result, _ = report
    ks = {c["k"] for c in result["checks"]}
    assert len(ks) == 1 and result["summary"]["k"] == ks.pop()
    assert result["summary"]["claims"] == 24 and result["summary"]["skipped"] == 0


def test_report_files(report):
    result, folder = report
    data = strict_json(folder / "report.json")
    assert data["checks"] == json.loads(json.dumps(result["checks"]))
    assert {"id", "title", "status", "predicted", "measured", "unit", "tolerance", "stderr", "as_printed",
            "correct", "printed_value", "evidence", "evidence_note", "figure"} <= set(data["checks"][0])
    strict_json(folder / "figure_data.json")
    text = (folder / "report.md").read_text()
    assert "| `eq7` |" in text and "24 claims on" in text and "**erratum**" in text
    for name in ("falloff", "illuminance_f_number"):
        assert (folder / "figures" / f"{name}.png").is_file() and (folder / "figures" / f"{name}.pdf").is_file()
    assert rows(report)["eq29b"]["figure"] == "figures/falloff.png"


def test_each_rows_figure_shows_it(report, tmp_path):
    """The measured figures redrawn from the run's series and rows (falloff, illuminance against f-number): each
    row's figure read that row, the experiments declare the figures that read their claims, and a claim no figure
    reads (eq7: no figure draws the pinhole's on-axis illuminance) has none."""
    from imageform.validate.report import draw_figures

    result, folder = report
    rows = [SimpleNamespace(figure="", **{k: c[k] for k in ("id", "title", "measured", "stderr", "predicted", "unit",
                                                               "status")}) for c in result["checks"]]
    with pytest.MonkeyPatch.context() as patch:
        from imageform.figures import raydiagrams

        patch.setattr(raydiagrams, "draw_all", lambda folder, claims=None: {})
        shown = draw_figures(rows, json.loads((folder / "figure_data.json").read_text()), tmp_path)
    assert set(shown) == {"falloff", "illuminance_f_number"}
    assert {"eq9", "eq10", "eq29a", "eq29b", "eq30a", "eq30b", "falloff_wide_aperture"} == set(shown["falloff"])
    for r in rows:
        if r.figure:
            assert r.id in shown[Path(r.figure).stem], (r.id, r.figure)
    assert registry.check_figures(shown, experiments.planned(quick=True, only=CHEAP)) == []
    assert rows[[r.id for r in rows].index("eq7")].figure == ""


@pytest.mark.slow    # every figure of the report drawn (the fast tier's budget)
def test_figures_command(report, tmp_path):
    from imageform.cli import main

    _, folder = report
    out = tmp_path / "figures"
    assert main(["figures", "--output", str(out), "--data", str(folder / "figure_data.json")]) == 0
    names = {p.stem for p in out.glob("*.png")}
    assert {"falloff", "illuminance_f_number", "figure03", "figure10", "figure19"} <= names
    assert len(list(out.glob("*.pdf"))) == len(names)


# --------------------------------------------------------------------------- skipped experiments
def confirmed_experiment(settings):
    """A stand-in experiment with one confirmed claim."""
    return Outcome([claim("stand_in", "a claim", measured=1.0, stderr=0.01, predicted=1.0, unit="")])


def needs_opencv(settings):
    """A stand-in calibration that needs OpenCV."""
    raise ModuleNotFoundError("No module named 'cv2'", name="cv2")


def needs_numpy_typo(settings):
    raise ModuleNotFoundError("No module named 'nunpy'", name="nunpy")


def stand_ins(monkeypatch, *functions):
    """Replace the registry by the stand-in experiments (``stand_in`` declared as the one claim of the first)."""
    monkeypatch.setattr(registry, "EXPERIMENTS", {})
    for k, function in enumerate(functions):
        registry.experiment(claims=("stand_in",) if k == 0 else ())(function)


def test_a_missing_optional_module_skips_its_experiment(monkeypatch, tmp_path):
    from imageform.cli import main
    from imageform.figures import raydiagrams

    stand_ins(monkeypatch, confirmed_experiment, needs_opencv)
    monkeypatch.setattr(raydiagrams, "draw_all", lambda folder, claims=None: {})
    assert main(["validate", "--quick", "--output", str(tmp_path)]) == 0
    data = strict_json(tmp_path / "report.json")
    by_id = {c["id"]: c for c in data["checks"]}
    assert by_id["stand_in"]["status"] == "confirmed"
    skipped = by_id["needs_opencv"]
    assert skipped["status"] == "skipped" and "opencv-python-headless" in skipped["evidence_note"]
    assert skipped["measured"] is None and skipped["title"] == "A stand-in calibration that needs OpenCV."
    assert data["summary"]["claims"] == 1 and data["summary"]["skipped"] == 1
    # one judged claim: k is the t quantile of one check (t_15, two-sided 99 %: 2.946713, tables)
    assert math.isclose(by_id["stand_in"]["k"], 2.946713, abs_tol=1e-6)
    text = (tmp_path / "report.md").read_text()
    assert "| `needs_opencv` |" in text and "**skipped**: needs OpenCV" in text and "1 experiments skipped" in text


def test_any_other_missing_module_is_an_error(monkeypatch):
    stand_ins(monkeypatch, confirmed_experiment, needs_numpy_typo)
    with pytest.raises(ModuleNotFoundError, match="nunpy"):
        experiments.run_all(quick=True, progress=None)
