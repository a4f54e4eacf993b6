"""The wave model of a circular aperture: quadrature against closed forms, limits, and an outside library."""

import math

import numpy as np
import pytest

from imageform.optics import diffraction as d

LAM = 550e-9


class TestAiry:
    def test_unit_power(self):
        r = np.linspace(0, 400 * LAM * 8, 200001)
        power = np.trapezoid(2 * np.pi * r * d.airy_intensity(r, LAM, 8.0), r)
        # the tail beyond 400 lambda N holds 2/(pi v) = 2 / (pi * 400 pi) = 5.1e-4
        assert power == pytest.approx(1 - 2 / (np.pi**2 * 400), abs=2e-5)

    def test_first_zero_and_its_encircled_energy(self):
        r1 = d.airy_first_zero_radius(LAM, 16.0)
        assert r1 / (LAM * 16) == pytest.approx(1.21967, abs=1e-5)
        assert d.airy_intensity(r1, LAM, 16.0) < 1e-12 * d.airy_intensity(0.0, LAM, 16.0)
        assert d.airy_encircled_energy(r1, LAM, 16.0) == pytest.approx(0.83778, abs=1e-5)

    @pytest.mark.parametrize("value", [-1.0, float("nan")])
    def test_invalid(self, value):
        with pytest.raises(ValueError, match="radius|wavelength"):
            d.airy_intensity(value, LAM, 8.0)
        with pytest.raises(ValueError, match="working_f_number"):
            d.airy_intensity(1e-6, LAM, value)


class TestMtf:
    def test_against_the_hankel_transform_of_the_psf(self):
        """MTF = |2 pi int PSF(r) J0(2 pi nu r) r dr|, by quadrature of the Airy PSF."""
        from scipy import special

        n_w = 16.0
        r = np.linspace(0, 2000 * LAM * n_w, 400001)
        psf = d.airy_intensity(r, LAM, n_w)
        for fraction in (0.1, 0.3, 0.5, 0.8):
            nu = fraction * d.cutoff_frequency(LAM, n_w)
            otf = np.trapezoid(2 * np.pi * r * psf * special.j0(2 * np.pi * nu * r), r)
            assert otf == pytest.approx(d.diffraction_mtf(nu, LAM, n_w), abs=2e-3)

    def test_zero_beyond_cutoff(self):
        assert d.diffraction_mtf(1.1 * d.cutoff_frequency(LAM, 8.0), LAM, 8.0) == 0.0


class TestCircularAperturePsf:
    def test_focused_is_airy(self):
        r = np.linspace(0, 60e-6, 50)
        a, z = 1.5625e-3, 0.05
        assert np.allclose(d.circular_aperture_psf(r, LAM, a, z), d.airy_intensity(r, LAM, z / (2 * a)), rtol=1e-8,
                           atol=1e-6 * d.airy_intensity(0.0, LAM, z / (2 * a)))

    def test_unit_power_when_defocused(self):
        a, z = 1e-3, 0.05
        c = 20e-6 / (z * z)       # 20 um of defocus
        n_w = z / (2 * a)
        # out to v = pi r / (lambda N_w) = 100 pi, 100 samples per lambda N_w (the rings' spacing); the power
        # beyond is the Airy tail J0(v)^2 + J1(v)^2 = 2 / (pi v) + O(v^-2) = 2 / (pi^2 100) = 2.0e-3, known to
        # about 1e-5 (the defocus is 0.015 Fresnel zones: the tail is the edge's, the Airy one)
        r = np.linspace(0, 100 * LAM * n_w, 10001)
        psf = d.circular_aperture_psf(r, LAM, a, z, c)
        assert np.trapezoid(2 * np.pi * r * psf, r) == pytest.approx(1 - 2 / (np.pi**2 * 100), abs=5e-4)

    def test_large_defocus_is_the_geometric_blur_circle(self):
        """Many Fresnel zones: the half-power radius tends to that of a uniform disk of diameter 2 a |c| z."""
        a, z = 5e-3, 0.05
        c = 5e-3 / (z * z)        # a 5 mm defocus at f/5: N_F = a^2 c / lambda = 91 zones
        assert d.fresnel_number(a, c, LAM) > 90
        disk = a * abs(c) * z     # radius of the geometric blur circle
        # the half-power radius within 2 % of disk / sqrt(2): the encircled energy (monotone there) crosses
        # one half between 0.98 and 1.02 of it (1000 samples of the PSF out to 1.02 disk / sqrt(2), 0.36 um apart,
        # finer than the 0.2 lambda N_w = 0.55 um of the ripples)
        below, above = d.encircled_energy(np.array([0.98, 1.02]) * disk / math.sqrt(2), LAM, a, z, c, samples=1000)
        assert below < 0.5 < above, (below, above)

    def test_pinhole_limits(self):
        # a 20 um hole at 55 mm (Example 5): Fraunhofer, the Airy half-power diameter 1.0696 lambda N_w
        small = d.pinhole_blur_diameter_wave(20e-6, 0.055, LAM)
        assert small == pytest.approx(2 * 0.5348 * LAM * 0.055 / 20e-6, rel=0.01)
        # a 2 mm hole: geometric, d / sqrt(2)
        big = d.pinhole_blur_diameter_wave(2e-3, 0.055, LAM)
        assert big == pytest.approx(2e-3 / math.sqrt(2), rel=0.02)


class TestOptimalPinhole:
    def test_optimum_and_the_rules(self):
        """S_I = 50 mm, distant object, 550 nm: the wave model's best hole for the half-power diameter, beside
        Rayleigh's 1.9 sqrt(lambda S_I) and Petzval's sqrt(2 lambda S_I) (rules, measured against it)."""
        best, blur = d.optimal_pinhole(0.05, LAM)
        scale = math.sqrt(LAM * 0.05)
        assert best / scale == pytest.approx(1.493, abs=0.01)   # d_opt = 0.248 mm: 1.49 sqrt(lambda S_I)
        for rule in (d.rayleigh_pinhole_diameter(0.05, LAM), d.petzval_pinhole_diameter(0.05, LAM)):
            assert d.pinhole_blur_diameter_wave(rule, 0.05, LAM) > blur
        # the notes' d (1 - M) keeps falling as the hole shrinks; the wave blur rises again
        assert d.pinhole_blur_diameter_wave(best / 3, 0.05, LAM) > 1.5 * blur


class TestFraunhoferTable:
    def test_inverse_of_the_encircled_energy(self):
        table, omitted = d.fraunhofer_angle_quantiles(1024, 2000.0)
        assert omitted == pytest.approx(2 / (np.pi * 2000), rel=0.02)
        u = np.linspace(0, 1 - omitted, 1025)
        from scipy import special

        ee = 1 - special.j0(table) ** 2 - special.j1(table) ** 2
        assert np.allclose(ee[:-1], u[:-1], atol=2e-4)


class TestOutsideLibrary:
    def test_prysm_psf_matches(self):
        """prysm (a well-kept wave-optics library) propagates a circular pupil with a defocus phase to the focal
        plane by a matrix DFT; its radial PSF matches circular_aperture_psf."""
        prysm = pytest.importorskip("prysm")
        from prysm.coordinates import cart_to_polar, make_xy_grid
        from prysm.geometry import circle
        from prysm.propagation import focus_fixed_sampling

        diameter_mm, efl_mm, lam_um = 3.125, 50.0, 0.55        # f/16
        n = 512
        x, y = make_xy_grid(n, diameter=diameter_mm * 1.02)
        r_pupil, _ = cart_to_polar(x, y)
        pupil = circle(diameter_mm / 2, r_pupil).astype(float)
        dx_pupil = float(x[0, 1] - x[0, 0])
        for defocus_waves in (0.0, 1.0):
            rho = r_pupil / (diameter_mm / 2)
            field = pupil * np.exp(2j * np.pi * defocus_waves * rho**2)
            out_dx_um, samples = 0.5, 256
            psf = np.abs(focus_fixed_sampling(field, dx_pupil, efl_mm, lam_um, out_dx_um, samples)) ** 2
            xo, yo = make_xy_grid(samples, dx=out_dx_um)
            ro, _ = cart_to_polar(xo, yo)
            psf = psf / psf.sum()                                    # both normalised on the same window
            a, z = diameter_mm / 2 * 1e-3, efl_mm * 1e-3
            # W020 = defocus_waves * lambda at the rim: curvature c with pi c a^2 / lambda = 2 pi W020 / lambda
            c = -2 * defocus_waves * lam_um * 1e-6 / a**2
            radii, where = np.unique(ro, return_inverse=True)       # the grid's symmetry: each radius once
            ours = d.circular_aperture_psf(radii * 1e-6, lam_um * 1e-6, a, z, c)[where].reshape(ro.shape)
            ours = ours / ours.sum()
            core = ro < 40
            assert np.max(np.abs(psf[core] - ours[core])) < 0.01 * ours.max(), defocus_waves
        assert prysm.__version__


class TestWorkingFNumber:
    def test_one_to_one_doubles_the_f_number(self):
        """The bellows factor: at magnification M a thin lens of f-number N works at N (1 + |M|); f/4 at 1:1
        (object and film 100 mm from a 50 mm lens) works at f/8."""
        from imageform.optics import thin_lens

        s_i = float(thin_lens.image_distance(0.05, 0.1))
        assert d.thin_lens_working_f_number(s_i, 0.05 / 4) == pytest.approx(8.0, rel=1e-12)

    def test_immersion_is_the_numerical_aperture(self):
        """N_w = 1 / (2 NA) with NA = n' u' (paraxial): a cone of NA 0.25 in oil (n' = 1.5) works at f/2."""
        assert d.working_f_number(0.25 / 1.5, 1.5) == pytest.approx(2.0, rel=1e-12)

    @pytest.mark.parametrize(("args", "name"), [((0.0,), "marginal_slope"), ((np.inf,), "marginal_slope"),
                                                ((0.1, 0.9), "image_index")])
    def test_refused(self, args, name):
        with pytest.raises(ValueError, match=rf"^{name} = .* is out of range"):
            d.working_f_number(*args)
