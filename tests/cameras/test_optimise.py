"""imageform's cameras under Mitsuba's own optimisation loop: ``mi.traverse`` and ``mi.ad.Adam`` on an
``imageform_thin_lens`` in a plain Mitsuba scene dict (no imageform scene file, no imageform integrator).

The aperture is fitted to a target brightness: a uniform emitter of radiance ``L`` filling the view gives the
on-axis film irradiance ``E = pi L sin^2(alpha)``, ``tan(alpha) = D / (2 S_I)``
(:func:`imageform.optics.illuminance.film_illuminance_exact`), so the diameter that gives a target ``E*`` is
``D* = 2 S_I tan(asin(sqrt(E* / (pi L))))``. Adam, started at f/2.8, must end at ``D*`` within

- the Monte Carlo error of the fixed-seed estimate: the camera weight is ``A cos^4(th) / S_I^2`` over the disk,
  whose relative standard deviation is at most half its range, ``(1 - cos^4(th_max)) / 2``; over ``N`` samples
  that is ``/ sqrt(N)`` on ``E``, half of it on ``D`` (``E ~ D^2``), times ``k = 4``;
- the model error of averaging off-axis pixels: ``E`` falls as ``cos^4`` of the film point's angle, at most
  ``2 (r / S_I)^2`` on ``E``, half on ``D``;
- the optimiser's last step (its learning rate: Adam moves by at most about ``lr`` per step).
"""

import math

import numpy as np
import pytest

from imageform.optics.illuminance import film_illuminance_exact

F_MM, IMAGE_MM, FILM_MM, PIXELS, SPP = 50.0, 50.0, 0.2, 2, 1024
RADIANCE = 1.0


@pytest.fixture
def plain(mono):
    import imageform.mitsuba as plain_mitsuba

    plain_mitsuba.register()
    return mono


def scene_dict(mi, aperture_mm):
    film = {"type": "hdrfilm", "width": PIXELS, "height": PIXELS, "pixel_format": "luminance",
            "component_format": "float32", "rfilter": {"type": "box"}, "sample_border": False}
    wall = {"type": "rectangle",
            "to_world": mi.ScalarTransform4f().translate([0, 0, 1.0]).rotate([0, 1, 0], 180).scale(5.0),
            "emitter": {"type": "area", "radiance": {"type": "uniform", "value": RADIANCE}}}
    return {"type": "scene", "integrator": {"type": "direct"},
            "sensor": {"type": "imageform_thin_lens", "unit": 1000.0, "focal_length": F_MM,
                       "aperture_diameter": aperture_mm, "image_distance": IMAGE_MM,
                       "film_width": FILM_MM, "film_height": FILM_MM, "film": film,
                       "sampler": {"type": "independent", "sample_count": SPP}},
            "wall": wall}


def test_adam_fits_the_aperture_to_a_target_brightness(plain):
    import drjit as dr

    mi = plain
    target_mm = F_MM / 4.0
    target = film_illuminance_exact(RADIANCE, target_mm * 1e-3, IMAGE_MM * 1e-3)      # W/m^2, on axis
    # the analytic inverse, not the number the target was made from
    expected_mm = 2 * IMAGE_MM * math.tan(math.asin(math.sqrt(target / (math.pi * RADIANCE))))
    scene = mi.load_dict(scene_dict(mi, F_MM / 2.8))
    params = mi.traverse(scene)
    key = "sensor.aperture_diameter"
    assert not params.properties[key][3] & mi.ParamFlags.NonDifferentiable      # traversed as differentiable
    lr, decay, iterations = 0.5, 0.93, 60
    opt = mi.ad.Adam(lr=lr, beta_1=0.6)            # little momentum: few steps past the optimum
    opt[key] = params[key]
    params.update(opt)
    for i in range(iterations):
        image = mi.render(scene, params, seed=0, spp=SPP)
        loss = dr.abs(dr.mean(image, axis=None) / target - 1.0)       # L1: Adam steps ~lr until the sign flips
        dr.backward(loss)
        opt.step()
        params.update(opt)
        opt.set_learning_rate(lr * decay ** (i + 1))
    found = float(np.asarray(params[key]).ravel()[0])
    samples = PIXELS * PIXELS * SPP
    cos4 = 1.0 / (1.0 + (1.1 * expected_mm / (2 * IMAGE_MM)) ** 2) ** 2                # th_max, 10 % margin
    monte_carlo = 4 * 0.5 * (1 - cos4) / 2 / math.sqrt(samples)
    model = 0.5 * 2 * (FILM_MM / math.sqrt(2) / IMAGE_MM) ** 2
    bound = expected_mm * (monte_carlo + model) + lr * decay ** iterations
    assert abs(found - expected_mm) <= bound, (found, expected_mm, bound)
    assert abs(F_MM / 2.8 - expected_mm) > 100 * bound                                 # it had far to go
