"""Tests of imageform.optics.illuminance: exact view-factor forms and eqs. (27)-(30)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from imageform.optics import illuminance, thin_lens


def view_factor_by_quadrature(a, h, r, n=600):
    """F = (1/pi) int cos(t1) cos(t2) / s^2 dA over the disk, polar midpoint rule (independent check)."""
    rho = (np.arange(n) + 0.5) / n * a
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    rho, phi = np.meshgrid(rho, phi, indexing="ij")
    dx = rho * np.cos(phi) - r
    dy = rho * np.sin(phi)
    s2 = dx**2 + dy**2 + h**2
    integrand = h**2 / s2**2 / np.pi  # cos t1 = cos t2 = h / s
    return float(np.sum(integrand * rho) * (a / n) * (2 * np.pi / (2 * n)))


class TestDiskViewFactor:
    @pytest.mark.parametrize("a, h, r", [(1.0, 1.0, 0.0), (0.01, 0.05, 0.02), (0.5, 1.0, 2.0), (0.2, 0.1, 0.2)])
    def test_against_quadrature(self, a, h, r):
        assert illuminance.disk_view_factor(a, h, r) == pytest.approx(view_factor_by_quadrature(a, h, r), rel=2e-5)

    def test_on_axis_sin2(self):
        assert illuminance.disk_view_factor(0.3, 0.4) == pytest.approx(0.3**2 / (0.3**2 + 0.4**2))

    @given(st.floats(1e-3, 10), st.floats(1e-3, 10), st.floats(0, 10))
    def test_bounded(self, a, h, r):
        f = illuminance.disk_view_factor(a, h, r)
        assert 0 <= f <= 1

    def test_small_disk_cos4(self):
        a, h = 1e-6, 1.0
        for phi in np.radians([10, 45, 70]):
            f = illuminance.disk_view_factor(a, h, h * np.tan(phi))
            assert f == pytest.approx(a**2 / h**2 * np.cos(phi) ** 4, rel=1e-9)

    @pytest.mark.parametrize("name, args", [("disk_radius", (0.0, 1.0)), ("distance", (1.0, -1.0)),
                                            ("offset", (1.0, 1.0, -0.1)), ("offset", (1.0, 1.0, np.nan))])
    def test_invalid(self, name, args):
        with pytest.raises(ValueError, match=name):
            illuminance.disk_view_factor(*args)


class TestParaxialForms:
    def test_eq27_is_first_order_of_exact(self):
        for d in (1e-3, 1e-2):
            exact = illuminance.on_axis_illuminance_exact(1.0, d, 0.05)
            paraxial = illuminance.lens_illuminance_paraxial(1.0, d, 0.05)
            # exact = paraxial / (1 + (d/2S)^2)
            assert exact == pytest.approx(paraxial / (1 + (d / 0.1) ** 2), rel=1e-12)

    @given(st.floats(0.7, 22), st.floats(-2, 0))
    def test_eq28_equals_eq27(self, f_number, m):
        f = 0.05
        d = thin_lens.aperture_diameter(f, f_number)
        s_i = thin_lens.image_distance_for_magnification(f, m)
        assert illuminance.lens_illuminance_f_number(1.0, f_number, m) == pytest.approx(
            illuminance.lens_illuminance_paraxial(1.0, d, s_i))

    def test_example6(self):
        lum = illuminance.lambertian_reflector_luminance(0.5, 1000.0)
        assert lum == pytest.approx(500 / np.pi)
        assert illuminance.lens_illuminance_distant_object(lum, 2.8) == pytest.approx(15.9, abs=0.05)
        assert illuminance.lens_illuminance_distant_object_exitance(500.0, 2.8) == pytest.approx(15.94, abs=0.005)

    def test_off_axis_cos4_and_printed_cos3(self):
        phi = np.radians(30)
        on = illuminance.lens_illuminance_f_number(1.0, 2.0)
        # cos(30 deg)^4 = 9/16 and cos^3 = 3 sqrt(3)/8: golden numbers
        assert illuminance.lens_illuminance_off_axis(1.0, 2.0, phi) == pytest.approx(on * 9 / 16)
        assert illuminance.lens_illuminance_off_axis_as_printed(1.0, 2.0, phi) == pytest.approx(on * 3 * np.sqrt(3) / 8)

    def test_magnification_one_rejected(self):
        with pytest.raises(ValueError, match="magnification = 1.0"):
            illuminance.lens_illuminance_f_number(1.0, 2.0, 1.0)


class TestLambertian:
    def test_exitance_roundtrip(self):
        assert illuminance.luminance_from_exitance(illuminance.exitance_from_luminance(7.0)) == pytest.approx(7.0)

    @pytest.mark.parametrize("rho", [-0.1, 1.1, np.nan])
    def test_reflectance_range(self, rho):
        with pytest.raises(ValueError, match="reflectance"):
            illuminance.lambertian_reflector_luminance(rho, 1000.0)
