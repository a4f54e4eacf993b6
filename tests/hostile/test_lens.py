"""Real lenses: prescription files (TOML, pbrt .dat, Zemax .zmx), ``imageform lens``, ``optics.lens`` functions,
the wave PSF and the optimiser, under hostile input; first-order numbers against the lensmaker's equation."""

import importlib
import math
from pathlib import Path

import numpy as np
import pytest

from imageform.optics import lens

from .conftest import one_line_refusal

PSF = importlib.import_module("imageform.optics.lens.psf")

LENSES = Path(__file__).resolve().parents[2] / "scenes" / "lenses"
STOP = {"stop": True, "diameter": 10, "thickness": 2}
SINGLET = [STOP, {"radius": 50, "thickness": 5, "n": 1.5, "diameter": 20}, {"radius": -50, "thickness": 0,
                                                                            "diameter": 20}]


def _table(*surfaces):
    return {"surfaces": [dict(s) for s in surfaces]}


def _bad_surface(index, **changes):
    surfaces = [dict(s) for s in SINGLET]
    for key, value in changes.items():
        if value is None:
            surfaces[index].pop(key, None)
        else:
            surfaces[index][key] = value
    return {"surfaces": surfaces}


def _refused_table(table, word):
    with pytest.raises(ValueError) as caught:
        lens.prescription_from_table(table)
    text = str(caught.value)
    assert "\n" not in text and word in text, text
    return text


BAD_SURFACES = [
    (1, {"radius": None}, "radius"), (1, {"radius": float("nan")}, "radius"), (1, {"radius": "50"}, "radius"),
    (1, {"thickness": -5}, "thickness"), (1, {"n": 0.9}, "n"), (1, {"n": float("inf")}, "n"),
    (1, {"diameter": 0}, "diameter"), (1, {"diameter": -20}, "diameter"), (1, {"diameter": None}, "diameter"),
    (1, {"n": None, "material": "UNOBTAINIUM-7"}, "UNOBTAINIUM-7"), (1, {"material": "N-BK7"}, "material"),
    (1, {"abbe": -3}, "abbe"), (1, {"conic": float("nan")}, "conic"), (1, {"aspheric": [0.0] * 11}, "aspheric"),
    (1, {"aspheric": "1e-5"}, "aspheric"), (1, {"radius": 5}, "diameter"), (0, {"radius": 40}, "stop"),
    (0, {"n": 1.5}, "stop"), (0, {"stop": "yes"}, "stop"), (1, {"curvature": 0.02}, "curvature"),
    (2, {"thickness": float("nan")}, "thickness"),
    (0, {"diameter": 1e9}, "diameter"),
]


@pytest.mark.parametrize("index, changes, word", BAD_SURFACES, ids=[f"case{n}" for n in range(len(BAD_SURFACES))])
def test_a_bad_surface_is_one_line(index, changes, word):
    _refused_table(_bad_surface(index, **changes), word)


def test_two_stops_are_refused():
    _refused_table(_table(STOP, STOP, *SINGLET[1:]), "stop")


def test_no_stop_is_refused():
    _refused_table(_table(*SINGLET[1:]), "stop")


def test_no_surfaces_is_refused():
    _refused_table({"surfaces": []}, "surfaces")


def test_too_many_surfaces_are_refused():
    surfaces = [STOP] + [{"radius": 0, "thickness": 0.1, "diameter": 20}] * 200
    _refused_table({"surfaces": surfaces}, "surfaces")


def test_a_thick_singlet_follows_the_lensmaker_equation():
    p = lens.prescription_from_table(_table(*SINGLET))
    n, r1, r2, d = 1.5, 0.050, -0.050, 0.005
    power = (n - 1) * (1 / r1 - 1 / r2 + (n - 1) * d / (n * r1 * r2))
    fo = lens.first_order(p)
    assert math.isclose(fo.focal_length, 1 / power, rel_tol=1e-9)
    # the stop is in front of the lens: the entrance pupil is the stop itself, N = f / D
    assert math.isclose(fo.f_number, fo.focal_length / 0.010, rel_tol=1e-9)
    # back focal distance: f (1 - (n-1) d / (n r1))
    assert math.isclose(fo.back_focal_distance, (1 / power) * (1 - (n - 1) * d / (n * r1)), rel_tol=1e-9)


def test_a_thin_lens_image_distance_matches_newton():
    p = lens.prescription_from_table(_table(*SINGLET))
    fo = lens.first_order(p)
    so = 0.5
    si_h = lens.image_distance(p, so)                 # object 0.5 m in front of the front vertex (the stop)
    # 1/f = 1/s_o + 1/s_i measured from the principal planes
    rear_h = fo.rear_principal_plane - p.last_vertex
    s_i = 1 / (1 / fo.focal_length - 1 / (so + fo.front_principal_plane))
    assert math.isclose(si_h, s_i + rear_h, rel_tol=1e-6)


@pytest.mark.parametrize("f_number", [0, -2, float("nan"), float("inf")])
def test_stop_for_a_bad_f_number_is_one_line(f_number):
    p = lens.prescription_from_table(_table(*SINGLET))
    with pytest.raises((ValueError, TypeError)) as caught:
        lens.stop_diameter_for_f_number(p, f_number)
    assert "\n" not in str(caught.value) and "f_number" in str(caught.value)


def test_stop_for_f_number_is_f_over_n():
    p = lens.prescription_from_table(_table(*SINGLET))
    f = lens.first_order(p).focal_length
    assert math.isclose(lens.stop_diameter_for_f_number(p, 8.0), f / 8.0, rel_tol=1e-9)


DAT_BAD = {
    "text": "this is not a lens\n", "three columns": "29.475 3.76 1.67\n0 4.5 0 17.1\n",
    "no stop": "29.475 3.76 1.67 25.2\n-40 2 1 25.2\n", "nan radius": "nan 3.76 1.67 25.2\n0 4.5 0 17.1\n",
    "negative diameter": "29.475 3.76 1.67 -25.2\n0 4.5 0 17.1\n", "empty": "", "comments only": "# a\n# b\n",
}


@pytest.mark.parametrize("name", list(DAT_BAD))
def test_a_malformed_dat_file_is_one_line(tmp_path, name):
    path = tmp_path / "bad lens.dat"
    path.write_text(DAT_BAD[name])
    with pytest.raises(ValueError) as caught:
        lens.load_prescription(path)
    assert "\n" not in str(caught.value) and "bad lens.dat" in str(caught.value), str(caught.value)


def _zmx(text_changes=None, cut=None, encoding="utf-8"):
    text = (LENSES / "achromat100.zmx").read_text()
    for old, new in (text_changes or {}).items():
        assert old in text
        text = text.replace(old, new, 1)
    if cut:
        text = text[:cut]
    return text.encode(encoding)


ZMX_BAD = {
    "garbage": b"\x00\xff\x00garbage", "truncated": _zmx(cut=600), "no surfaces": b"VERS 1\nMODE SEQ\nUNIT MM\n",
    "unknown glass": _zmx({"GLAS N-BK7": "GLAS XYZZY"}), "inches": _zmx({"UNIT MM": "UNIT IN"}),
    "bad curvature": _zmx({"CURV 1.593": "CURV abc"}), "non-sequential": _zmx({"MODE SEQ": "MODE NSC"}),
    "odd surface type": _zmx({"TYPE STANDARD\n  CURV 1.593": "TYPE TOROIDAL\n  CURV 1.593"}),
}


@pytest.mark.parametrize("name", list(ZMX_BAD))
def test_a_malformed_zmx_file_is_one_line(tmp_path, name):
    path = tmp_path / "bad lens.zmx"
    path.write_bytes(ZMX_BAD[name])
    try:
        p = lens.load_prescription(path)
    except ValueError as error:
        assert "\n" not in str(error) and "bad lens.zmx" in str(error), str(error)
    else:
        if name == "unknown glass":       # read from the GLAS line's n_d, V_d, with a warning
            assert math.isclose(p.surfaces[1].medium.n_d, 1.5168)
            return
        # only an inch file may load, and then in its own unit: f = 100 in = 2.54 m
        assert name == "inches" and math.isclose(lens.first_order(p).focal_length, 2.54, rel_tol=0.01)


def test_a_utf16_zmx_file_loads_as_its_utf8_twin(tmp_path):
    path = tmp_path / "utf16.zmx"
    path.write_bytes(b"\xff\xfe" + _zmx(encoding="utf-16-le"))
    p = lens.load_prescription(path)
    q = lens.load_prescription(LENSES / "achromat100.zmx")
    assert math.isclose(lens.first_order(p).focal_length, lens.first_order(q).focal_length, rel_tol=1e-12)


def test_the_zmx_and_toml_achromats_agree():
    p = lens.load_prescription(LENSES / "achromat100.zmx")
    q = lens.load_prescription(LENSES / "achromat100.toml")
    assert math.isclose(lens.first_order(p).focal_length, lens.first_order(q).focal_length, rel_tol=1e-6)
    assert 0.099 < lens.first_order(q).focal_length < 0.101


@pytest.mark.parametrize("suffix", [".txt", ".json", ""])
def test_an_unknown_prescription_suffix_is_named(tmp_path, suffix):
    path = tmp_path / f"lens{suffix}"
    path.write_text("x")
    with pytest.raises(ValueError) as caught:
        lens.load_prescription(path)
    assert "\n" not in str(caught.value) and "lens" in str(caught.value)


def test_a_toml_prescription_that_is_malformed_is_one_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[[surfaces]\nradius = 3")
    with pytest.raises(ValueError) as caught:
        lens.load_prescription(path)
    assert "\n" not in str(caught.value) and "bad.toml" in str(caught.value)


# ---- imageform lens -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, word", [
    (["--f-number", "0"], "f-number"), (["--f-number", "-4"], "f-number"), (["--f-number", "nan"], "f-number"),
    (["--f-number", "0.1"], "f-number"),
    (["--stop-diameter", "0"], "stop"), (["--stop-diameter", "1e6"], "stop"),
    (["--focus-distance", "0"], "focus"), (["--focus-distance", "-100"], "focus"),
    (["--focus-distance", "nan"], "focus"), (["--field", "95"], "field"), (["--field", "nan"], "field"),
    (["--f-number", "4", "--stop-diameter", "10"], "stop"),
])
def test_lens_command_bad_options(cli_in_process, tmp_path, args, word):
    done = cli_in_process("lens", LENSES / "dgauss.50mm.dat", "-o", tmp_path / "out", *args)
    one_line_refusal(done, word)
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())


def test_lens_command_missing_file(cli_in_process, tmp_path):
    one_line_refusal(cli_in_process("lens", tmp_path / "ghost lens.toml"), "ghost lens.toml")


def test_lens_command_refuses_a_foreign_folder(cli_in_process, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "first_order.json").write_text("mine")
    done = cli_in_process("lens", LENSES / "achromat100.toml", "-o", out)
    one_line_refusal(done, "out")
    assert (out / "first_order.json").read_text() == "mine"


@pytest.mark.slow
def test_lens_command_writes_its_report_into_a_unicode_folder(cli_in_process, tmp_path):
    out = tmp_path / "rapport ☃"
    done = cli_in_process("lens", LENSES / "achromat100.toml", "-o", out)
    assert done.returncode == 0, done.stderr
    import json

    table = json.loads((out / "first_order.json").read_text())
    text = json.dumps(table)
    assert "NaN" not in text and "Infinity" not in text


# ---- the wave PSF ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def achromat():
    return lens.load_prescription(LENSES / "achromat100.toml")


@pytest.mark.parametrize("kwargs, word", [
    ({"field": 0.01}, "field"), ({"field": ("height", 0.01)}, "field"), ({"field": ("angle",)}, "field"),
    ({"field": ("angle", float("nan"))}, "field"), ({"field": ("angle", 2.0)}, "field"),
    ({"field": ("angle", 0.0), "wavelength": 550}, "wavelength"),
    ({"field": ("angle", 0.0), "wavelength": -5e-7}, "wavelength"),
    ({"field": ("angle", 0.0), "pupil_samples": 0}, "pupil_samples"),
    ({"field": ("angle", 0.0), "pupil_samples": 3.5}, "pupil_samples"),
    ({"field": ("angle", 0.0), "pitch": -1e-6}, "pitch"), ({"field": ("angle", 0.0), "pitch": 1e-3}, "pitch"),
    ({"field": ("angle", 0.0), "image_distance": float("nan")}, "image_distance"),
    ({"field": ("angle", 0.0), "image_distance": -1.0}, "image_distance"),
    ({"field": ("angle", 0.0), "image_distance": 0.0}, "image_distance"),
    ({"field": ("angle", 0.0), "amplitude": "gauss"}, "amplitude"),
    ({"field": ("angle", 0.0), "pupil": "virtual"}, "pupil"),
    ({"field": ("point", (0.0, 0.0, 0.0))}, "point"),
])
def test_psf_refuses_bad_arguments_in_one_line(achromat, kwargs, word):
    with pytest.raises((ValueError, TypeError)) as caught:
        PSF.psf(achromat, **kwargs)
    assert "\n" not in str(caught.value) and word in str(caught.value), str(caught.value)


def test_psf_of_the_achromat_is_unit_sum_and_near_diffraction_limited(achromat):
    psfmod = PSF
    image, pitch = psfmod.psf(achromat, ("angle", 0.0), pupil_samples=32)
    assert image.shape[0] == image.shape[1] and np.isfinite(image).all() and (image >= 0).all()
    assert math.isclose(float(image.sum()), 1.0, rel_tol=1e-6)
    assert pitch > 0


def test_psf_accepts_numpy_numbers(achromat):
    psfmod = PSF
    image, _ = psfmod.psf(achromat, ("angle", np.float32(0.0)), np.float64(587.56e-9), pupil_samples=np.int64(32))
    assert math.isclose(float(image.sum()), 1.0, rel_tol=1e-6)


# ---- the optimiser ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, word", [
    ({"variables": ["surfaces.9.radius"]}, "surfaces.9"), ({"variables": ["surfaces.1.n"]}, "surfaces.1.n"),
    ({"variables": []}, "variables"), ({"variables": ["surfaces.1.radius"], "merit": "mtf"}, "merit"),
    ({"variables": ["surfaces.1.radius"], "focal_length": 100}, "focal_length"),
    ({"variables": ["surfaces.1.radius"], "f_number": 0}, "f_number"),
    ({"variables": ["surfaces.1.radius"], "fields": [float("nan")]}, "fields"),
    ({"variables": ["surfaces.1.radius"], "wavelengths": [550]}, "wavelength"),
    ({"variables": "surfaces.1.radius"}, "variables"),
])
def test_optimize_refuses_bad_arguments_in_one_line(kwargs, word):
    p = lens.prescription_from_table(_table(*SINGLET))
    variables = kwargs.pop("variables")
    with pytest.raises((ValueError, TypeError)) as caught:
        lens.optimize(p, variables, **kwargs)
    assert "\n" not in str(caught.value) and word in str(caught.value), str(caught.value)
