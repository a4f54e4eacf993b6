"""The ISP's colour arithmetic against values written here: the sRGB encoding (IEC 61966-2-1), CIEDE2000 (Sharma
et al. 2005's test data), the Bradford adaptation (its published matrix), the camera responses (an independent
photon integral) and the constrained CCM fit (against an independent elimination of the constraint)."""

import numpy as np
import pytest

from imageform.isp import ccm, colorchecker, pipeline

pytestmark = pytest.mark.filterwarnings("ignore:Aligning")

# IEC 61966-2-1: 8-bit codes and the linear values that decode to them, ((V + 0.055) / 1.055)^2.4 with
# V = code / 255 (and V / 12.92 below 0.04045), printed to 7 digits; plus linear values whose 8-bit code is
# tabulated: 18 % grey -> 46.1 % (117.65 -> 118), 0.5 -> 73.5 % (187.52 -> 188), the toe's end 0.0031308 -> 0.04045
SRGB_CODES = [(0.0, 0), (0.0003035, 1), (0.0030353, 10), (0.0031308, 10), (0.0318960, 50), (0.1274377, 100),
              (0.18, 118), (0.1811642, 118), (0.2158605, 128), (0.5, 188), (0.5028865, 188), (0.5775804, 200),
              (0.9559734, 250), (1.0, 255)]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_srgb_encoding_matches_iec_61966_2_1_to_8_bit_rounding(dtype):
    linear = np.array([x for x, _ in SRGB_CODES], dtype)
    codes = np.rint(pipeline.encode_srgb(linear).astype(np.float64) * 255).astype(int)
    assert codes.tolist() == [c for _, c in SRGB_CODES]


def test_srgb_encoding_toe_is_linear_with_slope_12_92():
    x = np.array([1e-4, 1e-3, 3e-3])
    assert np.allclose(pipeline.encode_srgb(x), 12.92 * x, rtol=1e-9)


# Sharma, Wu, Dalal (2005), Table 1: pairs 1, 7, 13, 17, 19, 25 and 34 with their CIEDE2000
SHARMA = [((50.0, 2.6772, -79.7751), (50.0, 0.0, -82.7485), 2.0425),
          ((50.0, 0.0, 0.0), (50.0, -1.0, 2.0), 2.3669),
          ((50.0, 2.49, -0.001), (50.0, -2.49, 0.0011), 7.2195),
          ((50.0, 2.5, 0.0), (73.0, 25.0, -18.0), 27.1492),
          ((50.0, 2.5, 0.0), (50.0, 3.1736, 0.5854), 1.0000),
          ((60.2574, -34.0099, 36.2677), (60.4626, -34.1751, 39.4387), 1.2644),
          ((2.0776, 0.0795, -1.1350), (0.9033, -0.0636, -0.5514), 0.9082)]


def test_delta_e_2000_matches_sharma_test_data():
    a = np.array([p[0] for p in SHARMA])
    b = np.array([p[1] for p in SHARMA])
    assert np.allclose(colorchecker.delta_e_2000(a, b), [p[2] for p in SHARMA], atol=5e-5)


# independent references: colour-science's tables aligned to 1 nm and read linearly between the nodes (what the
# scene's spectra are), integrated by trapezoids on a 0.01 nm grid (below 1e-8 of the exact integrals); the
# Bradford cone matrix as published (Lam 1985); the sRGB white's chromaticity (IEC 61966-2-1); SI h and c
BRADFORD = np.array([[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]])
D65_XY = (0.3127, 0.3290)
H_C = 6.62607015e-34 * 299792458.0
NM = np.arange(360, 831, 1.0)
FINE = np.linspace(360, 830, 47001)


def _table(sd):
    import colour

    values = np.asarray(sd.copy().align(colour.SpectralShape(360, 830, 1)).values, float)
    if values.ndim == 1:
        return np.interp(FINE, NM, values)
    return np.stack([np.interp(FINE, NM, values[:, k]) for k in range(values.shape[1])], -1)


def _independent_xyz(illuminant):
    """24 x 3 XYZ of the patches under ``illuminant`` (white Y = 1), and the illuminant's own XYZ."""
    import colour

    cmfs = _table(colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"])
    e = _table(colour.SDS_ILLUMINANTS[illuminant])
    patches = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    norm = np.trapezoid(e * cmfs[:, 1], FINE)
    xyz = np.array([[np.trapezoid(_table(patches[n]) * e * cmfs[:, k], FINE) for k in range(3)]
                    for n in colorchecker.PATCH_NAMES]) / norm
    return xyz, np.array([np.trapezoid(e * cmfs[:, k], FINE) for k in range(3)]) / norm


@pytest.mark.parametrize("illuminant", ["A", "D50", "D65"])
def test_reference_colours_match_an_independent_bradford_adaptation(illuminant):
    """reference_xyz / reference_lab against the published cone matrix and independent integrals: the only
    differences are the integrals' (< 1e-8) and the matrix's 4 printed decimals, which colour-science uses as
    printed (so below 1e-9 too): 1e-7 in XYZ, and 4e-5 in L*a*b* (|dL*/dY| <= 116/3 Y^(-2/3) < 400 for the
    darkest patch, Y > 0.03; a* and b* alike)."""
    import colour

    xyz, white = _independent_xyz(illuminant)
    x, y = D65_XY
    target = np.array([x / y, 1.0, (1 - x - y) / y])
    gain = (BRADFORD @ target) / (BRADFORD @ white)
    expected = xyz @ (np.linalg.inv(BRADFORD) @ np.diag(gain) @ BRADFORD).T
    assert np.allclose(colorchecker.reference_xyz(illuminant), expected, rtol=0, atol=1e-7)
    assert np.allclose(colorchecker.reference_lab(illuminant), colour.XYZ_to_Lab(expected, D65_XY), rtol=0, atol=4e-5)


def test_constrained_fit_matches_an_elimination_of_the_constraint():
    rng = np.random.default_rng(7)
    cam = rng.uniform(0.02, 1.0, (24, 3))
    target = cam @ rng.normal(0, 0.5, (3, 3)) + rng.normal(0, 0.05, (24, 3))
    fitted = ccm.fit_ccm(cam, target)
    # independent: m = (m1, m2, 1 - m1 - m2) makes the row an unconstrained 2-parameter least squares
    design = cam[:, :2] - cam[:, 2:3]
    for i in range(3):
        m12, *_ = np.linalg.lstsq(design, target[:, i] - cam[:, 2], rcond=None)
        assert np.allclose(fitted[i], [m12[0], m12[1], 1 - m12.sum()], atol=1e-10)
    assert np.allclose(fitted.sum(axis=1), 1.0, atol=1e-12)


def test_weighted_fit_ignores_zero_weight_patches():
    rng = np.random.default_rng(3)
    cam = rng.uniform(0.02, 1.0, (10, 3))
    true = np.array([[1.5, -0.3, -0.2], [-0.2, 1.4, -0.2], [0.1, -0.6, 1.5]])
    target = cam @ true.T
    target[0] += 5.0
    assert np.allclose(ccm.fit_ccm(cam, target, np.r_[0.0, np.ones(9)]), true, atol=1e-10)


@pytest.mark.parametrize("camera,target,message", [
    (np.ones((24, 2)), np.ones((24, 2)), "N x 3"),
    (np.ones((24, 3)), np.ones((24, 3)), "span"),
    (np.full((24, 3), np.nan), np.ones((24, 3)), "finite"),
])
def test_fit_refuses_bad_input_in_one_line(camera, target, message):
    with pytest.raises(ValueError, match=message) as info:
        ccm.fit_ccm(camera, target)
    assert "\n" not in str(info.value)


def test_camera_responses_match_an_independent_photon_integral():
    """camera_responses = int E rho lambda / (h c) eta_k dlambda (per m^2 and unit E), against trapezoids of
    colour-science's tables; model error: the 0.25 nm sampling of E rho (QUADRATURE_STEP_NM, below 1e-5)."""
    import colour

    from imageform.sensor.spectral import load_sensitivity

    s = load_sensitivity("Nikon 5100 (NPL)")
    e = _table(colour.SDS_ILLUMINANTS["A"])
    eta = np.stack([np.interp(FINE, s.wavelengths_nm, s.curves[:, k], left=0, right=0) for k in range(3)], -1)
    patches = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    expected = np.array([np.trapezoid((e * _table(patches[n]) * FINE * 1e-9 / H_C)[:, None] * eta, FINE, axis=0)
                         for n in colorchecker.PATCH_NAMES])
    got = colorchecker.camera_responses(s, "A")
    assert np.all(np.abs(got / expected - 1) < 1e-5)
    white = np.trapezoid((e * FINE * 1e-9 / H_C)[:, None] * eta, FINE, axis=0)
    assert np.all(np.abs(colorchecker.white_response(s, "A") / white - 1) < 1e-5)


def test_auto_ccm_keeps_white_and_is_the_constrained_least_squares_fit():
    """The auto CCM: the white-balance gains are the independent white's ratios, the matrix keeps white (rows
    sum to 1), and it is the least-squares fit of the white-balanced responses to the references under that
    constraint (an independent elimination of the constraint on independent responses and references). Model
    error: the responses' 1e-5 and the references' 1e-7 (relative); random perturbations of that size move
    the fitted matrix by at most 2.7e-5 (20 draws): the bound is 1e-4."""
    import colour

    from imageform.sensor.spectral import load_sensitivity

    s = load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.6)
    matrix, gains = ccm.auto_ccm(s, "D65")
    e = _table(colour.SDS_ILLUMINANTS["D65"])
    eta = np.stack([np.interp(FINE, s.wavelengths_nm, s.curves[:, k], left=0, right=0) for k in range(3)], -1)
    white = np.trapezoid((e * FINE)[:, None] * eta, FINE, axis=0)
    assert gains[1] == 1.0 and np.allclose(gains, white[1] / white, rtol=1e-5, atol=0)
    assert np.allclose(matrix.sum(axis=1), 1.0, atol=1e-12)
    patches = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    cam = np.array([np.trapezoid((e * _table(patches[n]) * FINE)[:, None] * eta, FINE, axis=0)
                    for n in colorchecker.PATCH_NAMES]) * (white[1] / white) / white[1]
    xyz, d65 = _independent_xyz("D65")
    x, y = D65_XY
    target_white = np.array([x / y, 1.0, (1 - x - y) / y])
    gain = (BRADFORD @ target_white) / (BRADFORD @ d65)
    target = xyz @ (np.linalg.inv(BRADFORD) @ np.diag(gain) @ BRADFORD).T
    # the matrix derived from the sRGB (Rec. 709) primaries and white, as colour-science derives BT.709's (its
    # "sRGB" space carries IEC 61966-2-1's matrix rounded to 4 decimals, 4e-5 away)
    target = target @ np.asarray(colour.RGB_COLOURSPACES["ITU-R BT.709"].matrix_XYZ_to_RGB).T
    design = cam[:, :2] - cam[:, 2:3]
    for i in range(3):
        m12, *_ = np.linalg.lstsq(design, target[:, i] - cam[:, 2], rcond=None)
        assert np.allclose(matrix[i], [m12[0], m12[1], 1 - m12.sum()], rtol=0, atol=1e-4)


def test_srgb_matrices_are_colour_sciences_derived_bt709():
    """imageform's one XYZ <-> linear sRGB pair against colour-science's BT.709 (derived from the same
    primaries and white) to rounding, and against IEC 61966-2-1's printed 4-decimal matrix to its rounding."""
    import colour

    from imageform import spectra

    bt709 = colour.RGB_COLOURSPACES["ITU-R BT.709"]
    assert np.allclose(spectra.XYZ_FROM_LINEAR_SRGB, bt709.matrix_RGB_to_XYZ, rtol=0, atol=1e-12)
    assert np.allclose(spectra.LINEAR_SRGB_FROM_XYZ, bt709.matrix_XYZ_to_RGB, rtol=0, atol=1e-12)
    printed = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    assert np.allclose(spectra.XYZ_FROM_LINEAR_SRGB, printed, rtol=0, atol=5e-5)
    rgb = np.array([[0.2, 0.5, 0.9], [1.0, 1.0, 1.0]])
    assert np.allclose(spectra.linear_srgb_from_xyz(spectra.xyz_from_linear_srgb(rgb)), rgb, atol=1e-12)
    assert np.allclose(spectra.luminance_from_linear_srgb(rgb), rgb @ printed[1], atol=5e-5)


def test_the_patch_names_are_colour_sciences_chart():
    import colour

    from imageform import spectra

    assert spectra.PATCH_NAMES == tuple(colour.SDS_COLOURCHECKERS[spectra.CHART])


def test_the_srgb_transfer_functions_are_colour_sciences():
    """imageform's encoding and decoding (written out: colour-science costs 1.9 s to import) against
    colour-science's ``cctf_encoding`` and ``cctf_decoding`` over [0, 1], both branches and the breakpoints."""
    import colour

    from imageform.isp.pipeline import decode_srgb, encode_srgb

    x = np.concatenate([np.linspace(0.0, 0.01, 2001), np.linspace(0.0, 1.0, 20001), [0.0031308, 0.04045]])
    assert np.allclose(encode_srgb(x), colour.cctf_encoding(x, function="sRGB"), rtol=0, atol=1e-12)
    # decoding is float32 (the picture's type): a power and three operations, each within half an ulp (2^-25 of
    # values up to 1), so within 4 ulps of the float64 reference: 4 x 2^-23 = 4.8e-7
    assert np.allclose(decode_srgb(x), colour.cctf_decoding(x, function="sRGB"), rtol=0, atol=4.8e-7)
    assert encode_srgb(x.astype(np.float32)).dtype == np.float32 and decode_srgb(x).dtype == np.float32
    assert np.allclose(decode_srgb(encode_srgb(x)), x, rtol=0, atol=4.8e-7)
