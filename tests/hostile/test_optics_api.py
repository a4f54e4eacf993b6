"""``imageform.optics`` functions: numbers against independent formulas, and hostile arguments (units off by
1000, NaN, inf, zero, numpy arrays, strings)."""

import math

import numpy as np
import pytest

from imageform.optics import depth_of_field as dof
from imageform.optics import diffraction, illuminance, pinhole, thin_lens

F, SO = 0.050, 0.600


def test_thin_lens_image_distance():
    assert math.isclose(thin_lens.image_distance(F, SO), 1 / (1 / F - 1 / SO), rel_tol=1e-12)


def test_thin_lens_object_distance_inverts():
    si = 1 / (1 / F - 1 / SO)
    assert math.isclose(thin_lens.object_distance(F, si), SO, rel_tol=1e-12)


def test_thin_lens_magnification_is_minus_si_over_so():
    si = 1 / (1 / F - 1 / SO)
    assert math.isclose(thin_lens.magnification(F, SO), -si / SO, rel_tol=1e-12)


def test_thin_lens_image_distance_at_infinity_is_f():
    assert thin_lens.image_distance(F, math.inf) == pytest.approx(F, rel=1e-15)


def test_thin_lens_aperture_and_f_number():
    assert math.isclose(thin_lens.aperture_diameter(F, 2.8), F / 2.8, rel_tol=1e-12)
    assert math.isclose(thin_lens.f_number(F, F / 2.8), 2.8, rel_tol=1e-12)
    assert math.isclose(thin_lens.notes_f_number(2.8), 1 / 2.8, rel_tol=1e-12)


def test_thin_lens_works_on_arrays():
    so = np.array([0.2, 0.6, 10.0])
    assert np.allclose(thin_lens.image_distance(F, so), 1 / (1 / F - 1 / so), rtol=1e-12)


def test_lens_illuminance_f_number_is_pi_l_over_4n2_times_one_minus_m_squared():
    for m in (0.0, -0.1, -1.0):
        expected = math.pi * 100 / (4 * 2.8**2 * (1 - m) ** 2)
        assert math.isclose(illuminance.lens_illuminance_f_number(100, 2.8, m), expected, rel_tol=1e-12)


def test_off_axis_illuminance_is_cos4():
    theta = math.radians(20)
    on = illuminance.lens_illuminance_off_axis(100, 4, 0.0)
    off = illuminance.lens_illuminance_off_axis(100, 4, theta)
    assert math.isclose(off / on, math.cos(theta) ** 4, rel_tol=1e-12)


def test_on_axis_exact_is_pi_l_sin2_alpha():
    d, si = 0.01, 0.05
    sin2 = (d / 2) ** 2 / ((d / 2) ** 2 + si**2)
    assert math.isclose(illuminance.on_axis_illuminance_exact(100, d, si), math.pi * 100 * sin2, rel_tol=1e-12)


def test_film_illuminance_exact_off_axis_tends_to_cos4_for_a_small_aperture():
    d, si, r = 1e-5, 0.05, 0.02
    ratio = illuminance.film_illuminance_exact(1, d, si, r) / illuminance.film_illuminance_exact(1, d, si, 0.0)
    assert math.isclose(ratio, math.cos(math.atan(r / si)) ** 4, rel_tol=1e-6)


def test_lambertian_reflector_luminance():
    assert math.isclose(illuminance.lambertian_reflector_luminance(0.5, 1000), 500 / math.pi, rel_tol=1e-12)


def test_exitance_is_pi_l():
    assert math.isclose(illuminance.exitance_from_luminance(10), 10 * math.pi, rel_tol=1e-12)


def test_pinhole_magnification():
    assert math.isclose(abs(pinhole.magnification(0.5, 0.05)), 0.1, rel_tol=1e-12)


def test_pinhole_blur_circle_is_d_times_one_plus_si_over_so():
    d, so, si = 0.5e-3, 0.5, 0.05
    assert math.isclose(pinhole.blur_circle_diameter(d, so, si), d * (1 + si / so), rel_tol=1e-12)


def test_airy_first_zero_is_1_22_lambda_n():
    assert math.isclose(diffraction.airy_first_zero_radius(550e-9, 16), 1.2196698912665045 * 550e-9 * 16,
                        rel_tol=1e-9)


def test_airy_encircled_energy_at_first_zero_is_83_8_percent():
    r = diffraction.airy_first_zero_radius(550e-9, 8)
    assert abs(diffraction.airy_encircled_energy(r, 550e-9, 8) - 0.8378) < 5e-4


def test_cutoff_frequency_is_one_over_lambda_n():
    assert math.isclose(diffraction.cutoff_frequency(500e-9, 4), 1 / (500e-9 * 4), rel_tol=1e-12)


def test_diffraction_mtf_is_the_circular_pupil_formula():
    nu = 0.3
    expected = 2 / math.pi * (math.acos(nu) - nu * math.sqrt(1 - nu * nu))
    value = diffraction.diffraction_mtf(nu * diffraction.cutoff_frequency(550e-9, 8), 550e-9, 8)
    assert math.isclose(float(value), expected, rel_tol=1e-9)


def test_hyperfocal_distance_is_f2_over_nc_plus_f():
    f, n, c = 0.05, 8, 30e-6
    assert math.isclose(dof.hyperfocal_distance(f, n, c), f * f / (n * c) + f, rel_tol=1e-9)


def test_defocus_blur_diameter_is_the_similar_triangles_one():
    f, d, s, so = 0.05, 0.05 / 2.8, 1.0, 2.0
    si_focus, si_obj = 1 / (1 / f - 1 / s), 1 / (1 / f - 1 / so)
    expected = d * abs(si_focus - si_obj) / si_obj
    assert math.isclose(dof.defocus_blur_diameter(f, d, s, so), expected, rel_tol=1e-9)


# hostile arguments: every call refuses in one line naming the argument
BAD_CALLS = [
    (thin_lens.image_distance, (0.0, 0.6), "focal_length"), (thin_lens.image_distance, (math.nan, 0.6), "focal_length"),
    (thin_lens.image_distance, (0.05, math.nan), "object_distance"),
    (thin_lens.image_distance, ("50", 0.6), "focal_length"),
    (thin_lens.aperture_diameter, (0.05, 0.0), "f_number"), (thin_lens.aperture_diameter, (0.05, -2), "f_number"),
    (thin_lens.f_number, (0.05, 0.0), "aperture_diameter"), (thin_lens.f_number, (0.05, math.inf), "aperture_diameter"),
    (illuminance.lens_illuminance_f_number, (-100, 2.8), "luminance"),
    (illuminance.lens_illuminance_f_number, (math.nan, 2.8), "luminance"),
    (illuminance.lens_illuminance_f_number, (100, 0), "f_number"),
    (illuminance.lens_illuminance_off_axis, (100, 4, math.pi), "field_angle"),
    (illuminance.on_axis_illuminance_exact, (100, -0.01, 0.05), "aperture_diameter"),
    (illuminance.film_illuminance_exact, (100, 0.01, 0.0), "image_distance"),
    (illuminance.lambertian_reflector_luminance, (1.5, 1000), "reflectance"),
    (illuminance.lambertian_reflector_luminance, (0.5, -1), "illuminance"),
    (diffraction.airy_first_zero_radius, (0.0, 8), "wavelength"),
    (diffraction.airy_first_zero_radius, (550e-9, -8), "working_f"),
    (diffraction.airy_encircled_energy, (-1e-6, 550e-9, 8), "radius"),
    (diffraction.optimal_pinhole, (0.0, 550e-9), "image_distance"),
    (pinhole.blur_circle_diameter, (-0.5e-3, 0.5, 0.05), "pinhole_diameter"),
    (pinhole.magnification, (0.0, 0.05), "object_distance"),
    (dof.hyperfocal_distance, (0.05, 8, 0.0), "blur_diameter"),
    (dof.hyperfocal_distance, (0.05, 0, 30e-6), "f_number"),
    (dof.defocus_blur_diameter, (0.05, 0.01, 0.02, 2.0), "focus_distance"),
]


@pytest.mark.parametrize("function, args, word", BAD_CALLS,
                         ids=[f"{c.values[0].__name__}{c.values[1]}" if hasattr(c, "values") else
                              f"{c[0].__name__}{c[1]}" for c in BAD_CALLS])
def test_a_bad_argument_is_one_line_naming_it(function, args, word):
    with pytest.raises((ValueError, TypeError)) as caught:
        function(*args)
    text = str(caught.value)
    assert "\n" not in text and word in text, text


def test_a_wavelength_in_nm_by_mistake_is_refused():
    # 550 (nm given where metres are expected) would make a 10 km Airy disk
    with pytest.raises(ValueError, match="wavelength"):
        diffraction.airy_first_zero_radius(550, 8)


def test_an_object_in_the_focal_plane_images_at_infinity():
    assert thin_lens.image_distance(F, F) == math.inf


def test_a_virtual_object_follows_the_lens_equation():
    assert math.isclose(thin_lens.image_distance(F, -0.6), 1 / (1 / F + 1 / 0.6), rel_tol=1e-12)
