"""The wave-optics PSF of a real lens (:mod:`imageform.optics.lens.psf`)."""

import math
import re

import numpy as np
import pytest

from imageform import resources
from imageform.optics import lens as real_lens
from imageform.optics.lens.psf import (
    encircled_energy,
    psf,
    psf_centroid,
    psf_peak,
    strehl,
    wavefront,
    wavefront_psf,
    wavefront_strehl,
)

LAMBDA = 550e-9


@pytest.fixture(scope="module")
def dgauss():
    return real_lens.load_prescription(resources.scenes_folder() / "lenses" / "dgauss.50mm.dat")


def _stopped(p, n):
    return p.with_stop(real_lens.stop_diameter_for_f_number(p, n, LAMBDA))


def test_encircled_energy_is_the_exact_disk_integral():
    # a uniform disk pupil on a 24-point lattice, FFT at Q = 2. Independently of the FFT, the power of U(x) =
    # sum_n P_n exp(i k L_n . x) within a disk of radius r is the pair sum sum_nn' P_n P_n' 2 pi r J1(q r) / q,
    # q = k |L_n - L_n'| (pi r^2 at q = 0), over T^2 sum |P|^2 per period T = lambda / dL: the two must agree to
    # rounding
    from scipy import special

    n, a = 24, 0.02
    step = 2 * a / (n - 1) * 1.01
    axis = (np.arange(n) - (n - 1) / 2) * step
    pupil = (axis[None, :] ** 2 + axis[:, None] ** 2 <= a * a).astype(float)
    padded = np.zeros((2 * n, 2 * n))
    padded[:n, :n] = pupil
    image = np.fft.fftshift(np.abs(np.fft.ifft2(padded)) ** 2)
    pitch = LAMBDA / (2 * n * step)
    gl, gm = np.meshgrid(axis, axis)
    pts = np.stack([gl[pupil > 0], gm[pupil > 0]], axis=-1)
    q = 2 * math.pi / LAMBDA * np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)
    period = LAMBDA / step
    for r in (0.3 * LAMBDA / a, 0.61 * LAMBDA / a, 2.0 * LAMBDA / a):
        with np.errstate(invalid="ignore", divide="ignore"):
            disk = np.where(q > 0, 2 * math.pi * r * special.j1(q * r) / np.where(q > 0, q, 1.0), math.pi * r * r)
        exact = disk.sum() / (period ** 2 * len(pts))
        assert encircled_energy(image, pitch, [r])[0] == pytest.approx(exact, abs=1e-10)


def test_psf_peak_is_the_airy_peak_times_the_strehl_ratio(dgauss):
    """The PSF's peak per unit area (its samples over pitch^2: unit power) is the Strehl ratio times the Airy peak
    of unit power, pi / (4 (lambda N_w)^2) (Born & Wolf 8.5.2), at f/8 on axis, at the default pitch
    and at a finer one: a wrong pitch enters squared, a wrong normalisation directly (the Strehl ratio comes from
    the wavefront, not from the PSF's grid). Model error: (1) the Airy peak takes the paraxial N_w, the PSF the
    real rays' pupil on the reference sphere, whose power and extent differ by factors of cos U' (sin U' = 1 /
    (2 N_w)): at most sin^2 U' of the peak; (2) the peak density of a sampled pupil is its sampled area over the
    true one, A_s / A, and a disk digitised on cells of side s (at least 62 across its diameter D: 64 pupil samples,
    a margin of a cell each side) differs in area by at most its perimeter times a cell's diagonal, |A_s / A - 1|
    <= 2 sqrt2 s / (D / 2) <= 4 sqrt2 / 62."""
    for n in (8.0,):
        p = _stopped(dgauss, n)
        n_w = real_lens.working_f_number(p, math.inf, LAMBDA)
        airy = math.pi / (4 * (LAMBDA * n_w) ** 2)
        s = strehl(p, ("angle", 0.0), LAMBDA, pupil_samples=64)
        bound = 1 / (2 * n_w) ** 2 + 4 * math.sqrt(2) / 62
        for pitch in (None, 0.35 * LAMBDA * n_w):
            image, step = psf(p, ("angle", 0.0), LAMBDA, pupil_samples=64, pitch=pitch)
            peak, _ = psf_peak(image, step)
            assert abs(peak / step ** 2 / airy - s) <= bound, (n, pitch, peak / step ** 2 / airy, s)


def test_strehl_agrees_with_marechal_for_a_small_aberration(dgauss):
    # f/8 on axis: sigma ~ lambda/90. Strehl = |<exp(i phi)>|^2 = exp(-var phi) up to the fourth cumulant, so
    # |S - exp(-var)| <= var^2 (phi = 2 pi W / lambda, var = its variance over the pupil)
    p = _stopped(dgauss, 8.0)
    wf = wavefront(p, ("angle", 0.0), LAMBDA, pupil_samples=64)
    var = (2 * math.pi * wf.rms() / LAMBDA) ** 2
    s = wavefront_strehl(wf, 128)
    assert 0.9 < s < 1
    assert abs(s - math.exp(-var)) <= var ** 2


@pytest.mark.slow
def test_psf_centroid_is_the_ray_spot_centroid(dgauss):
    # the first moment of |U|^2 is the pupil average of -grad W: the real rays' mean landing point (Fourier
    # derivative theorem), here with coma 10 deg off axis at f/4. The wave average weights the rays by the ray
    # density over cos (the Debye measure): against the flux weights of the spot diagram that differs by
    # (1 - cos U') at most, times the spot's RMS radius; plus the FFT window's truncation (1 % of the RMS)
    p = _stopped(dgauss, 4.0)
    theta = math.radians(10.0)
    image, pitch = psf(p, ("angle", theta), LAMBDA, pupil_samples=64)
    wf = wavefront(p, ("angle", theta), LAMBDA, pupil_samples=64)
    z = wf.image_plane_z
    rms, centroid = real_lens.spot_rms_radius(p, ("angle", theta), z, LAMBDA, samples=301)
    wave_c = psf_centroid(image, pitch)
    offset = np.asarray(centroid) - np.asarray(wf.reference[:2])
    sin_u = 1 / (2 * real_lens.working_f_number(p, math.inf, LAMBDA))
    bound = (1 - math.sqrt(1 - sin_u ** 2) + 0.01) * rms
    assert abs(offset[1]) > 5 * bound          # the coma's shift is resolved
    assert abs(wave_c[1] - offset[1]) <= bound
    assert abs(wave_c[0] - offset[0]) <= bound


def test_peak_between_samples():
    x = (np.arange(64) - 32) * 0.25
    g = np.exp(-((x[None, :] - 0.1) ** 2 + (x[:, None] + 0.05) ** 2))
    value, (px, py) = psf_peak(g, 0.25)
    # the last zoom's grid is 1/64 sample: the peak is off by at most 1/128 sample per axis, the value by
    # |I''| / 2 (d_x^2 + d_y^2) with |I''| = 2
    d = 0.25 / 128
    assert abs(value - 1) <= 2 * d * d + 1e-9
    assert abs(px - 0.1) <= d and abs(py + 0.05) <= d


@pytest.mark.parametrize("kwargs, match", [
    ({"wavelength": 550.0}, "wavelength"),
    ({"pupil_samples": 8}, "pupil_samples"),
    ({"pitch": 1e-3}, "pitch"),
    ({"amplitude": "gauss"}, "amplitude"),
    ({"pupil": "virtual"}, "pupil"),
])
def test_bad_input_is_refused(dgauss, kwargs, match):
    args = {"wavelength": LAMBDA, "pupil_samples": 32} | kwargs
    lam = args.pop("wavelength")
    with pytest.raises(ValueError, match=match):
        psf(dgauss, ("angle", 0.0), lam, **args)


def test_strehl_of_a_stopped_down_lens_is_one(dgauss):
    assert strehl(_stopped(dgauss, 22.0), ("angle", 0.0), LAMBDA, pupil_samples=48) > 0.9999


@pytest.mark.slow
def test_the_lens_report_draws_the_psf_and_mtf_per_field(tmp_path, dgauss):
    import json

    from imageform.procedures.lens_report import WAVE_PUPIL_SAMPLES, write_lens_report

    path = resources.scenes_folder() / "lenses" / "dgauss.50mm.dat"
    report = write_lens_report(path, tmp_path / "report", f_number=8.0)
    names = {p.name for p in (tmp_path / "report").iterdir()}
    assert {"psf.png", "psf.pdf", "mtf.png", "mtf.pdf"} <= names
    data = json.loads((tmp_path / "report" / "first_order.json").read_text())
    wave = data["wave_psf"]
    assert [round(w["field_deg"], 6) for w in wave] == [round(s["field_deg"], 6) for s in data["spots"]]
    p = report["prescription"]
    expected = strehl(p, ("angle", 0.0), real_lens.D_LINE, image_distance=report["image_distance"],
                      pupil_samples=WAVE_PUPIL_SAMPLES)
    assert wave[0]["strehl"] == pytest.approx(expected, rel=1e-9)
    assert all(0 < w["strehl"] <= 1 for w in wave)
    assert "Strehl" in (tmp_path / "report" / "first_order.txt").read_text()


def test_a_near_point_is_imaged_at_its_paraxial_image(dgauss):
    # a point 1 m away at f/22: the default image plane is its paraxial image (not the focus of infinity), where
    # the residual wavefront is as small as for infinity (Strehl > 0.999); on the focus of infinity it is
    # defocused by 2.6 mm / 1 m: W_rms = dz / (8 sqrt 3 N^2) ~ 0.4 um, far below Strehl 0.5
    p = _stopped(dgauss, 22.0)
    field = ("point", (0.0, 0.0, -1.0))
    assert strehl(p, field, LAMBDA, pupil_samples=32) > 0.999
    infinity = real_lens.image_distance(p, math.inf, LAMBDA)
    assert strehl(p, field, LAMBDA, pupil_samples=32, image_distance=infinity) < 0.5


@pytest.mark.parametrize("field, hint", [
    (("height", 0.01), "a field is (\"angle\", theta)"),
    (0.01, "for a field angle write (\"angle\", 0.01)"),
    (("angle", 2.0), "|theta| < pi/2"),
    (("point", (0.0, 0.0)), "(\"point\", (x, y, z))"),
])
def test_a_field_that_is_not_one_is_refused_saying_what_a_field_is(dgauss, field, hint):
    with pytest.raises(ValueError, match=r"^field = ") as error:
        psf(_stopped(dgauss, 8.0), field, LAMBDA, pupil_samples=32)
    assert hint in str(error.value) and "\n" not in str(error.value)


def _needed_samples(message):
    found = re.search(r"pupil_samples >= (\d+)", message)
    assert found, message
    return int(found.group(1))


def test_a_window_that_cannot_hold_the_blur_is_refused(dgauss):
    # image_distance = 0: the plane at the last vertex, 36 mm in front of the focus: at f/8 the geometric blur (the
    # ray spot) is ~4.5 mm across, where 64 pupil samples give a window lambda / dL ~ 0.09 mm. The window must hold
    # 1.2 x the blur: n >= 1.2 W D_L / lambda with D_L ~ 1 / N_w the exit pupil's angular width seen from the
    # plane (its diameter over its distance: paraxial), past the 2048 allowed; the refusal says so and to move the
    # plane towards the focus
    p = _stopped(dgauss, 8.0)
    with pytest.raises(ValueError, match="window") as error:
        psf(p, ("angle", 0.0), LAMBDA, image_distance=0.0, pupil_samples=64)
    message = str(error.value)
    assert "\n" not in message and "image_distance = 0.0 m" in message
    assert "more than the 2048 allowed" in message and "nearer the focus" in message
    spot, _ = real_lens.spot_diagram(p, ("angle", 0.0), p.last_vertex, LAMBDA, samples=201)
    blur = 2 * float(np.max(np.hypot(spot[:, 0], spot[:, 1])))
    fo = real_lens.first_order(p, LAMBDA)
    d_l = fo.exit_pupil_diameter / abs(p.last_vertex - fo.exit_pupil_position)
    assert _needed_samples(message) == pytest.approx(1.2 * blur * d_l / LAMBDA, rel=0.1)


def test_the_sampling_a_refusal_names_gives_a_psf_that_holds_the_blur(dgauss):
    # 2.5 mm behind the focus at f/8: a defocused disk of radius R (the ray spot's, about the chief ray's image).
    # 48 samples are refused; the number n the refusal names is accepted, and its window holds the blur: the PSF at
    # twice the window (2n samples) has the same encircled energies, to within the energy that could wrap round
    # (the 2n PSF's beyond the n window's half-width); inside R / 2 it is the geometric spot's share, to within the
    # diffraction blur of the ring's edge: |dEE| <= 2 pi r rho(r) lambda N_w with rho <= 1 / (pi R^2) the spot's
    # density: lambda N_w / R at R / 2 (plus the spot's 1 % sampling of that share)
    p = _stopped(dgauss, 8.0)
    focus = real_lens.image_distance(p, math.inf, LAMBDA)
    plane = focus + 2.5e-3
    with pytest.raises(ValueError, match="window") as error:
        psf(p, ("angle", 0.0), LAMBDA, image_distance=plane, pupil_samples=48)
    n = _needed_samples(str(error.value))
    assert 48 < n <= 512
    # the wavefront itself reports it (valid, reason, the samples needed), and every PSF of it is refused
    wf = wavefront(p, ("angle", 0.0), LAMBDA, image_distance=plane, pupil_samples=48)
    assert not wf.valid and wf.reason == str(error.value) and wf.window_samples == n
    assert wf.window < 1.2 * wf.blur
    with pytest.raises(ValueError, match="window"):
        wavefront_psf(wf, 2 * len(wf.l))
    with pytest.raises(ValueError, match="window"):
        wavefront_strehl(wf, 2 * len(wf.l))
    image, pitch = psf(p, ("angle", 0.0), LAMBDA, image_distance=plane, pupil_samples=n)
    wide, wide_pitch = psf(p, ("angle", 0.0), LAMBDA, image_distance=plane, pupil_samples=2 * n)
    spot, w = real_lens.spot_diagram(p, ("angle", 0.0), p.last_vertex + plane, LAMBDA, samples=401)
    r = np.hypot(spot[:, 0], spot[:, 1])
    big = float(r.max())
    n_w = real_lens.working_f_number(p, math.inf, LAMBDA)
    half = 0.5 * image.shape[0] * pitch
    assert big < half / 1.2
    radii = [big / 2, big, big + 1.22 * LAMBDA * n_w]
    wrapped = 1.0 - encircled_energy(wide, wide_pitch, [half])[0]
    assert wrapped < 0.05
    assert np.max(np.abs(encircled_energy(image, pitch, radii) - encircled_energy(wide, wide_pitch, radii))) <= wrapped
    geometric = float(np.sum(w[r <= big / 2]) / np.sum(w))
    # the spot's rays lie on a 401-wide grid across the pupil (spacing 2R/401): the grid cells a circle crosses hold
    # at most 2 x spacing / R = 4/401 of them, the geometric fraction's discretisation error
    assert encircled_energy(image, pitch, [big / 2])[0] == pytest.approx(geometric, abs=LAMBDA * n_w / big + 4 / 401)


def test_an_image_plane_in_front_of_the_lens_is_refused_with_the_valid_range(dgauss):
    with pytest.raises(ValueError, match=r"image_distance = -1.0 m is out of range: .* must be >= ") as error:
        psf(_stopped(dgauss, 8.0), ("angle", 0.0), LAMBDA, image_distance=-1.0, pupil_samples=32)
    assert "\n" not in str(error.value)
