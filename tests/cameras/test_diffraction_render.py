"""camera.diffraction in the renders: both transport directions agree, pinholes, colour, bad input."""

import numpy as np
import pytest

import imageform as imf
from imageform import measure
from imageform.optics import diffraction
from imageform.validate.bounds import k_factor


def lens_scene(integrator, source_radius=20.0, f_number=16.0, pixels=48, extra=None):
    r1 = diffraction.airy_first_zero_radius(550e-9, f_number) * 1e3
    return {"render": {"integrator": integrator, "max_depth": 2, **(extra or {})},
            "camera": {"type": "thin_lens", "focal_length": 50, "f_number": f_number, "image_distance": 50,
                       "diffraction": True, "film": {"width": 8 * r1, "height": 8 * r1, "pixels": [pixels, pixels]}},
            "objects": [{"type": "disk", "center": [0, 0, 1e5], "radius": source_radius, "normal": [0, 0, -1],
                         "luminance": 1e6}]}


class TestBothDirections:
    def test_camera_and_light_tracing_agree(self):
        """A small disk (its image 10 um, the Airy ring 10.7 um) at f/16: 4 x 4 block means of camera and light
        tracing over 8 seeds each agree within k SE (t with 7 dof, 16 blocks, family-wise 1 %)."""
        blocks = {}
        for integrator, spp in (("path", 256), ("ptracer", 256)):
            films = [imf.render(lens_scene(integrator), spp=spp, seed=s).data.astype(float) for s in range(8)]
            blocks[integrator] = np.array([f.reshape(4, 12, 4, 12).mean(axis=(1, 3)) for f in films])
        k = k_factor(8, 16)
        a, b = blocks["path"], blocks["ptracer"]
        se = np.hypot(a.std(0, ddof=1), b.std(0, ddof=1)) / np.sqrt(8)
        assert np.all(np.abs(a.mean(0) - b.mean(0)) <= k * se + 1e-6 * a.mean()), (a.mean(0), b.mean(0))
        # and diffraction does spread it: without it the image's edge is sharp (the corner blocks are dark)
        sharp = imf.render({**lens_scene("ptracer"), "camera": {**lens_scene("ptracer")["camera"],
                                                                "diffraction": False}}, spp=256).data
        assert sharp.reshape(4, 12, 4, 12).mean(axis=(1, 3))[0, 0] < 0.2 * b.mean(0)[0, 0]

    def test_flux_is_conserved(self):
        """The power that diffraction carries out of the window is the Airy pattern's, not the asymptote's.

        A disk (image radius 10 um) at f/8 on a window 8 r_1 wide: with and without diffraction over 4 seeds.
        The window keeps ``sum(geometric image (x) Airy PSF over the window) / sum(geometric image)``: the
        render without diffraction (its pixels averaged over the seeds) convolved with
        ``diffraction.airy_intensity`` integrated over each pixel (4 x 4 sub-samples, the source spread over
        its pixel), about 0.9596; a render without diffraction keeps 1. Bound: k SE (t, 3 dof, family-wise 1 %)
        plus the model error, the quadrature's change from 2 x 2 to 4 x 4 sub-samples and the Airy power
        beyond the render's deflection table (``1 - EE(v_max)``, which the table redistributes inside)."""
        from scipy.signal import fftconvolve

        ratios, geometric = [], []
        for seed in range(4):
            scene = lens_scene("ptracer", f_number=8.0, pixels=96)
            on = imf.render(scene, spp=16, seed=seed)
            scene["camera"] = {**scene["camera"], "diffraction": False}
            off = imf.render(scene, spp=16, seed=seed).data.astype(float)
            ratios.append(on.data.astype(float).sum() / off.sum())
            geometric.append(off)
        geometric = np.mean(geometric, axis=0)
        n, pitch = len(on.u), float(on.u[1] - on.u[0])                     # mm

        def kept(sub):
            fine = ((np.arange(-n, n + 1)[:, None] + (np.arange(sub) + 0.5)[None] / sub - 0.5) * pitch).ravel()
            xx, yy = np.meshgrid(fine, fine)
            psf = diffraction.airy_intensity(np.hypot(xx, yy) * 1e-3, 550e-9, 8.0) * (pitch / sub * 1e-3) ** 2
            psf = fftconvolve(psf, np.ones((sub, sub)) / sub**2, mode="same")
            kernel = psf.reshape(2 * n + 1, sub, 2 * n + 1, sub).sum(axis=(1, 3))
            return fftconvolve(geometric, kernel)[n:2 * n, n:2 * n].sum() / geometric.sum()

        predicted = kept(4)
        _, omitted = diffraction.fraunhofer_angle_quantiles()
        model_error = abs(predicted - kept(2)) + omitted
        se = np.std(ratios, ddof=1) / np.sqrt(len(ratios))
        bound = k_factor(4, 1) * se + model_error
        assert abs(np.mean(ratios) - predicted) <= bound, (np.mean(ratios), predicted, se, model_error)
        assert abs(1.0 - predicted) > 10 * bound                          # no diffraction would fail


class TestPinhole:
    def test_fraunhofer_pinhole_matches_the_wave_model(self):
        """A 50 um hole at 50 mm (Fresnel number 0.02): the render's half-power diameter is the wave model's."""
        d_hole, s_i = 0.05, 50.0
        expected = diffraction.pinhole_blur_diameter_wave(d_hole * 1e-3, s_i * 1e-3, 550e-9) * 1e3
        scene = {"render": {"integrator": "ptracer", "max_depth": 2},
                 "camera": {"type": "pinhole", "aperture_diameter": d_hole, "image_distance": s_i, "diffraction": True,
                            "film": {"width": 6 * expected, "height": 6 * expected, "pixels": [120, 120]}},
                 "objects": [{"type": "point", "center": [0, 0, 1e7], "radius": 1.0, "luminance": 1e12}]}
        values = []
        for seed in range(4):
            image = imf.render(scene, spp=64, seed=seed)
            values.append(measure.encircled_energy_diameter(image.data.astype(float), image.u, image.v, 0.5))
        # the same estimator on the wave model's film (Fresnel-Kirchhoff, pixel centres; the window cuts the
        # same tail), so the comparison is of the PSFs, not of the window
        u, v = image.u, image.v
        uu, vv = np.meshgrid(u, v)
        curvature = diffraction.aperture_curvature(s_i * 1e-3, 1e4)
        model = diffraction.circular_aperture_psf(np.hypot(uu, vv).ravel() * 1e-3, 550e-9, d_hole * 5e-4,
                                                  s_i * 1e-3, curvature).reshape(uu.shape)
        predicted = measure.encircled_energy_diameter(model, u, v, 0.5)
        se = np.std(values, ddof=1) / 2
        # k for 4 seeds (t, 3 dof) plus a tenth of a pixel for sampling the model at pixel centres
        assert abs(np.mean(values) - predicted) <= k_factor(4, 1) * se + 0.1 * abs(u[1] - u[0]), \
            (np.mean(values), predicted, se, expected)


class TestColour:
    def test_white_point_gives_a_coloured_airy_pattern(self):
        scene = lens_scene("path", source_radius=5.0, extra={"variant": "llvm_ad_spectral"})
        image = imf.render(scene, spp=512)
        r, b = image.channel("R").astype(float), image.channel("B").astype(float)
        u, v = np.meshgrid(image.u, image.v)
        rr = np.hypot(u, v)
        r1 = diffraction.airy_first_zero_radius(550e-9, 16.0) * 1e3
        centre, ring = rr < 0.4 * r1, (rr > 1.2 * r1) & (rr < 1.6 * r1)
        # red light spreads further: the red/blue ratio is higher in the first bright ring than at the centre
        assert r[ring].sum() / b[ring].sum() > 1.15 * r[centre].sum() / b[centre].sum()


class TestBadInput:
    def test_ideal_pinhole(self):
        with pytest.raises(imf.SceneError, match="diffraction needs a finite aperture"):
            imf.load_scene({"camera": {"type": "pinhole", "aperture_diameter": 0, "image_distance": 50,
                                       "diffraction": True, "film": {"width": 1, "height": 1, "pixels": [4, 4]}},
                            "objects": [{"type": "point", "center": [0, 0, 100], "radius": 1, "luminance": 1}]})

    def test_wavelength_without_diffraction_and_out_of_range(self):
        base = lens_scene("path")
        with pytest.raises(imf.SceneError, match="only valid with camera.diffraction"):
            imf.load_scene({**base, "camera": {**base["camera"], "diffraction": False, "wavelength": 500}})
        with pytest.raises(imf.SceneError, match="camera.wavelength = 50"):
            imf.load_scene({**base, "camera": {**base["camera"], "wavelength": 50}})

    def test_spectral_light_tracing_is_refused(self):
        with pytest.raises(ValueError, match="does not pass a path's wavelengths"):
            imf.render(lens_scene("ptracer", extra={"variant": "llvm_ad_spectral"}), spp=1)


class TestEveryCamera:
    @pytest.mark.parametrize("camera", [
        {"type": "thick_lens", "focal_length": 50, "f_number": 16, "image_distance": 50,
         "principal_plane_separation": 5},
        {"type": "compound", "image_distance": 100 * 90 / 190,     # the back focal distance: in focus
         "elements": [{"focal_length": 100, "behind": 0, "diameter": 20},
                      {"focal_length": 100, "behind": 10, "diameter": 3.0}]}], ids=["thick", "compound"])
    def test_both_directions_agree(self, camera):
        """The stop's spread is the same whichever way light is traced (block means, 6 seeds, k from t)."""
        r1 = 10.7e-3
        scene = {"render": {"max_depth": 2},
                 "camera": {**camera, "diffraction": True, "film": {"width": 8 * r1, "height": 8 * r1,
                                                                      "pixels": [32, 32]}},
                 "objects": [{"type": "disk", "center": [0, 0, 1e5], "radius": 20.0, "normal": [0, 0, -1],
                              "luminance": 1e6}]}
        blocks = {}
        for integrator in ("path", "ptracer"):
            films = [imf.render({**scene, "render": {**scene["render"], "integrator": integrator}}, spp=256,
                                seed=s).data.astype(float) for s in range(6)]
            blocks[integrator] = np.array([f.reshape(4, 8, 4, 8).mean(axis=(1, 3)) for f in films])
        a, b = blocks["path"], blocks["ptracer"]
        se = np.hypot(a.std(0, ddof=1), b.std(0, ddof=1)) / np.sqrt(6)
        assert np.all(np.abs(a.mean(0) - b.mean(0)) <= k_factor(6, 16) * se + 1e-6 * a.mean())
        geometric = {**scene, "render": {**scene["render"], "integrator": "ptracer"},
                     "camera": {**scene["camera"], "diffraction": False}}
        sharp = imf.render(geometric, spp=256).data.astype(float).reshape(4, 8, 4, 8).mean(axis=(1, 3))
        assert b.mean(0)[0, 0] > 2 * sharp[0, 0]               # the spread reaches the corners


class TestEdgeMtf:
    def test_gaussian_edge(self):
        """A Gaussian-blurred edge (sigma 4 um) on 2 um pixels: MTF exp(-2 pi^2 sigma^2 nu^2)."""
        from scipy import special

        sigma, pitch, angle = 0.004, 0.002, np.radians(5)
        u = (np.arange(100) + 0.5) * pitch - 0.1
        v = 0.1 - (np.arange(100) + 0.5) * pitch
        uu, vv = np.meshgrid(u, v)
        sub = (np.arange(8) + 0.5) / 8 - 0.5
        film = np.zeros_like(uu)
        for du in sub:
            for dv in sub:
                x = (uu + du * pitch) * np.cos(angle) - (vv + dv * pitch) * np.sin(angle)
                film += 0.5 * (1 + special.erf(x / (np.sqrt(2) * sigma)))
        film /= 64
        nu = np.array([10.0, 30.0, 60.0])
        assert np.allclose(measure.edge_mtf(film, u, v, angle, nu), np.exp(-2 * np.pi**2 * sigma**2 * nu**2),
                           atol=5e-3)
