"""The bounds module: k from Student t with Sidak's correction, and the model-error terms."""

import math

import numpy as np
import pytest

from imageform import measure
from imageform.validate import bounds
from imageform.validate.claims import Claim, claim, judge, judge_all


class TestKFactor:
    def test_single_check_is_the_t_quantile(self):
        # t_15, two-sided 99 %: 2.946713 (tables)
        assert bounds.k_factor(16, 1, 0.01) == pytest.approx(2.946713, abs=1e-6)

    def test_sidak_rate_compounds_to_the_family_rate(self):
        alpha = bounds.sidak_rate(0.01, 84)
        assert 1 - (1 - alpha) ** 84 == pytest.approx(0.01, rel=1e-12)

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

    def test_float32_error_scales_with_spp(self):
        assert bounds.float32_film_error(1.0, 64) == pytest.approx(64 * 2.0**-25)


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
        claims = [self.base(), self.base(), claim("y", "t", measured=2.0, stderr=0.01, predicted=2.0, unit="")]
        checks = judge_all(claims, 16)
        assert len({c.k for c in checks}) == 1 and checks[0].k == pytest.approx(bounds.k_factor(16, 3))
        assert [c.measurement for c in checks] == ["x", "x", "y"]
        assert isinstance(claims[0], Claim)
