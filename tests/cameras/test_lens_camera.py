"""The ``lens`` camera: both transport directions, variants, pupil sampling, stop polygons, scene keys."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.optics import lens
from imageform.scene import SceneError
from imageform.validate.bounds import k_factor

LENSES = Path(__file__).resolve().parents[2] / "scenes" / "lenses"
MM = 1e-3


def wall_scene(prescription="dgauss.50mm.dat", integrator="path", variant="auto", film=None, **camera):
    """A luminous wall 1 m in front of the lens, filling the field."""
    cam = {"type": "lens", "prescription": str(LENSES / prescription), "focus_distance": 1000,
           "film": film or {"width": 24, "height": 16, "pixels": [24, 16]}, **camera}
    return {"render": {"integrator": integrator, "max_depth": 2, "variant": variant},
            "camera": cam,
            "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [1500, 1000], "luminance": 100.0}]}


def batches(scene, spp, n=8, channel="Y"):
    return np.array([imf.render(scene, spp=spp, seed=s).channel(channel).astype(float) for s in range(n)])


def blocks(films, by=4):
    b, h, w = films.shape
    return films.reshape(b, h // by, by, w // by, by).mean(axis=(2, 4))


class TestBothDirections:
    @pytest.mark.parametrize("variant", ["mono", "spectral"])
    def test_camera_and_light_tracing_agree(self, variant):
        """4 x 4-pixel blocks of a wall through the double Gauss (its rims vignette the corners), camera against
        light tracing over 8 seeds each: within k SE (t with 7 dof, 24 blocks, family-wise 1 %). The lens has no
        dispersion, so spectral light tracing is allowed."""
        from imageform.variants import select_variant

        v = select_variant(variant)
        path = blocks(batches(wall_scene(variant=v), 64))
        light = blocks(batches(wall_scene(integrator="ptracer", variant=v), 64))
        se = np.sqrt(path.var(axis=0, ddof=1) / len(path) + light.var(axis=0, ddof=1) / len(light))
        diff = np.abs(path.mean(axis=0) - light.mean(axis=0))
        k = k_factor(8, path[0].size)
        assert np.all(diff <= k * se), np.max(diff / se)
        # the corners are darker than the centre: vignetting by the rims emerged
        mean = path.mean(axis=0)
        assert mean[0, 0] < 0.8 * mean[1, 2]

    def test_tilted_and_shifted_film(self):
        """A tilted, shifted film (the camera samples the whole rear element then): camera and light tracing
        agree block by block as above."""
        film = {"width": 24, "height": 16, "pixels": [24, 16], "tilt": [6.0, -4.0], "shift": [3.0, 2.0]}
        path = blocks(batches(wall_scene(film=film), 64))
        light = blocks(batches(wall_scene(integrator="ptracer", film=film), 64))
        se = np.sqrt(path.var(axis=0, ddof=1) / len(path) + light.var(axis=0, ddof=1) / len(light))
        assert np.all(np.abs(path.mean(axis=0) - light.mean(axis=0)) <= k_factor(8, path[0].size) * se)

    def test_dispersive_lens_refuses_spectral_light_tracing(self):
        from imageform.variants import select_variant

        with pytest.raises(ValueError, match="dispersive.*ptracer.*not supported"):
            imf.render(wall_scene("achromat100.toml", integrator="ptracer", variant=select_variant("spectral")),
                       spp=1)

    def test_dispersive_lens_renders_every_variant(self):
        """The achromat (catalogue glass) in mono, rgb and spectral, camera and light tracing (not spectral):
        the film's mean illuminance agrees with mono camera tracing within k SE over 4 seeds (t with 3 dof, 4
        comparisons, family-wise 1 %); spectral variants average the illuminance over wavelength, which the
        exit-pupil quadrature puts within 1.7e-4 of the d line's between the F and C lines (the stop is in front,
        so only the image-side cone changes with the index): that is added to their bound."""
        from imageform.variants import select_variant

        film = {"width": 24, "height": 16, "pixels": [48, 32]}
        means = {}
        for kind in ("mono", "rgb", "spectral"):
            for integrator in ("path", "ptracer"):
                if kind == "spectral" and integrator == "ptracer":
                    continue
                scene = wall_scene("achromat100.toml", integrator, select_variant(kind), film=film)
                means[kind, integrator] = np.array([float(imf.render(scene, spp=32, seed=s).channel("Y").mean())
                                                    for s in range(4)])
        reference = means["mono", "path"]
        k = k_factor(4, len(means) - 1)
        p = lens.load_prescription(LENSES / "achromat100.toml")
        z = p.last_vertex + lens.image_distance(p, 1.0)
        e = {lam: lens.film_irradiance(p, (0.0, 0.0, z), 1.0, lam) for lam in (lens.F_LINE, lens.D_LINE, lens.C_LINE)}
        spread = max(abs(v / e[lens.D_LINE] - 1) for v in e.values())
        for key, values in means.items():
            if key == ("mono", "path"):
                continue
            se = math.hypot(values.std(ddof=1), reference.std(ddof=1)) / 2
            allowance = spread * reference.mean() if key[0] == "spectral" else 0.0
            assert abs(values.mean() - reference.mean()) <= k * se + allowance, key

class TestRadiometry:
    def test_film_illuminance_matches_the_exit_pupil_quadrature(self):
        """Small windows on and 15 mm off axis: the render (exit-pupil bounded sampling) against the numpy
        quadrature over the real exit pupil (its 200 -> 400 grid change is the model error)."""
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        s_i = lens.image_distance(p, 1.0)
        k = k_factor(8, 2)
        for r in (0.0, 15.0):
            film = {"width": 0.2, "height": 0.2, "pixels": [2, 2], "shift": [r, 0.0]}
            scene = wall_scene(film=film, image_distance=s_i / MM)
            del scene["camera"]["focus_distance"]
            films = batches(scene, 1024).mean(axis=(1, 2))
            e = {g: lens.film_irradiance(p, (r * MM, 0.0, p.last_vertex + s_i), 100.0, grid=g) for g in (200, 400)}
            bound = k * films.std(ddof=1) / math.sqrt(len(films)) + 2 * abs(e[400] - e[200])
            assert abs(films.mean() - e[400]) <= bound

    def test_hexagonal_stop_passes_the_hexagon_area(self):
        """A six-blade stop inscribed in the same diameter passes 3 sqrt(3) / (2 pi) of the circular stop's light
        on axis (the ratio of the two apertures' areas: no rim clips an 8 mm stop's axial beam)."""
        film = {"width": 0.2, "height": 0.2, "pixels": [2, 2]}
        circle = batches(wall_scene(film=film, stop_diameter=8.0), 1024).mean(axis=(1, 2))
        hexagon = batches(wall_scene(film=film, stop_diameter=8.0, stop_blades=6), 1024).mean(axis=(1, 2))
        ratio = hexagon.mean() / circle.mean()
        se = ratio * math.hypot(hexagon.std(ddof=1) / hexagon.mean(), circle.std(ddof=1) / circle.mean()) / math.sqrt(8)
        assert abs(ratio - 3 * math.sqrt(3) / (2 * math.pi)) <= k_factor(8) * se

    def test_fresnel_losses(self):
        """fresnel = true: an uncoated n = 1.5 singlet at f/8 transmits ((1 - R)^2, R = (0.5/2.5)^2) = 0.9216 on
        axis (the incidence angles inside an f/8 cone change R by under 1e-4)."""
        surfaces = [{"stop": True, "diameter": 6, "thickness": 3},
                    {"radius": 100.0, "thickness": 4, "n": 1.5, "diameter": 25},
                    {"radius": -100.0, "diameter": 25}]
        film = {"width": 0.2, "height": 0.2, "pixels": [2, 2]}
        values = {}
        for fresnel in (False, True):
            scene = wall_scene(film=film)
            scene["camera"] = {**{k: v for k, v in scene["camera"].items() if k != "prescription"},
                               "surfaces": surfaces, "fresnel": fresnel}
            values[fresnel] = batches(scene, 256).mean(axis=(1, 2))
        ratio = values[True].mean() / values[False].mean()
        se = ratio * math.hypot(*(v.std(ddof=1) / v.mean() for v in values.values())) / math.sqrt(8)
        assert abs(ratio - 0.96**2) <= k_factor(8) * se + 1e-4

    def test_sampling_efficiency_is_the_documented_sampler_traced(self):
        """camera_ray_efficiency (the camera's own Dr.Jit sampling and trace, float32) against an independent
        Monte Carlo: film points and rear-plane points drawn here by the documented scheme (uniform in the bin's
        rectangle, rotated to the film point's azimuth) and traced by the analysis in double precision; the two
        binomial estimates agree within k SE (family-wise 1 %, two lenses). At f/8 the passing region on axis is
        nearly a disk inside its bounding rectangle: the efficiency cannot exceed pi/4 by more than k SE."""
        from imageform.cameras.lens_sensor import pupil_bounds, sampling_efficiency

        k = k_factor(2)
        rays = 40_000
        for scene in (wall_scene(), wall_scene(f_number=8)):
            model = imf.load_scene(scene).camera.model
            ours = sampling_efficiency(model, rays=rays, seed=5)
            rng = np.random.default_rng(11)
            film = model.film
            x = film.point(model.film_z, (rng.random(rays) - 0.5) * film.width, (rng.random(rays) - 0.5) *
                           film.height)
            x[:, 2] = -x[:, 2]
            _, z_s, r_max, bounds = pupil_bounds(model)
            r = np.hypot(x[:, 0], x[:, 1])
            phi = np.arctan2(x[:, 1], x[:, 0])
            b = bounds[np.minimum((r / r_max * len(bounds)).astype(int), len(bounds) - 1)]
            a = b[:, 0] + rng.random(rays) * (b[:, 1] - b[:, 0])
            c = b[:, 2] + rng.random(rays) * (b[:, 3] - b[:, 2])
            y = np.stack([a * np.cos(phi) - c * np.sin(phi), a * np.sin(phi) + c * np.cos(phi),
                          np.full(rays, z_s)], -1)
            _, _, alive = lens.trace(model.prescription, y, y - x, reverse=True)
            theirs = float(alive.mean())
            se = math.sqrt(theirs * (1 - theirs) * 2 / rays)
            assert abs(ours - theirs) <= k * se
        axial = imf.load_scene(wall_scene(f_number=8, film={"width": 0.2, "height": 0.2, "pixels": [2, 2]}))
        e_axis = sampling_efficiency(axial.camera.model, rays=rays)
        assert e_axis <= math.pi / 4 + k * math.sqrt(e_axis * (1 - e_axis) / rays)


class TestSceneKeys:
    def test_inline_surfaces_and_sidecar(self, tmp_path):
        """An inline N-BK7 biconvex singlet rendered by ``imageform render``: the sidecar's focal length is the
        thick-lens formula (Smith 2008 eq. 3.19) with Schott's n_d = 1.51680, and it reports the camera's ray
        efficiency as a fraction."""
        from imageform.cli import main

        path = tmp_path / "lens.toml"
        path.write_text("""[render]
integrator = "path"
max_depth = 2
spp = 4
[camera]
type = "lens"
focus_distance = 1000
surfaces = [{ stop = true, diameter = 6, thickness = 3 },
            { radius = 51.68, thickness = 4, material = "N-BK7", diameter = 25 },
            { radius = -51.68, diameter = 25 }]
[camera.film]
width = 2
height = 2
pixels = [4, 4]
[[objects]]
type = "plane"
center = [0, 0, 1000]
size = [1500, 1000]
luminance = 100.0
""")
        out = tmp_path / "lens.exr"
        assert main(["render", str(path), "-o", str(out)]) == 0
        camera = json.loads(out.with_suffix(".json").read_text())["predictions"]["camera"]
        n, r, t = 1.51680, 51.68, 4.0
        phi = (n - 1) * (2 / r) - (n - 1) ** 2 * t / (n * r * r)
        assert camera["focal_length"] == pytest.approx(1 / phi, rel=2e-5)        # n_d to 5 decimals
        assert 0 < camera["camera_ray_efficiency"] <= 1

    def test_relative_prescription_path(self, tmp_path):
        (tmp_path / "lenses").mkdir()
        (tmp_path / "lenses" / "d.dat").write_text((LENSES / "dgauss.50mm.dat").read_text())
        scene = tmp_path / "s.toml"
        scene.write_text('[camera]\ntype = "lens"\nprescription = "lenses/d.dat"\nfocus_distance = 2000\n'
                         '[camera.film]\nwidth = 36\nheight = 24\npixels = [36, 24]\n[[objects]]\ntype = "plane"\n'
                         'center = [0, 0, 2000]\nsize = [100, 100]\nluminance = 1\n')
        assert imf.load_scene(scene).camera.model.kind == "lens"

    @pytest.mark.parametrize("change, message", [
        ({"f_number": 1.0}, r"camera\.f_number.*clip the axial beam"),
        ({"focus_distance": 10}, r"camera\.focus_distance = 10 mm is out of range"),
        ({"stop_blades": 2}, r"camera\.stop_blades = 2 is out of range"),
        ({"surfaces": []}, r"prescription and surfaces are mutually exclusive"),
        ({"prescription": "nowhere.dat"}, r"camera\.prescription = 'nowhere.dat' is invalid"),
        ({"aperture_diameter": 5}, r"aperture_diameter"),
        ({"fresnel": True}, r"camera\.fresnel is only valid with inline camera\.surfaces"),
    ])
    def test_bad_camera_keys(self, change, message):
        scene = wall_scene()
        scene["camera"].update(change)
        with pytest.raises(SceneError, match=message):
            imf.load_scene(scene)

    def test_unknown_glass_in_a_scene(self):
        scene = wall_scene()
        scene["camera"].pop("prescription")
        scene["camera"]["surfaces"] = [{"stop": True, "diameter": 5, "thickness": 1},
                                       {"radius": 50, "thickness": 5, "material": "N-BK77", "diameter": 20},
                                       {"radius": -50, "diameter": 20}]
        with pytest.raises(SceneError, match=r"camera\.surfaces: surfaces\[1\]\.material = 'N-BK77' is unknown"):
            imf.load_scene(scene)


class TestLensCommand:
    @pytest.mark.slow    # the whole `imageform lens` report (test_docs runs the command too)
    def test_table_and_figures(self, tmp_path, capsys):
        from imageform.cli import main

        assert main(["lens", str(LENSES / "dgauss.50mm.dat"), "-o", str(tmp_path / "out"), "--f-number", "4"]) == 0
        text = capsys.readouterr().out
        assert "focal length" in text and "50.358167" in text
        data = json.loads((tmp_path / "out" / "first_order.json").read_text())
        assert data["first_order"]["f_number"] == pytest.approx(4.0)
        for name in ("layout", "spots", "distortion", "relative_illumination"):
            assert (tmp_path / "out" / f"{name}.png").stat().st_size > 1000

    def test_bad_f_number(self, tmp_path, capsys):
        from imageform.cli import main

        assert main(["lens", str(LENSES / "dgauss.50mm.dat"), "-o", str(tmp_path / "o"), "--f-number", "0"]) == 2
        assert "--f-number = 0.0 is out of range" in capsys.readouterr().err


class TestDiffraction:
    def test_the_stop_diffracts_and_conserves_flux(self):
        """``diffraction = true`` through the double Gauss at f/16, a small disk 100 m away on the axis (its image
        4 um across, the Airy ring's radius r_1 = 1.22 lambda N_w = 10.7 um), light traced: on a window 4 r_1 wide
        the film keeps the share of the flux of the same render without diffraction that the Airy pattern puts
        on it (0.923; without diffraction 1, beyond k SE), and the window's corner blocks, dark without
        diffraction, receive light. The share is the Airy pattern
        ``(2 J_1(v) / v)^2 / (4 pi)`` integrated over the square ``|x|, |y| <= 2 j_1,1`` (midpoint rule, 2000^2
        cells); the aberrations at f/16 and the 4 um geometric image change it by far less than the SE."""
        from imageform.optics import diffraction

        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        n_w = lens.working_f_number(p.with_stop(lens.stop_diameter_for_f_number(p, 16.0)), 100.0)
        r1 = diffraction.airy_first_zero_radius(550e-9, n_w) / MM
        scene = {"render": {"integrator": "ptracer", "max_depth": 2},
                 "camera": {"type": "lens", "prescription": str(LENSES / "dgauss.50mm.dat"), "f_number": 16,
                            "focus_distance": 1e5, "diffraction": True,
                            "film": {"width": 4 * r1, "height": 4 * r1, "pixels": [32, 32]}},
                 "objects": [{"type": "disk", "center": [0, 0, 1e5], "radius": 4.0, "normal": [0, 0, -1],
                              "luminance": 1e8}]}
        off_scene = {**scene, "camera": {**scene["camera"], "diffraction": False}}
        on = np.array([imf.render(scene, spp=64, seed=s).data.astype(float).sum() for s in range(4)])
        off = np.array([imf.render(off_scene, spp=64, seed=s).data.astype(float) for s in range(4)])
        ratio = on.mean() / off.sum(axis=(1, 2)).mean()
        se = ratio * math.hypot(on.std(ddof=1) / on.mean(), off.sum(axis=(1, 2)).std(ddof=1) /
                                off.sum(axis=(1, 2)).mean()) / 2
        from scipy.special import j1

        half = 2 * diffraction.AIRY_FIRST_ZERO
        v = (np.arange(2000) + 0.5) / 2000 * 2 * half - half
        vx, vy = np.meshgrid(v, v)
        r = np.hypot(vx, vy)
        share = float(np.sum((2 * j1(r) / r) ** 2) * (2 * half / 2000) ** 2 / (4 * math.pi))
        assert abs(ratio - share) <= k_factor(4) * se
        corner = imf.render(scene, spp=64).data.astype(float)[:8, :8].mean()
        assert off.mean(axis=0)[:8, :8].mean() == 0 and corner > 0


def test_import_imageform_defers_the_scene_and_camera_modules():
    """``import imageform`` must not import the scene schema, the camera model and the image module (0.3-0.6 s
    of every process); they load on first use, and ``imf.load_scene`` and the rest still work."""
    import subprocess
    import sys

    code = ("import sys, imageform as imf; heavy = [m for m in ('imageform.scene.schema', 'imageform.cameras.model', "
            "'imageform.image', 'drjit') if m in sys.modules]; print(heavy); "
            "print(imf.load_scene.__module__, imf.Image.__module__, imf.read_exr.__module__, imf.SceneError.__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[]"
    assert out[1] == "imageform.scene.schema imageform.image imageform.image SceneError"
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        imf.nonexistent  # noqa: B018
