"""The Seidel spherical-aberration sum with its aspheric terms, against the real rays and the Cartesian oval."""

import pytest

from imageform.optics import lens
from imageform.optics.lens.aberrations import quartic_departure, seidel_spherical, spherical_aberration_sum

N = 1.5


def singlet(stop_mm, rear):
    """A plano-convex singlet (mm) behind its stop, the rear surface of radius -25 mm with the keys ``rear``."""
    return lens.prescription_from_table({"surfaces": [
        {"stop": True, "diameter": stop_mm, "thickness": 1}, {"radius": 0, "thickness": 4, "n": N, "diameter": 18},
        {"radius": -25, "diameter": 18, **rear}]})


def third_order_rms(p):
    """The RMS spot radius at the paraxial focus from S_I: |S_I / (2 n' u')| / 2 (<rho^6> = 1/4 over the pupil)."""
    u = lens.marginal_ray(p)[1][-1]
    return abs(spherical_aberration_sum(p) / (2 * u)) / 2


def real_rms(p):
    z = p.last_vertex + lens.first_order(p).back_focal_distance
    return lens.spot_rms_radius(p, ("angle", 0.0), z, samples=201)[0]


def test_the_cartesian_hyperboloid_has_no_third_order_spherical_aberration():
    """Born & Wolf sec. 4.2.3: the rear hyperboloid of conic -n^2 images the collimated beam in the glass
    perfectly, so its aspheric term cancels the sphere's S_I (a sign error would double it)."""
    sphere = spherical_aberration_sum(singlet(8, {}))
    assert abs(sphere) > 0
    assert abs(spherical_aberration_sum(singlet(8, {"conic": -N * N}))) < 1e-12 * abs(sphere)


@pytest.mark.parametrize("rear", [{}, {"conic": -1.0}, {"conic": 1.0}, {"aspheric": [0.0, 2e-5]},
                                  {"aspheric": [1e-3, -1e-5]}, {"conic": -1.0, "aspheric": [2e-4, 1e-5]}])
def test_the_third_order_spot_is_the_real_rays_limit(rear):
    """The real rays' RMS spot at the paraxial focus (the kernel's trace) over the third-order one from S_I tends
    to 1 as the aperture shrinks: the remainder is of higher order (relative ~h^2: at least halved when the stop
    halves), and under 5 % at a 2 mm stop."""
    errors = [abs(third_order_rms(p) / real_rms(p) - 1) for p in (singlet(4, rear), singlet(2, rear))]
    assert errors[1] < 0.05 and errors[1] < 0.5 * errors[0]


def test_the_quartic_departure_of_a_conic_and_of_an_r2_term():
    """A conic's r^4 term beyond its vertex sphere is k c^3 / 8; an r^2 term a_1 moves the paraxial sphere to c +
    2 a_1, whose r^4 term (c + 2 a_1)^3 / 8 is then subtracted."""
    c = 40.0
    assert quartic_departure(c, -1.0) == pytest.approx(-c ** 3 / 8, rel=1e-15)
    assert quartic_departure(c, 0.0, (0.5, 2.0)) == pytest.approx(c ** 3 / 8 + 2.0 - (c + 1.0) ** 3 / 8, rel=1e-12)
    assert seidel_spherical([c, -c], [0.0, 0.0], [1.0, N], [N, 1.0], 1e-3, [0.0, 0.0]) == \
        seidel_spherical([c, -c], [0.0, 0.0], [1.0, N], [N, 1.0], 1e-3)
