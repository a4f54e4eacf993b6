"""Mitsuba variant selection: the environment override, the fastest working variant, the probe."""

import pytest

from imageform import variants


class TestVariants:
    def test_env_override(self, monkeypatch):
        monkeypatch.setenv(variants.ENV_VARIABLE, "scalar_rgb")
        assert variants.select_variant("mono") == "scalar_rgb"

    def test_unknown_variant(self):
        with pytest.raises(ValueError, match="variant = 'cuda_ad_nonsense' is not available"):
            variants.select_variant("mono", "cuda_ad_nonsense")

    @pytest.mark.parametrize("works, chosen", [((False, True, True), "llvm_ad_mono"),
                                               ((True, True, True), "cuda_ad_mono"),
                                               ((False, False, True), "scalar_rgb")])
    def test_auto_picks_the_fastest_working(self, monkeypatch, works, chosen):
        names = ("cuda_ad_mono", "llvm_ad_mono", "scalar_rgb")
        fake = dict(zip(names, ((ok, "probe") for ok in works), strict=True))
        monkeypatch.setattr(variants, "probe_report", lambda kind, refresh=False: fake)
        monkeypatch.delenv(variants.ENV_VARIABLE, raising=False)
        assert variants.select_variant("mono") == chosen

    def test_probe_runs_in_subprocess(self):
        ok, reason = variants.probe("not_a_variant")
        assert not ok and "not compiled" in reason

    def test_channel_kind(self):
        assert variants.channel_kind("llvm_ad_spectral") == "spectral"
        with pytest.raises(ValueError):
            variants.channel_kind("weird")

    def test_invalid_kind(self):
        with pytest.raises(ValueError, match="kind = 'hdr'"):
            variants.probe_report("hdr")
