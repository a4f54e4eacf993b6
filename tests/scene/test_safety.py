"""No file lost, no runaway, no traceback: every item of the render command's care for the user's files."""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.scene import output as output_module
from imageform.scene.output import OutputError, check_output, commit_render, render_to_files

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "example2.toml"
SMALL = {"render": {"spp": 2, "integrator": "path"},
         "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                    "film": {"width": 8, "height": 8, "pixels": [16, 16]}},
         "objects": [{"type": "plane", "center": [0, 0, 500], "size": [400, 400], "luminance": 100}]}


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "imageform", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def one_line_error(result, *fragments):
    lines = [x for x in result.stderr.splitlines() if not x.startswith("imageform: rendering")]
    assert len(lines) == 1 and lines[0].startswith("imageform: error:"), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def scene_copy(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scene")
    path = folder / "s.toml"
    path.write_text(SCENE.read_text())
    return path


class TestOutputRefused:
    @pytest.mark.parametrize("name", ["result.json", "out.png", "noext"])
    def test_not_an_exr_name(self, tmp_path, name, scene_copy, cli_in_process):
        r = cli_in_process("render", scene_copy, "-o", tmp_path / name, "--spp", "1")
        one_line_error(r, "must be a file name ending in .exr")
        assert list(tmp_path.iterdir()) == []

    def test_the_scene_itself(self, tmp_path, cli_in_process):
        scene = tmp_path / "s.exr"   # a scene file named like the output: refused as the scene file
        scene.write_text(SCENE.read_text())
        before = scene.read_bytes()
        one_line_error(cli_in_process("render", scene, "-o", scene), "is an input of this command")
        assert scene.read_bytes() == before
        scene_json = tmp_path / "t.json"
        scene_json.write_text(SCENE.read_text())
        one_line_error(cli_in_process("render", scene_json, "-o", tmp_path / "t.exr"), "is an input of this command")
        assert scene_json.read_text() == SCENE.read_text()

    def test_directory_and_fifo(self, tmp_path, scene_copy, cli_in_process):
        (tmp_path / "d.exr").mkdir()
        one_line_error(cli_in_process("render", scene_copy, "-o", tmp_path / "d.exr"), "is a directory")
        os.mkfifo(tmp_path / "f.exr")
        one_line_error(cli_in_process("render", scene_copy, "-o", tmp_path / "f.exr", "--force"), "not a regular file")
        assert (tmp_path / "f.exr").is_fifo()

    def test_foreign_files_need_force(self, tmp_path, scene_copy, cli_in_process):
        exr, side = tmp_path / "x.exr", tmp_path / "x.json"
        exr.write_text("my notes")
        one_line_error(cli_in_process("render", scene_copy, "-o", exr, "--spp", "1"), "not written by imageform",
                       "--force")
        assert exr.read_text() == "my notes"
        exr.unlink()
        side.write_text('{"mine": 1}')
        one_line_error(cli_in_process("render", scene_copy, "-o", exr, "--spp", "1"), "sidecar",
                       "not written by imageform")
        assert side.read_text() == '{"mine": 1}' and not exr.exists()
        r = cli_in_process("render", scene_copy, "-o", exr, "--spp", "1", "--force")
        assert r.returncode == 0, r.stderr
        assert imf.read_exr(exr).metadata["imageform:spp"] == 1 and "resolved_scene" in json.loads(side.read_text())
        # its own files are replaced without --force
        assert cli_in_process("render", scene_copy, "-o", exr, "--spp", "2").returncode == 0
        assert imf.read_exr(exr).metadata["imageform:spp"] == 2

    def test_unwritable_folder_is_found_before_rendering(self, monkeypatch):
        # /proc refuses new files even to root, whom os.access answers "yes": the check must try
        called = []
        monkeypatch.setattr(output_module, "render", lambda *a, **k: called.append(1))
        with pytest.raises(OutputError, match="not writable"):
            render_to_files(imf.load_scene(SMALL), Path("/proc/o.exr"))
        assert not called

    def test_folder_below_a_file(self, tmp_path):
        (tmp_path / "file").write_text("x")
        with pytest.raises(OutputError, match="cannot be created"):
            check_output(tmp_path / "file" / "o.exr")


class TestCommit:
    def test_failed_sidecar_keeps_the_old_pair(self, tmp_path, monkeypatch):
        scene = imf.load_scene(SMALL)
        exr, side, _, _ = render_to_files(scene, tmp_path / "o.exr", spp=1, seed=1)
        old = exr.read_bytes(), side.read_bytes()

        def failing_json(data):
            raise OSError("no space left on device")

        monkeypatch.setattr(output_module, "json_text", failing_json)
        with pytest.raises(OSError, match="no space"):
            render_to_files(scene, exr, spp=2, seed=2)
        assert (exr.read_bytes(), side.read_bytes()) == old
        assert sorted(p.name for p in tmp_path.iterdir()) == ["o.exr", "o.json"]

    def test_failed_rename_restores_the_old_exr(self, tmp_path, monkeypatch):
        scene = imf.load_scene(SMALL)
        exr, side, _, _ = render_to_files(scene, tmp_path / "o.exr", spp=1, seed=1)
        old = exr.read_bytes(), side.read_bytes()
        real_replace = os.replace

        def replace(src, dst):
            if str(dst).endswith(".json"):
                raise OSError("rename failed")
            return real_replace(src, dst)

        monkeypatch.setattr(os, "replace", replace)
        with pytest.raises(OSError, match="rename failed"):
            render_to_files(scene, exr, spp=2, seed=2)
        monkeypatch.setattr(os, "replace", real_replace)
        assert (exr.read_bytes(), side.read_bytes()) == old
        assert sorted(p.name for p in tmp_path.iterdir()) == ["o.exr", "o.json"]

    def test_concurrent_commits_never_mix_runs(self, tmp_path):
        scene = imf.load_scene(SMALL)
        images = {seed: imf.render(scene, spp=1, seed=seed) for seed in (1, 2)}
        exr, side = tmp_path / "o.exr", tmp_path / "o.json"
        errors = []

        def writer(seed):
            try:
                for _ in range(15):
                    commit_render(images[seed], exr, side, {"seed": seed, "version": "x", "resolved_scene": {}})
            except Exception as error:  # noqa: BLE001
                errors.append(error)

        threads = [threading.Thread(target=writer, args=(seed,)) for seed in (1, 2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert not errors
        assert imf.read_exr(exr).metadata["imageform:seed"] == json.loads(side.read_text())["seed"]
        assert sorted(p.name for p in tmp_path.iterdir()) == ["o.exr", "o.json"]

    def test_files_get_the_umask_mode(self, tmp_path):
        """The EXR and its sidecar get the mode of the umask the process had when imageform was imported (the
        writer reads it once, at import): a fresh process under umask 027 writes 0640 files."""
        code = ("import os, sys; os.umask(0o027)\n"
                "from pathlib import Path\n"
                "import imageform as imf\n"
                "from imageform.scene.output import render_to_files\n"
                f"render_to_files(imf.load_scene({SMALL!r}), Path(sys.argv[1]), spp=1)\n")
        subprocess.run([sys.executable, "-c", code, str(tmp_path / "o.exr")], check=True, capture_output=True,
                       timeout=120)
        exr, side = tmp_path / "o.exr", tmp_path / "o.json"
        assert exr.stat().st_mode & 0o777 == 0o640 and side.stat().st_mode & 0o777 == 0o640


class TestLightTracingDeterminism:
    def test_bit_identical_with_the_other_core_busy(self):
        busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        try:
            scene = imf.load_scene(ROOT / "scenes" / "example3.toml")
            films = [imf.render(scene, spp=64, seed=5).data.tobytes() for _ in range(4)]
        finally:
            busy.kill()
        assert len(set(films)) == 1

    def test_opting_out_is_allowed(self):
        scene = imf.load_scene({**SMALL, "render": {"deterministic": False, "spp": 1}})
        assert scene.render.deterministic is False


class TestResourceLimits:
    def test_film_that_cannot_fit(self, monkeypatch):
        from imageform.scene import render as render_module

        monkeypatch.setattr(render_module, "available_memory", lambda: 4e9)
        big = {**SMALL, "camera": {**SMALL["camera"], "film": {"width": 8, "height": 8, "pixels": [20000, 20000]}}}
        with pytest.raises(ValueError, match=r"camera.film.pixels = \[20000, 20000\] is out of range: .* GB"):
            imf.render(big)

    def test_checker_with_too_many_squares(self):
        scene = {**SMALL, "objects": [{"type": "plane", "center": [0, 0, 500], "size": [100, 100],
                                       "pattern": {"type": "checker", "period": 0.001}, "emissive": True}]}
        with pytest.raises(imf.SceneError, match="period = 0.001 is out of range: .* squares"):
            imf.load_scene(scene)

    @pytest.mark.parametrize("spp", [99999999999999999999, 2**24 + 1, 0, 2.5, True])
    def test_spp(self, spp):
        with pytest.raises(ValueError, match="spp"):
            imf.render(SMALL, spp=spp)

    def test_spp_in_the_file(self):
        with pytest.raises(imf.SceneError, match="render.spp"):
            imf.load_scene({**SMALL, "render": {"spp": 99999999999999999999}})


class TestOneLineErrors:
    def write(self, tmp_path, data, name="s.toml"):
        import tomllib  # noqa: F401 - the writer below is TOML for these simple tables

        def value(v):
            if isinstance(v, str):
                return json.dumps(v)
            if isinstance(v, bool):
                return "true" if v else "false"
            if isinstance(v, list):
                return "[" + ", ".join(value(x) for x in v) + "]"
            if isinstance(v, dict):
                return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
            return repr(v)

        lines = []
        for section in ("render", "camera"):
            if section in data:
                lines.append(f"[{section}]")
                lines += [f"{k} = {value(v)}" for k, v in data[section].items()]
        for obj in data["objects"]:
            lines.append("[[objects]]")
            lines += [f"{k} = {value(v)}" for k, v in obj.items()]
        path = tmp_path / name
        path.write_text("\n".join(lines) + "\n")
        return path

    def test_unknown_integrator(self, tmp_path):
        path = self.write(tmp_path, {**SMALL, "render": {"integrator": "nonesuch"}})
        one_line_error(cli("render", path, "-o", tmp_path / "o.exr"), "render.integrator = 'nonesuch'")

    def test_unusable_or_unknown_variant(self, tmp_path, cli_in_process):
        path = self.write(tmp_path, SMALL)
        one_line_error(cli_in_process("render", path, "-o", tmp_path / "o.exr", "--variant", "nope"),
                       "variant = 'nope'")
        line = one_line_error(cli_in_process("render", path, "-o", tmp_path / "o.exr", "--variant", "cuda_ad_mono"),
                              "cuda_ad_mono")
        assert "working variants" in line or "not available" in line

    def test_pattern_file_that_is_not_an_image(self, tmp_path, cli_in_process):
        (tmp_path / "pic.png").write_text("not a png")
        scene = {**SMALL, "objects": [{"type": "plane", "center": [0, 0, 500], "size": [100, 100],
                                       "pattern": {"type": "image", "path": "pic.png"}, "emissive": True}]}
        path = self.write(tmp_path, scene)
        one_line_error(cli_in_process("render", path, "-o", tmp_path / "o.exr"), "pic.png", "not an image")

    def test_image_path_resolves_against_the_scene_folder(self, tmp_path):
        import matplotlib.image

        folder = tmp_path / "scenes"
        folder.mkdir()
        matplotlib.image.imsave(folder / "pic.png", np.eye(8))
        scene = {**SMALL, "objects": [{"type": "plane", "center": [0, 0, 500], "size": [100, 100],
                                       "pattern": {"type": "image", "path": "pic.png"}, "emissive": True}]}
        path = self.write(folder, scene)
        loaded = imf.load_scene(path)   # the working folder is elsewhere
        assert Path(loaded.objects[0].pattern["path"]) == (folder / "pic.png").resolve()

    def test_scene_is_a_directory_or_not_text(self, tmp_path, cli_in_process):
        one_line_error(cli_in_process("render", tmp_path, "-o", tmp_path / "o.exr"), "is a directory")
        (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00garbage")
        one_line_error(cli_in_process("render", tmp_path / "bin.toml", "-o", tmp_path / "o.exr"), "bin.toml", "UTF-8")
        one_line_error(cli_in_process("render", tmp_path / "missing.toml"), "does not exist")

    def test_bom_is_accepted(self, tmp_path):
        path = self.write(tmp_path, SMALL)
        path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
        assert imf.load_scene(path).camera.model.film.pixels == (16, 16)

    def test_show_non_exr(self, tmp_path, cli_in_process):
        (tmp_path / "x.exr").write_text("text")
        one_line_error(cli_in_process("show", tmp_path / "x.exr"), "not an OpenEXR file")


class TestWarnings:
    @pytest.mark.parametrize("change, match", [
        ({"render": {"max_depth": 0, "spp": 1}}, "max_depth = 0"),
        ({"objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 100, "luminance": 1}]}, "inside objects"),
        ({"camera": {"type": "pinhole", "aperture_diameter": 0.0001, "image_distance": 0.0001,
                     "film": {"width": 8, "height": 8, "pixels": [16, 16]}}}, "less than one pixel")])
    def test_degenerate_scene_warns(self, change, match):
        with pytest.warns(UserWarning, match=match):
            imf.render({**SMALL, **change}, spp=1)


class TestApi:
    def test_tuples_numpy_and_dicts(self):
        scene = {**SMALL, "camera": {**SMALL["camera"], "position": (0, 0, 0), "look_at": np.array([0.0, 0, 1]),
                                     "image_distance": np.float64(50.0),
                                     "film": {"width": 8, "height": 8, "pixels": (np.int64(16), 16)}}}
        image = imf.render(scene, spp=np.int64(1), seed=np.int32(3))
        assert image.data.shape == (16, 16) and image.metadata["imageform:seed"] == 3


class TestCli:
    # the program with passes of 2^22 samples instead of MAX_SAMPLES_PER_PASS (2^28, 4 to 12 s on 2 cores): a
    # Ctrl-C in a pass is taken when the pass ends, and the same loop, in shorter passes, answers in a second
    SHORT_PASSES = ("import functools\nimport imageform.scene.render as r\n"
                    "r.pass_plan = functools.partial(r.pass_plan, max_samples=1 << 22)\n"
                    "from imageform.cli import run\nrun()\n")

    @pytest.mark.parametrize("delay", [0.0, 0.05, 1.0])
    def test_ctrl_c_exits_130_with_one_line(self, tmp_path, delay):
        """At any moment (while Mitsuba initialises too: a Ctrl-C there once crashed the process): 0 and 0.05 s
        land while Mitsuba initialises (it takes 0.2 s on an idle machine), 1 s in the passes (0.15 s each), also
        on a loaded machine. (0.3 s, once a fourth case, took the passes' path too.)"""
        out = tmp_path / "big.exr"
        proc = subprocess.Popen([sys.executable, "-c", self.SHORT_PASSES, "render",
                                 str(ROOT / "scenes" / "bench_thin_lens.toml"), "--spp", "100000", "-o", str(out)],
                                stderr=subprocess.PIPE, text=True)
        first = proc.stderr.readline()          # progress: the render has started
        assert first.startswith("imageform: rendering"), first
        time.sleep(delay)
        proc.send_signal(2)
        rest = proc.stderr.read()
        proc.wait(timeout=120)
        assert proc.returncode == 130
        assert rest.strip() == "imageform: interrupted"
        assert list(tmp_path.iterdir()) == []

    @pytest.mark.parametrize("command, words", [
        ("render", ["--output", "--spp", "--seed", "--variant", "--force", "--preview", ".json"]),
        ("show", ["statistics"]), ("validate", ["--quick", "--output", "--only"]),
        ("figures", ["--output", "--data"])])
    def test_help_describes_every_option(self, command, words, cli_in_process):
        text = cli_in_process(command, "--help").stdout
        for word in words:
            assert word in text, (command, word)

    def test_preview_and_show(self, tmp_path, scene_copy, cli_in_process):
        r = cli_in_process("render", scene_copy, "-o", tmp_path / "o.exr", "--spp", "2", "--preview")
        assert r.returncode == 0, r.stderr
        png = (tmp_path / "o.png").read_bytes()
        assert png.startswith(b"\x89PNG") and b"imageform:exposure" in png and b"per lux" in png
        text = cli_in_process("show", tmp_path / "o.exr").stdout
        assert "units lux" in text and "imageform:spp = 2" in text and "Y: min" in text
        # a PNG that imageform did not write is not replaced
        (tmp_path / "p.png").write_bytes(b"mine")
        one_line_error(cli_in_process("render", scene_copy, "-o", tmp_path / "p.exr", "--preview"), "preview",
                       "--force")
        assert (tmp_path / "p.png").read_bytes() == b"mine" and not (tmp_path / "p.exr").exists()
