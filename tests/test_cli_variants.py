"""The imageform command and Mitsuba variant selection."""

import json
import subprocess
import sys

import pytest

from imageform import variants
from imageform.cli import main


class TestCli:
    def test_example(self, capsys):
        assert main(["example", "3"]) == 0
        out = capsys.readouterr().out
        assert "Example 3" in out and "543.908" in out

    def test_help(self):
        done = subprocess.run([sys.executable, "-m", "imageform", "--help"], capture_output=True, text=True)
        assert done.returncode == 0
        for command in ("example", "render", "validate", "figures", "variants", "demo"):
            assert command in done.stdout

    def test_bad_scene_is_one_line_error(self, tmp_path, capsys):
        bad = tmp_path / "bad.toml"
        bad.write_text('[camera]\ntype = "zoom"\n')
        assert main(["render", str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("imageform: error: camera.type = \"zoom\" is invalid") and "\n" not in err

    def test_render_writes_sidecar(self, tmp_path):
        out = tmp_path / "x.exr"
        assert main(["render", "scenes/example6.toml", "--spp", "2", "-o", str(out)]) == 0
        sidecar = json.loads(out.with_suffix(".json").read_text())
        assert {"resolved_scene", "predictions", "opencv", "timing", "render"} <= set(sidecar)
        assert sidecar["opencv"]["dist_coeffs"] == [0.0] * 5
        assert sidecar["photometry"]["white"] == "E" and "illuminant E" in sidecar["photometry"]["rendered"]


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
