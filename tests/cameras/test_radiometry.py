"""Radiometry of the physical cameras, and light tracing against camera tracing.

Statistical checks: batch means over independent seeds (fixed in CI), tolerance
k * SE plus a stated model error. k = 5 with 16 batches (Student t with 15 dof:
two-sided p = 1.6e-4 per comparison). Light against camera tracing: k from
Student's t with 15 dof (conservative for the difference of two 16-batch means,
whose Welch dof lie between 15 and 30), Sidak-corrected for all its block
comparisons at the family-wise rate ``FAMILYWISE_RATE`` (1 %).

Light tracing goes through imageform's bit-identical light tracer
(``imageform.scene.lighttrace``), so these renders, and the verdicts, are the
same on every run and any thread count.
"""

import math

import numpy as np
import pytest

from imageform.cameras import CameraModel, Film
from imageform.cameras.render import render_batches
from imageform.optics import illuminance, thin_lens
from imageform.validate.bounds import FAMILYWISE_RATE, k_factor

from .scenes import block_means, film_radius_grid, pattern_scene, uniform_wall

K = 5.0
BATCHES = 16
FILM = Film(width=0.024, height=0.024, pixels=(16, 16))
LUMINANCE = 100.0


def exact_pixel_average(model, sub):
    radii = film_radius_grid(model.film, sub)
    values = illuminance.film_illuminance_exact(LUMINANCE, 2 * model.elements[-1].radius, model.image_distance, radii)
    return values.mean(axis=-1)


def check_against_view_factor(mi, model, spp=64):
    result = render_batches(model, uniform_wall(mi, 1.0, 20.0, LUMINANCE), batches=BATCHES, spp=spp, seed=11)
    exact = exact_pixel_average(model, 8)
    model_error = np.abs(exact_pixel_average(model, 4) - exact)  # quadrature of the pixel average
    centre = np.zeros(FILM.pixels[::-1], bool)
    centre[7:9, 7:9] = True
    mean, se = result.region(centre)
    assert abs(mean - exact[centre].mean()) <= K * se + model_error[centre].max(), (mean, exact[centre].mean(), se)
    blocks = block_means(result.films, 4)
    b_mean, b_se = blocks.mean(0), blocks.std(0, ddof=1) / math.sqrt(BATCHES)
    b_exact = block_means(exact, 4)
    assert np.all(np.abs(b_mean - b_exact) <= K * b_se + block_means(model_error, 4)), (b_mean / b_exact)
    return result, exact


class TestUniformWall:
    def test_pinhole_view_factor(self, mono):
        model = CameraModel.pinhole(0.002, 0.05, FILM)
        check_against_view_factor(mono, model)

    @pytest.mark.parametrize("f_number", [1.4, 2.8, 16.0])
    def test_thin_lens_view_factor(self, mono, f_number):
        f = 0.05
        model = CameraModel.thin_lens(f, thin_lens.aperture_diameter(f, f_number), thin_lens.image_distance(f, 1.0),
                                      FILM)
        result, exact = check_against_view_factor(mono, model)
        # on axis: pi L sin^2(alpha) exactly, the notes' eq. (27) only to first order
        s_i = model.image_distance
        on_axis = illuminance.on_axis_illuminance_exact(LUMINANCE, model.aperture_diameter, s_i)
        assert exact[7:9, 7:9].mean() == pytest.approx(on_axis, rel=2e-3)  # pixel averaging near the axis

    def test_cos4_emerges_for_small_aperture(self, mono):
        # f/16: the corner-to-centre ratio is cos^4 of the corner's field angle, to within the disk-view-factor
        # correction and the pixel averaging, both computed (not fitted) as the model error
        f = 0.05
        model = CameraModel.thin_lens(f, f / 16, thin_lens.image_distance(f, 1.0), FILM)
        result, exact = check_against_view_factor(mono, model)
        ratios = result.films[:, 0, 0] / result.films[:, 7:9, 7:9].mean(axis=(1, 2))
        mean, se = ratios.mean(), ratios.std(ddof=1) / math.sqrt(BATCHES)
        corner_angle = math.atan(math.hypot(0.01125, 0.01125) / model.image_distance)
        cos4 = math.cos(corner_angle) ** 4
        model_error = abs(exact[0, 0] / exact[7:9, 7:9].mean() - cos4)
        assert abs(mean - cos4) <= K * se + model_error, (mean, cos4, se, model_error)


CONFIGS = {
    "pinhole": lambda: CameraModel.pinhole(0.002, 0.05, FILM),
    "ideal_pinhole": lambda: CameraModel.pinhole(0.0, 0.05, FILM),
    "thin_lens_focused": lambda: CameraModel.thin_lens(0.05, 0.05 / 2.8, thin_lens.image_distance(0.05, 0.6), FILM),
    "thin_lens_defocused": lambda: CameraModel.thin_lens(0.05, 0.05 / 2, thin_lens.image_distance(0.05, 0.4), FILM),
    "thick_lens": lambda: CameraModel.thick_lens(0.05, 0.02, 0.055, 0.01, FILM),
    "thick_lens_crossed": lambda: CameraModel.thick_lens(0.05, 0.02, 0.055, -0.01, FILM),
    "compound_vignetting": lambda: CameraModel.compound([(0.08, 0.0, 0.02), (-0.1, 0.015, 0.012),
                                                         (0.06, 0.03, 0.02)], 0.05, FILM),
    "shifted": lambda: CameraModel.thin_lens(0.05, 0.05 / 2.8, 0.055,
                                             Film(width=0.024, height=0.024, pixels=(16, 16), shift=(0.004, -0.003))),
    "tilted": lambda: CameraModel.thin_lens(0.05, 0.05 / 2.8, 0.055,
                                            Film(width=0.024, height=0.024, pixels=(16, 16),
                                                 tilt=(math.radians(12), math.radians(-6)))),
    "as_formed": lambda: CameraModel.pinhole(0.002, 0.05, Film(width=0.024, height=0.024, pixels=(16, 16),
                                                               readout="as_formed", shift=(0.002, 0.001))),
}


def light_traced_films(mi, model, entries, *, batches, spp, seed, max_depth=3):
    """``batches`` films (seeds ``seed``, ``seed + 1``, ...) of imageform's bit-identical light tracer."""
    from imageform.cameras import sensor_dict
    from imageform.scene import lighttrace

    scene = mi.load_dict({"type": "scene", "integrator": {"type": "ptracer", "max_depth": max_depth},
                          "sensor": sensor_dict(model, spp=spp, seed=seed), **entries})
    return np.stack([lighttrace.render_light_traced(mi, scene, seed=seed + i, spp=spp, max_depth=max_depth)[..., 0]
                     for i in range(batches)])


BLOCK = 4
LIGHT_CHECKS = len(CONFIGS) * (FILM.pixels[0] // BLOCK) * (FILM.pixels[1] // BLOCK)
"""Block comparisons of TestLightTracingAgrees, judged as one family."""
K_LIGHT = k_factor(BATCHES, LIGHT_CHECKS, FAMILYWISE_RATE)
CAMERA_SPP = 32
ROUNDING = (CAMERA_SPP + 1) * 2.0 ** -24
"""Model error: the camera film sums a pixel's 32 samples in float32 (gamma_33 relative; the light tracer's
float64 sums add below 1e-12)."""


class TestLightTracingAgrees:
    @pytest.mark.parametrize("name", sorted(CONFIGS))
    def test_blocks_agree(self, mono, name):
        model = CONFIGS[name]()
        scene = pattern_scene(mono)
        camera = render_batches(model, scene, batches=BATCHES, spp=CAMERA_SPP, seed=100, integrator="path")
        light = light_traced_films(mono, model, scene, batches=BATCHES, spp=32, seed=200)
        c, l_ = block_means(camera.films, BLOCK), block_means(light, BLOCK)
        diff = c.mean(0) - l_.mean(0)
        se = np.sqrt(c.var(0, ddof=1) / BATCHES + l_.var(0, ddof=1) / BATCHES)
        assert c.mean() > 0 and np.all(se > 0)
        assert np.all(np.abs(diff) <= K_LIGHT * se + ROUNDING * np.abs(c.mean(0))), np.round(diff / se, 1)

    def test_reproducible(self, mono):
        # the same films on a second run and on one thread: the verdicts above cannot change run to run
        import drjit as dr

        model, scene = CONFIGS["tilted"](), pattern_scene(mono)
        first = light_traced_films(mono, model, scene, batches=2, spp=8, seed=200)
        threads = dr.thread_count()
        dr.set_thread_count(1)
        try:
            again = light_traced_films(mono, model, scene, batches=2, spp=8, seed=200)
        finally:
            dr.set_thread_count(threads)
        assert first.tobytes() == again.tobytes() and first.max() > 0

    def test_k_is_derived(self):
        # 160 block comparisons at 1 % family-wise: t_15 at two-sided 1 - (0.99)^(1/160) = 6.28e-5
        assert LIGHT_CHECKS == 160
        assert K_LIGHT == pytest.approx(5.485, abs=1e-3)


class TestApertureStop:
    """A compound lens whose stop is its front element: the film's on-axis illuminance is that of the cone to
    the exit pupil (the stop imaged by the rear element), not of the last element's rim."""

    SCENE = {"render": {"integrator": "path", "max_depth": 2},
             "camera": {"type": "compound", "image_distance": 120,
                        "elements": [{"focal_length": 100, "behind": 0, "diameter": 10},
                                     {"focal_length": -50, "behind": 60, "diameter": 40}],
                        "film": {"width": 0.4, "height": 0.4, "pixels": [8, 8]}},
             "objects": [{"type": "plane", "center": [0, 0, 3000], "size": [20000, 20000], "luminance": 100}]}

    def test_stop_and_pupils(self):
        import imageform as imf

        model = imf.load_scene(self.SCENE).camera.model
        assert model.aperture_stop() == 0
        # the rear element (f = -50 mm, 60 mm behind the stop) images it at 1/s' = -1/50 - 1/60: 27.27 mm in
        # front of the rear element, magnified 27.27/60
        depth, diameter = model.exit_pupil()
        assert -depth * 1e3 == pytest.approx(60 - 300 / 11, rel=1e-12)
        assert diameter * 1e3 == pytest.approx(10 * (300 / 11) / 60, rel=1e-12)
        assert model.f_number() == pytest.approx(model.focal_length / 0.010, rel=1e-12)

    def test_render_measures_the_exit_pupil_cone(self):
        import imageform as imf

        scene = imf.load_scene(self.SCENE)
        values = [imf.render(scene, spp=256, seed=s).data.mean() for s in range(6)]
        mean, se = np.mean(values), np.std(values, ddof=1) / np.sqrt(6)
        model = scene.camera.model
        expected = model.on_axis_illuminance(100.0)
        last_rim = float(illuminance.film_illuminance_exact(100.0, 0.040, model.image_distance))
        from imageform.validate.bounds import k_factor

        # the 0.4 mm film spans 0.1 deg: the falloff over it is below 1e-6 (stated)
        bound = k_factor(6, 1) * se + 1e-6 * expected
        assert abs(mean - expected) <= bound, (mean, expected, bound)
        assert abs(last_rim - expected) > 100 * bound
