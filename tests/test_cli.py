"""The imageform command: help, examples, one-line errors, the render sidecar."""

import json
import subprocess
import sys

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
