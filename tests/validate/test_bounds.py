"""The bounds module: k from Student t with Sidak's correction, and the model-error terms."""

import math

import numpy as np
import pytest

from imageform import measure
from imageform.validate import bounds
from imageform.validate.claims import Skip, claim, judge, judge_all, missing_optional


class TestKFactor:
    def test_single_check_is_the_t_quantile(self):
        # t_15, two-sided 99 %: 2.946713 (tables)
        assert bounds.k_factor(16, 1, 0.01) == pytest.approx(2.946713, abs=1e-6)

    def test_sidak_rate_golden(self):
        # 1 - sqrt(1 - 0.0975) = 1 - 0.95 exactly; one check keeps the family rate; 1 - 0.99^(1/100) = 1.0049831e-4
        assert bounds.sidak_rate(0.0975, 2) == pytest.approx(0.05, rel=1e-12)
        assert bounds.sidak_rate(0.01, 1) == pytest.approx(0.01, rel=1e-12)
        assert bounds.sidak_rate(0.01, 100) == pytest.approx(1.0049830824e-4, rel=1e-9)

    @pytest.mark.parametrize("checks, rate", [(1, 0.01), (3, 0.01), (84, 0.01), (100, 0.05)])
    def test_k_against_the_closed_form_t_distribution(self, checks, rate):
        """k from an independent t: for odd degrees of freedom the two-sided probability P(|T| <= t) has the
        closed form of Abramowitz & Stegun 26.7.3; a family of independent checks at k all pass with
        probability P^checks, which must be 1 - rate."""
        assert two_sided_t(bounds.k_factor(16, checks, rate), 15) ** checks == pytest.approx(1 - rate, abs=1e-9)

    def test_familywise_rate_by_simulation(self):
        # 84 checks of a correct model with 16 batches each: the share of runs with any |t| > k is about 1 %
        rng = np.random.default_rng(3)
        k = bounds.k_factor(16, 84)
        runs = 4000
        x = rng.standard_normal((runs, 84, 16))
        t = x.mean(axis=2) / (x.std(axis=2, ddof=1) / 4)
        rate = float(np.mean(np.any(np.abs(t) > k, axis=1)))
        # binomial SE of the rate at 1 %: sqrt(0.01 * 0.99 / 4000) = 0.0016; 4 SE
        assert abs(rate - 0.01) <= 4 * math.sqrt(0.01 * 0.99 / runs), rate

    @pytest.mark.parametrize("batches", [1, 0, 2.5, True])
    def test_invalid_batches(self, batches):
        with pytest.raises(ValueError, match="batches"):
            bounds.k_factor(batches)

    @pytest.mark.parametrize("rate", [0.0, 1.0, float("nan"), -0.1])
    def test_invalid_rate(self, rate):
        with pytest.raises(ValueError, match="family_rate"):
            bounds.sidak_rate(rate, 3)


class TestSpotSamplingError:
    def test_bounds_synthetic_box_filtered_disks(self):
        """Uniform disks of 4-20 pixels, box-filtered at random sub-pixel offsets: the second-moment diameter
        (pitch^2/12 removed) stays within the stated bound of the true diameter."""
        rng = np.random.default_rng(7)
        pitch, n, sub = 1.0, 64, 16
        u = (np.arange(n) + 0.5 - n / 2) * pitch
        worst = 0.0
        for _ in range(40):
            diameter = rng.uniform(4, 20)
            cu, cv = rng.uniform(-0.5, 0.5, 2)
            fine = (np.arange(n * sub) + 0.5) / sub - n / 2
            uu, vv = np.meshgrid(fine, fine)
            disk = ((uu - cu) ** 2 + (vv - cv) ** 2 <= (diameter / 2) ** 2).astype(float)
            film = disk.reshape(n, sub, n, sub).mean(axis=(1, 3))
            measured = measure.second_moment_diameter(film, u, -u)
            error = abs(measured - diameter)
            worst = max(worst, error / bounds.spot_sampling_error(pitch, diameter))
        assert worst <= 1.0, worst

    @pytest.mark.parametrize("spp", [64, 256, 1024])
    def test_float32_error_bounds_a_float32_film_sum(self, spp):
        """The stated bound holds for a float32 running sum of ``spp`` near-equal samples (random ones in
        +-10 %, and equal ones, whose roundings share a direction), and is not vacuous: the equal samples
        reach more than 1/25 of it (measured: 0.047-0.097)."""
        rng = np.random.default_rng(spp)
        worst_random = 0.0
        for _ in range(5):
            worst_random = max(worst_random, float32_sum_error(rng.uniform(0.9, 1.1, spp)))
        equal = float32_sum_error(np.full(spp, 1 / 3))
        bound = bounds.float32_film_error(1.0, spp)
        assert worst_random <= bound and equal <= bound, (worst_random, equal, bound)
        assert equal >= bound / 25, (equal, bound)


class TestJudge:
    def base(self, **kw):
        return claim("x", "t", measured=1.0, stderr=0.01, predicted=1.0, unit="", **kw)

    def test_confirmed_and_failed(self):
        assert judge(self.base(), 4.0).status == "confirmed"
        assert judge(claim("x", "t", measured=1.1, stderr=0.01, predicted=1.0, unit=""), 4.0).status == "failed"

    def test_render_erratum_needs_a_disagreeing_printed_value(self):
        assert judge(self.base(printed_value=2.0, correct="c"), 4.0).status == "erratum"
        assert judge(self.base(printed_value=1.01, correct="c"), 4.0).status == "confirmed"

    def test_a_missing_number_is_no_evidence(self):
        with pytest.raises(ValueError, match="missing number"):
            judge(self.base(correct="c"), 4.0)
        with pytest.raises(ValueError, match="derivation"):
            self.base(printed_value=float("nan"))

    def test_derivation_needs_a_reason(self):
        with pytest.raises(ValueError, match="derivation"):
            self.base(evidence="derivation", correct="c")
        assert judge(self.base(evidence="derivation", correct="c", evidence_note="n"), 4.0).status == "erratum"

    def test_nan_measurement_refused(self):
        with pytest.raises(ValueError, match="measured"):
            claim("x", "t", measured=float("nan"), stderr=0.1, predicted=1.0, unit="")

    def test_one_loop_uses_one_k(self):
        # three claims at the default family rate 0.01, 16 batches: k = 3.48205 (the closed-form t below,
        # P(|T_15| <= k) = 0.99^(1/3), solved by bisection)
        claims = [self.base(), self.base(), claim("y", "t", measured=2.0, stderr=0.01, predicted=2.0, unit="")]
        checks = judge_all(claims, 16)
        assert [c.k for c in checks] == pytest.approx([3.48205] * 3, abs=1e-5)
        assert two_sided_t(checks[0].k, 15) ** 3 == pytest.approx(0.99, abs=1e-9)
        # at k = 3.482 a claim 3.4 SE off passes and one 3.6 SE off fails
        edge = judge_all([self.base(), claim("z", "t", measured=1.034, stderr=0.01, predicted=1.0, unit=""),
                          claim("w", "t", measured=1.036, stderr=0.01, predicted=1.0, unit="")], 16)
        assert [c.status for c in edge] == ["confirmed", "confirmed", "failed"]

    def test_measurement_names(self):
        """Claims with bit-identical (value, SE, unit) share the first one's id as their measurement; a named
        measurement keeps its name; the same numbers in another unit are another measurement."""
        claims = [self.base(), self.base(), claim("y", "t", measured=1.0, stderr=0.01, predicted=1.0, unit="mm"),
                  claim("z", "t", measured=1.0, stderr=0.01, predicted=1.0, unit="", measurement="centroid")]
        assert [c.measurement for c in judge_all(claims, 16)] == ["x", "x", "y", "centroid"]
        assert [c.measurement for c in claims] == ["", "", "", "centroid"]    # the claims are not changed

    def test_approximation_statuses_and_error(self):
        """A stated approximation: confirmed while the printed value agrees within the bound, else
        ``approximation`` with the relative error of the printed value, (printed - measured) / measured."""
        near = judge(self.base(printed_value=1.02, approximation=True), 4.0)     # bound 0.04
        assert near.status == "confirmed" and near.approximation_error == pytest.approx(0.02)
        far = judge(self.base(printed_value=1.25, approximation=True), 4.0)
        assert far.status == "approximation" and far.approximation_error == pytest.approx(0.25)
        below = judge(claim("x", "t", measured=2.0, stderr=0.01, predicted=2.0, unit="", printed_value=1.5,
                            approximation=True), 4.0)
        assert below.status == "approximation" and below.approximation_error == pytest.approx(-0.25)
        # the model must agree first: an approximation whose measurement misses the model has failed
        missed = judge(claim("x", "t", measured=1.3, stderr=0.01, predicted=1.0, unit="", printed_value=1.3,
                             approximation=True), 4.0)
        assert missed.status == "failed"
        # printed_rounding widens only the printed comparison (a value printed to 0.05 lux)
        rounded = judge(self.base(printed_value=1.07, approximation=True, printed_rounding=0.05), 4.0)
        assert rounded.status == "confirmed"
        assert judge(self.base(printed_value=1.07, approximation=True), 4.0).status == "approximation"
        # not an approximation: no approximation error is reported
        assert judge(self.base(printed_value=1.25, correct="c"), 4.0).approximation_error is None


class TestSkipped:
    def test_skipped_rows_follow_and_take_no_part_in_k(self):
        claims = [claim("x", "t", measured=1.0, stderr=0.01, predicted=1.0, unit="")]
        checks = judge_all(claims, 16, skipped=[Skip("lens_calibration", "calibration", "needs OpenCV")])
        assert [c.status for c in checks] == ["confirmed", "skipped"]
        assert checks[0].k == pytest.approx(2.946713, abs=1e-6)     # one judged claim: t_15 two-sided 99 %
        row = checks[1].to_json()
        assert row["evidence_note"] == "needs OpenCV" and row["measured"] is None and row["tolerance"] is None

    @pytest.mark.parametrize("module, package", [("cv2", "opencv-python-headless"), ("optiland.optic", "optiland"),
                                                 ("prysm", "prysm")])
    def test_missing_optional_names_the_package(self, module, package):
        reason = missing_optional(ModuleNotFoundError(f"No module named {module!r}", name=module))
        assert f"pip install {package}" in reason

    @pytest.mark.parametrize("error", [ModuleNotFoundError("No module named 'scipy'", name="scipy"),
                                       ImportError("cannot import name 'x' from 'cv2'", name="cv2"),
                                       ValueError("cv2")])
    def test_other_errors_are_no_skip(self, error):
        assert missing_optional(error) is None


def two_sided_t(t, dof):
    """P(|T| <= t) for Student's t with odd ``dof`` >= 3, Abramowitz & Stegun 26.7.3:
    (2/pi) (theta + sin(theta) (cos(theta) + 2/3 cos^3(theta) + ... + (2*4*...*(dof-3))/(1*3*...*(dof-2))
    cos^(dof-2)(theta))), theta = atan(t / sqrt(dof))."""
    assert dof % 2 == 1 and dof >= 3
    theta = math.atan(t / math.sqrt(dof))
    term, series = math.cos(theta), math.cos(theta)
    for j in range(3, dof - 1, 2):
        term *= (j - 1) / j * math.cos(theta) ** 2
        series += term
    return 2 / math.pi * (theta + math.sin(theta) * series)


def float32_sum_error(samples):
    """Relative error of a float32 running sum (one addition per sample, as a film pixel accumulates)."""
    samples = np.asarray(samples, dtype=np.float32)
    total = np.float32(0.0)
    for x in samples:
        total = np.float32(total + x)
    exact = float(np.sum(samples.astype(np.float64)))
    return abs(float(total) - exact) / exact
