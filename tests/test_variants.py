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


class TestNoCudaDevice:
    """``imageform variants`` on a machine without a GPU says so, not drjit's raw ImportError."""

    RAW = ("ImportError: jit_init_thread_state(): the CUDA backend hasn't been initialized. Make sure to call "
           "jit_init() to properly initialize this backend.")

    def test_probe_says_no_cuda_device(self, monkeypatch):
        import subprocess

        def fake_run(*args, **kwargs):
            return subprocess.CompletedProcess(args, 1, stdout="", stderr="Traceback ...\n" + self.RAW)

        monkeypatch.setattr(variants, "available_variants", lambda: ["cuda_ad_mono"])
        monkeypatch.setattr(variants.subprocess, "run", fake_run)
        ok, reason = variants.probe("cuda_ad_mono")
        assert not ok
        assert reason.startswith("no CUDA device") and "ImportError" not in reason

    def test_cached_raw_reason_is_worded(self, monkeypatch, capsys):
        from types import SimpleNamespace

        from imageform.commands import variants as command

        cache = {"results": {v: [False, f"exit status 1: {self.RAW}"] if v.startswith("cuda") else [True, "ok"]
                             for names in variants.CANDIDATES.values() for v in names}}
        monkeypatch.setattr(variants, "_load_cache", lambda: cache)
        assert command.main(SimpleNamespace(refresh=False)) == 0
        out = capsys.readouterr().out
        assert "no CUDA device" in out and "jit_init_thread_state" not in out
