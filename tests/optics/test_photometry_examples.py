"""Tests of imageform.optics.photometry and the worked examples 1-6."""

import re

import numpy as np
import pytest

from imageform.optics import examples, photometry


class TestPhotometry:
    def test_efficacy_of_e_golden(self):
        # K_m * sum(y_bar, 360-830 nm, 1 nm) / 470 nm = 683.002 * 106.8569 / 470 = 155.28 lm/W (CIE 015 tables)
        assert photometry.luminous_efficacy("E") == pytest.approx(155.28, abs=0.01)

    def test_roundtrip(self):
        for spectrum in ("E", "D65", "A"):
            assert photometry.radiance_to_luminance(photometry.luminance_to_radiance(100.0, spectrum),
                                                    spectrum) == pytest.approx(100.0)
            assert photometry.irradiance_to_illuminance(photometry.illuminance_to_irradiance(5.0, spectrum),
                                                        spectrum) == pytest.approx(5.0)

    def test_unknown_spectrum(self):
        with pytest.raises(ValueError, match="spectrum = 'Z9'"):
            photometry.luminous_efficacy("Z9")

    def test_negative(self):
        with pytest.raises(ValueError, match="luminance = -1.0"):
            photometry.luminance_to_radiance(-1.0)


class TestWorkedExamples:
    # (example, row, expected value in display units, abs tolerance)
    GOLDEN = [
        (1, "traced rays at z = f, spread", 0.0, 1e-12),
        (2, "image distance S_I", 33.333, 1e-3),
        (2, "image plane shift S_I - f", 8.333, 1e-3),
        (2, "magnification M = -S_I/S_O", -0.3333, 1e-4),
        (3, "lens diameter D", 17.857, 1e-3),
        (3, "object distance S_O = f (M-1)/M", 550.0, 1e-9),
        (3, "half depth of field Delta S_O = S_O C/(D |M|)", 6.16, 1e-9),
        (3, "exact near limit (corrected eq. 19a)", 543.908, 1e-3),
        (3, "exact far limit (corrected eq. 19a)", 556.230, 1e-3),
        (5, "E_pinhole / L_O (eq. 7)", 1.0385e-7, 1e-11),
        (5, "E_thin_lens / L_O (eq. 27), D = 17.9 mm", 0.08279, 1e-5),
        (6, "object luminance L_O = rho E / pi", 159.155, 1e-3),
        (6, "sensor illuminance pi L_O / (4 F^2)", 15.944, 1e-3),
    ]

    @pytest.mark.parametrize("number, name, value, tol", GOLDEN)
    def test_golden(self, number, name, value, tol):
        assert examples.example(number).row(name).value == pytest.approx(value, abs=tol)

    # rows where the notes' printed number must agree with the model
    AGREE = [(2, "image distance S_I"), (2, "magnification M = -S_I/S_O"), (3, "half depth of field Delta S_O = "
             "S_O C/(D |M|)"), (3, "field of view 2 R_I / |M|"), (5, "E_pinhole / L_O (eq. 7)"),
             (5, "gain (D / d)^2"), (6, "sensor illuminance pi L_O / (4 F^2)"), (4, "max distance of images of A, "
             "B, C from image plane")]
    # rows that show an erratum: the printed number differs
    DIFFER = [(2, "magnification by eq. (14) as printed"), (3, "half depth of field by eq. (18b) as printed"),
              (3, "eq. (19a) as printed, far limit"), (5, "E_thin_lens / L_O with the printed D = 19.7 mm"),
              (6, "object luminance L_O = rho E / pi")]

    @pytest.mark.parametrize("number, name", AGREE)
    def test_agrees(self, number, name):
        assert examples.example(number).row(name).agrees is True

    @pytest.mark.parametrize("number, name", DIFFER)
    def test_differs(self, number, name):
        assert examples.example(number).row(name).agrees is False

    def test_every_example_formats(self):
        for n in range(1, 7):
            text = examples.example(n).format()
            assert text.startswith(f"Example {n}:") and not re.search(r"\bnan\b", text.lower())

    @pytest.mark.parametrize("bad", [0, 7, -1])
    def test_invalid_number(self, bad):
        with pytest.raises(ValueError, match=f"number = {bad}"):
            examples.example(bad)

    def test_exact_illuminance_below_paraxial(self):
        row_exact = examples.example(6).row("sensor illuminance exact, pi L sin^2(alpha)").value
        row_parax = examples.example(6).row("sensor illuminance pi L_O / (4 F^2)").value
        assert row_exact / row_parax == pytest.approx(1 / (1 + 1 / (4 * 2.8**2)), rel=1e-9)
        assert np.isfinite(row_exact)
