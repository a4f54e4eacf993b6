"""``imageform simulate`` / ``imf.simulate``: pictures and RGB-D through the camera.

Fast tests: every option and every error path (one line naming the parameter, before any render), the
sRGB decoding against the standard's own values, the default distance and width. Small renders: the picture
lands upright and fills the film at the predicted illuminance; an RGB-D step blurs each side by its own
depth's blur circle.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import imageform as imf
from imageform.cli import main
from imageform.isp.pipeline import decode_srgb
from imageform.measure import line_spread_variance
from imageform.optics import depth_of_field, thin_lens
from imageform.procedures import simulate as sim
from imageform.validate.bounds import k_factor

CAMERA = """
[render]
spp = 16
[camera]
type = "thin_lens"
position = [0, 0, 0]
look_at = [0, 0, 1000]
up = [0, 1, 0]
focal_length = 50
f_number = 8
focus_distance = 1000
[camera.film]
width = 12
height = 8
pixels = [24, 16]
"""


def _png(path, array):
    import cv2

    data = np.asarray(array)
    if data.ndim == 3:
        data = data[..., ::-1]           # RGB -> OpenCV's BGR
    assert cv2.imwrite(str(path), data)
    return path


def _exr(path, planes: dict):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in planes.items()}).write(str(path))
    return path


@pytest.fixture()
def camera(tmp_path):
    path = tmp_path / "camera.toml"
    path.write_text(CAMERA)
    return path


@pytest.fixture()
def picture(tmp_path):
    return _png(tmp_path / "pic.png", np.full((16, 24), 255, np.uint8))


# ---------------------------------------------------------------------------------------------- decoding
def test_srgb_decoding_matches_the_standard():
    # IEC 61966-2-1: the breakpoint 0.04045 decodes to 0.0031308; 8-bit 128 to 0.2158605 (published tables)
    values = decode_srgb(np.array([0.0, 0.04045, 128 / 255, 1.0]))
    assert values == pytest.approx([0.0, 0.0031308, 0.2158605, 1.0], abs=2e-7)


def test_8_and_16_bit_pngs_decode_to_the_same_linear_values(tmp_path):
    eight = _png(tmp_path / "a.png", np.array([[0, 128, 255]], np.uint8))
    sixteen = _png(tmp_path / "b.png", np.array([[0, 128 * 257, 65535]], np.uint16))
    a, colour = sim.read_picture(eight)
    b, _ = sim.read_picture(sixteen)
    assert not colour and a.shape == (1, 3, 3)
    assert a[0, :, 0] == pytest.approx([0, 0.2158605, 1], abs=2e-7) and b == pytest.approx(a, abs=1e-6)


def test_colour_png_keeps_rgb_order(tmp_path):
    path = _png(tmp_path / "c.png", np.array([[[255, 0, 0], [0, 0, 255]]], np.uint8))
    values, colour = sim.read_picture(path)
    assert colour and values[0, 0].tolist() == [1, 0, 0] and values[0, 1].tolist() == [0, 0, 1]


def test_16_bit_tiff_and_jpeg_decode(tmp_path):
    import cv2
    import tifffile

    tiff = tmp_path / "t.tiff"
    tifffile.imwrite(tiff, np.array([[0, 32896, 65535]], np.uint16))
    assert sim.read_picture(tiff)[0][0, :, 0] == pytest.approx([0, 0.2158605, 1], abs=1e-5)
    jpeg = tmp_path / "j.jpg"
    assert cv2.imwrite(str(jpeg), np.full((8, 8), 128, np.uint8))
    assert sim.read_picture(jpeg)[0] == pytest.approx(0.2158605, abs=1e-6)   # a flat JPEG decodes exactly


def test_exr_picture_with_nan_is_refused(tmp_path):
    y = np.array([[0.5, np.nan]])
    with pytest.raises(ValueError, match=r"^picture = .* is invalid: pixel \(row 0, column 1\) is \[nan, nan, nan\]; "
                                         "values must be finite and >= 0$"):
        sim.read_picture(_exr(tmp_path / "n.exr", {"Y": y}))


def test_exr_picture_is_linear(tmp_path):
    r = np.array([[0.5, 2.0]])
    path = _exr(tmp_path / "p.exr", {"R": r, "G": r / 2, "B": r / 4})
    values, colour = sim.read_picture(path)
    assert colour and values[0, 1].tolist() == [2.0, 1.0, 0.5]


# ---------------------------------------------------------------------------------------------- errors
def _error(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("name, content, expected", [
    ("pic.gif", b"GIF89a", "unknown format '.gif'"),
    ("pic.png", b"not a png", "not a PNG picture that can be read"),
    ("pic.exr", b"not an exr", "not an OpenEXR file that can be read"),
])
def test_bad_pictures_are_refused_before_work(tmp_path, camera, capsys, name, content, expected):
    path = tmp_path / name
    path.write_bytes(content)
    line = _error(capsys, ["simulate", str(path), "--camera", str(camera), "-o", str(tmp_path / "o.exr")])
    assert f"picture = {str(path)!r} is invalid" in line and expected in line
    assert not (tmp_path / "o.exr").exists()


def test_missing_picture_is_refused(tmp_path, camera, capsys):
    line = _error(capsys, ["simulate", str(tmp_path / "none.png"), "--camera", str(camera)])
    assert "picture = " in line and "not a file" in line


@pytest.mark.parametrize("option, value, expected", [
    ("--distance", "-5", "distance = -5.0 is out of range: must be finite and > 0 (mm)"),
    ("--distance", "inf", "distance = inf is out of range"),
    ("--width", "0", "width = 0.0 is out of range: must be finite and > 0 (mm)"),
    ("--luminance", "nan", "luminance = nan is out of range"),
    ("--luminance", "-1", "luminance = -1.0 is out of range"),
    ("--depth-scale", "-2", "depth_scale = -2.0 is out of range: must be finite and > 0 (mm per count)"),
])
def test_bad_numbers_are_refused(tmp_path, camera, picture, capsys, option, value, expected):
    line = _error(capsys, ["simulate", str(picture), "--camera", str(camera), option, value,
                           "-o", str(tmp_path / "o.exr")])
    assert expected in line
    assert not (tmp_path / "o.exr").exists()


def test_isp_needs_a_sensor_and_is_refused_before_the_render(tmp_path, camera, picture, capsys):
    line = _error(capsys, ["simulate", str(picture), "--camera", str(camera), "--isp", str(tmp_path / "x.png"),
                           "-o", str(tmp_path / "o.exr")])
    assert "isp needs a [sensor] table" in line
    assert not (tmp_path / "o.exr").exists()
    line = _error(capsys, ["simulate", str(picture), "--camera", str(camera), "--isp", str(tmp_path / "x.bmp"),
                           "-o", str(tmp_path / "o.exr")])
    assert "--isp" in line and "must end in" in line


def test_pinhole_needs_a_distance(tmp_path, picture):
    camera = {"camera": {"type": "pinhole", "position": [0, 0, 0], "look_at": [0, 0, 1], "up": [0, 1, 0],
                         "aperture_diameter": 0.1, "image_distance": 50,
                         "film": {"width": 12, "height": 8, "pixels": [24, 16]}}}
    with pytest.raises(ValueError, match=r"^distance is missing: a pinhole camera has no focus distance"):
        sim.simulate_scene(picture, camera)
    scene, _ = sim.simulate_scene(picture, camera, distance=500)
    # fills the film: width = film width * S_O / S_I = 12 * 500 / 50
    assert scene.objects[-1].size[0] == pytest.approx(0.120, rel=1e-12)


@pytest.mark.parametrize("shape, depth, scale, expected", [
    ((8, 24), 1000.0, None, "8 pixels; must match the picture's 24 x 16"),
    ((16, 24), -1.0, None, "has depth -1.0 mm; depths must be finite and > 0"),
    ((16, 24), np.nan, None, "has depth nan mm"),
    ((16, 24), 0.0, None, "has depth 0.0 mm"),
    ((16, 24), 1000.0, 1.0, "depth_scale = 1.0 is invalid: an EXR depth map is in mm already"),
])
def test_bad_depth_maps(tmp_path, camera, picture, shape, depth, scale, expected):
    values = np.full(shape, 1000.0)
    values[3, 5] = depth
    path = _exr(tmp_path / "d.exr", {"Z": values})
    with pytest.raises(ValueError, match=r"^depth(_scale)? = ") as info:
        sim.simulate_scene(picture, camera, depth=path, depth_scale=scale)
    assert expected in str(info.value) and "\n" not in str(info.value)


def test_png_depth_needs_16_bits_and_a_scale(tmp_path, camera, picture):
    eight = _png(tmp_path / "d8.png", np.full((16, 24), 100, np.uint8))
    with pytest.raises(ValueError, match="must be one 16-bit channel"):
        sim.simulate_scene(picture, camera, depth=eight, depth_scale=1.0)
    sixteen = _png(tmp_path / "d16.png", np.full((16, 24), 500, np.uint16))
    with pytest.raises(ValueError, match="^depth_scale is missing"):
        sim.simulate_scene(picture, camera, depth=sixteen)
    scene, _ = sim.simulate_scene(picture, camera, depth=sixteen, depth_scale=2.0)
    assert scene.objects[-1].depths == pytest.approx(np.full((16, 24), 1.0))       # 500 counts x 2 mm


def test_memory_is_estimated_before_work(monkeypatch, camera, picture):
    monkeypatch.setattr(sim, "available_memory", lambda: 1000.0)
    with pytest.raises(ValueError, match=r"is out of range: 24 x 16 pixels need about .* GB \(80 bytes per pixel"):
        sim.simulate_scene(picture, camera)


def test_defaults_focus_distance_and_the_width_that_fills_the_film(camera, picture):
    scene, colour = sim.simulate_scene(picture, camera)
    spec = scene.objects[-1]
    assert not colour
    # thin lens f = 50 focused at 1000 mm: S_I = 1 / (1/50 - 1/1000); width = 12 mm * 1000 / S_I = 228 mm
    assert spec.center == pytest.approx((0, 0, 1.0)) and spec.size == pytest.approx((0.228, 0.152), rel=1e-12)
    assert scene.input_files[-1] == picture


# ---------------------------------------------------------------------------------------------- renders
def test_picture_lands_upright_at_the_predicted_illuminance(tmp_path, camera):
    """White top-left quadrant, red bottom-right: where they land, and the illuminance of the white."""
    pic = np.zeros((16, 24, 3), np.uint8)
    pic[:8, :12] = 255
    pic[8:, 12:, 0] = 255
    path = _png(tmp_path / "q.png", pic)
    scene, colour = sim.simulate_scene(path, camera)
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, batches=4))
    image = imf.render(scene, spp=16, seed=3, variant=sim.simulate_variant(scene, colour), keep_batches=True)
    y = image.channel("Y")
    assert colour and image.channels[:3] == ("R", "G", "B")
    # red (bottom right) and white (top left) lie point-symmetric about the axis: the same falloff, so per
    # batch the red's Y over the white's is Rec. 709's red coefficient (0.2126, printed to 4 digits: +-5e-5)
    # and the red's R over the white's Y is 1
    white, red = (slice(1, 7), slice(1, 11)), (slice(9, 15), slice(13, 23))   # one pixel in from the edges
    batches = image.info["batches"]
    k = k_factor(len(batches), checks=2)
    for channel, expected, model_error in ((3, 0.2126, 5e-5), (0, 1.0, 0.0)):
        ratios = [b[..., channel][red].mean() / b[..., 3][white].mean() for b in batches]
        se = float(np.std(ratios, ddof=1) / math.sqrt(len(ratios)))
        # 1e-6: the float32 film's rounding of a ratio
        assert abs(np.mean(ratios) - expected) <= model_error + k * se + 1e-6, (channel, np.mean(ratios), se)
    assert y[1:7, 13:23].max() == 0 and y[9:15, 1:11].max() == 0
    # the quadrant's pixel nearest the axis (its corner on the axis): the thin lens's exact on-axis illuminance
    # (model.on_axis_illuminance) less the falloff to its far corner, 0.71 mm off axis, at most (cos^4 there)
    corner = y[7, 11]
    predicted = scene.camera.model.on_axis_illuminance(100.0)
    batches = [b[..., -1][7, 11] for b in image.info["batches"]]
    se = float(np.std(batches, ddof=1) / math.sqrt(len(batches)))
    falloff = 1 - math.cos(math.atan(math.hypot(0.5, 0.5) / 52.63)) ** 4
    assert abs(corner - predicted) <= predicted * falloff + k_factor(len(batches)) * se, (corner, predicted, se)


def test_cli_writes_the_render_outputs(tmp_path, camera, picture, capsys):
    out = tmp_path / "out" / "s.exr"
    out.parent.mkdir()
    out.write_bytes(b"someone else's file")
    line = _error(capsys, ["simulate", str(picture), "--camera", str(camera), "-o", str(out)])
    assert "--force" in line and out.read_bytes() == b"someone else's file"
    assert main(["simulate", str(picture), "--camera", str(camera), "-o", str(out), "--spp", "4", "--seed", "7",
                 "--preview", "--force"]) == 0
    assert out.exists() and out.with_suffix(".json").exists() and out.with_suffix(".png").exists()
    import json

    side = json.loads(out.with_suffix(".json").read_text())
    assert side["render"]["spp"] == 4 and side["render"]["seed"] == 7
    plane = side["resolved_scene"]["objects"][-1]
    assert plane["picture"] == str(picture) and plane["size"] == pytest.approx([228, 152])
    capsys.readouterr()
    # the picture is an input: never an output
    line = _error(capsys, ["simulate", str(picture), "--camera", str(camera), "--raw", str(picture)])
    assert "--raw" in line


def test_rgbd_step_blurs_each_side_by_its_own_depth(tmp_path):
    """Left half at the focus distance (1000 mm), right half at 600 mm: each half's vertical edge has the
    line-spread variance of its own uniform blur disk, C^2/16 (C = D |1 - S_I/S_I'|), plus the pixel
    sampling term, between 0 and p^2/4 (differences of box-integrated samples). The edge picture is divided by the
    render of an all-white picture on the same depths, which takes out the film's cos^4 falloff."""
    camera = {"render": {"spp": 64, "batches": 8},
              "camera": {"type": "thin_lens", "position": [0, 0, 0], "look_at": [0, 0, 1000], "up": [0, 1, 0],
                         "focal_length": 50, "f_number": 2, "focus_distance": 1000,
                         "film": {"width": 12, "height": 3, "pixels": [64, 16]}}}
    pic = np.zeros((16, 64), np.uint8)
    pic[:, 16:48] = 255                              # edges at columns 16 (1000 mm) and 48 (600 mm)
    depth = np.full((16, 64), 1000.0)
    depth[:, 32:] = 600.0
    depth_path = _exr(tmp_path / "step.exr", {"Z": depth})
    films = []
    for name, values in (("step.png", pic), ("white.png", np.full_like(pic, 255))):
        scene, _ = sim.simulate_scene(_png(tmp_path / name, values), camera, depth=depth_path)
        image = imf.render(scene, keep_batches=True)
        films.append([b if b.ndim == 2 else b[..., -1] for b in image.info["batches"]])
    edges = [step / white for step, white in zip(*films, strict=True)]
    pitch = 12 / 64
    s_i = float(thin_lens.image_distance(50e-3, 1.0))
    blur = float(depth_of_field.blur_circle_diameter(25e-3, s_i, float(thin_lens.image_distance(50e-3, 0.6))))
    k = k_factor(len(edges), checks=2)
    rows = slice(6, 10)
    for columns, c_mm in ((slice(8, 25), 0.0), (slice(40, 57), blur * 1e3)):
        values = [line_spread_variance(e[rows, columns].mean(axis=0)) for e in edges]
        measured, se = float(np.mean(values)), float(np.std(values, ddof=1) / math.sqrt(len(values)))
        disk = (c_mm / pitch) ** 2 / 16
        print(f"C = {c_mm:.4f} mm: line-spread variance {measured:.4f} px^2 (SE {se:.4f}), disk {disk:.4f}")
        assert disk - k * se <= measured <= disk + 1 / 4 + k * se, (columns, measured, disk, se)


def test_raw_with_a_sensor(tmp_path, picture):
    camera = tmp_path / "sensor.toml"
    camera.write_text(CAMERA + "[sensor]\nexposure_time = 2\nquantum_efficiency = 0.6\ngain = 0.25\n"
                      "dark_noise = 6.0\nfull_well = 10000\nbits = 12\n")
    raw = tmp_path / "s.tiff"
    assert main(["simulate", str(picture), "--camera", str(camera), "-o", str(tmp_path / "s.exr"), "--spp", "2",
                 "--raw", str(raw)]) == 0
    import tifffile

    dn = tifffile.imread(raw)
    assert dn.shape == (16, 24) and dn.dtype == np.uint16 and dn.max() > 0


def test_rgbd_vertices_lie_on_each_pixels_line_at_its_depth(tmp_path, camera):
    """Vertex (r, c) = the pixel centre's place on the flat plane (world x = -right: the camera looks along +z
    with up +y) scaled along the line from the camera's position to the pixel's depth."""
    import mitsuba as mi

    from imageform.variants import select_variant

    pic = _png(tmp_path / "p.png", np.full((3, 4), 200, np.uint8))
    depth = np.array([[800.0, 900, 1000, 1100], [1200, 1300, 1400, 1500], [500, 600, 700, 2000]])
    scene, _ = sim.simulate_scene(pic, camera, distance=1000, width=40, depth=_exr(tmp_path / "d.exr", {"Z": depth}))
    mi.set_variant(select_variant("mono"))
    (mesh,) = scene.objects[-1].mitsuba_entries(mi, "picture").values()
    vertices = np.array(mi.traverse(mesh)["vertex_positions"]).reshape(-1, 3) / 1e-3      # mm
    texel = 40 / 4
    rows, cols = np.mgrid[0:3, 0:4]
    plane = np.stack([-(cols + 0.5 - 2) * texel, (1.5 - rows - 0.5) * texel, np.full((3, 4), 1000.0)], -1)
    expected = plane * (depth / 1000.0)[..., None]
    assert vertices == pytest.approx(expected.reshape(-1, 3), abs=1e-3)
    assert mesh.face_count() == 2 * 2 * 3


def test_a_camera_file_without_objects_resolves_its_prescription_beside_it(tmp_path, picture):
    import shutil

    from imageform import resources

    folder = tmp_path / "cameras"
    folder.mkdir()
    shutil.copy(resources.lens_path("dgauss.50mm.dat"), folder / "lens.dat")
    camera = folder / "lens.toml"
    camera.write_text('[camera]\ntype = "lens"\nprescription = "lens.dat"\nf_number = 4\nfocus_distance = 2000\n'
                      '[camera.film]\nwidth = 12\nheight = 8\npixels = [24, 16]\n')
    scene, _ = sim.simulate_scene(picture, camera)
    assert scene.input_files[:2] == (camera, folder / "lens.dat") and scene.input_files[-1] == picture


def test_spectral_irradiance_scenes_keep_the_constant_spectrum(tmp_path):
    """In an irradiance scene a picture in a spectral variant stays a constant spectrum (illuminant E, as every
    light there), not the D65 white of illuminance scenes: its Rec. 709 R over B is E's, 18.67 / 13.99 = 1.33
    (render.py's docstring), where D65 would give 1."""
    white = np.full((16, 24, 3), 255, np.uint8)
    path = _png(tmp_path / "w.png", white)
    camera = tmp_path / "irradiance.toml"
    camera.write_text(CAMERA.replace("spp = 16", "spp = 16\nquantity = \"irradiance\""))
    scene, _ = sim.simulate_scene(path, camera)
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, batches=4))
    image = imf.render(scene, spp=16, seed=2, variant="llvm_ad_spectral", keep_batches=True)
    centre = (slice(3, 13), slice(4, 20))
    ratios = [float(b[..., 0][centre].mean() / b[..., 2][centre].mean()) for b in image.info["batches"]]
    se = float(np.std(ratios, ddof=1) / math.sqrt(len(ratios)))
    expected = 18.67 / 13.99        # printed to 4 digits: +-9e-4 in the ratio
    print(f"R/B {np.mean(ratios):.4f} (SE {se:.2g}), E: {expected:.4f}")
    assert abs(np.mean(ratios) - expected) <= k_factor(len(ratios)) * se + 9e-4, (np.mean(ratios), se)
