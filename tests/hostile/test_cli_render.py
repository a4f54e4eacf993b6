"""``imageform render``: hostile arguments, hostile output folders, signals, and two runs at once."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import one_line_refusal, tiny, write_scene

SRC = str(Path(__file__).resolve().parents[2] / "src")


def _env():
    return {**os.environ, "PYTHONPATH": SRC, "OPENBLAS_NUM_THREADS": "1"}


@pytest.mark.parametrize("args, words", [
    (["--spp", "0"], ["spp", "0"]), (["--spp", "-3"], ["spp"]),
    (["--spp", "abc"], ["spp"]),
    (["--spp", "1e3"], ["spp"]),
    (["--spp", "nan"], ["spp"]),
    (["--spp", str(2**24 + 1)], ["spp"]),
    (["--seed", "-1"], ["seed"]), (["--seed", str(2**31)], ["seed"]),
    (["--seed", "x"], ["seed"]),
    (["--variant", "nonsense_variant"], ["variant"]),
    (["--variant", ""], ["variant"]),
])
def test_bad_options_are_one_line_refusals(cli_in_process, scene_file, tmp_path, args, words):
    done = cli_in_process("render", scene_file(), "-o", tmp_path / "out.exr", *args)
    one_line_refusal(done, *words)
    assert not (tmp_path / "out.exr").exists()


def test_a_missing_scene_is_named(cli_in_process, tmp_path):
    one_line_refusal(cli_in_process("render", tmp_path / "absent scene.toml"), "absent scene.toml")


@pytest.mark.parametrize("name", ["out.png", "out.EXR.txt", "out", "out.json"])
def test_an_output_that_is_not_exr_is_refused(cli_in_process, scene_file, tmp_path, name):
    one_line_refusal(cli_in_process("render", scene_file(), "-o", tmp_path / name), name.split(".")[0])
    assert list(tmp_path.iterdir()) == [tmp_path / "scene.toml"]


def test_a_render_into_a_path_with_spaces_and_unicode_works(cli_in_process, scene_file, tmp_path):
    folder = tmp_path / "sortie ünï ☃"
    folder.mkdir()
    done = cli_in_process("render", scene_file(), "-o", folder / "bild 1.exr")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["bild 1.exr", "bild 1.json", "bild 1.png"]


@pytest.mark.parametrize("foreign", ["out.exr", "out.json", "out.png"])
def test_a_foreign_file_is_not_replaced_without_force(cli_in_process, scene_file, tmp_path, foreign):
    (tmp_path / foreign).write_bytes(b"my own precious data")
    done = cli_in_process("render", scene_file(), "-o", tmp_path / "out.exr")
    one_line_refusal(done, foreign)
    assert (tmp_path / foreign).read_bytes() == b"my own precious data"


def test_a_foreign_file_is_replaced_with_force(cli_in_process, scene_file, tmp_path):
    (tmp_path / "out.json").write_text("{}")
    assert cli_in_process("render", scene_file(), "-o", tmp_path / "out.exr", "--force").returncode == 0


def test_a_directory_named_like_the_sidecar_is_never_replaced(cli_in_process, scene_file, tmp_path):
    (tmp_path / "out.json").mkdir()
    (tmp_path / "out.json" / "keep").write_text("x")
    one_line_refusal(cli_in_process("render", scene_file(), "-o", tmp_path / "out.exr", "--force"), "out.json")
    assert (tmp_path / "out.json" / "keep").read_text() == "x"


def test_the_scene_file_is_never_an_output(cli_in_process, tmp_path):
    path = write_scene(tmp_path / "s.exr", tiny())
    before = path.read_bytes()
    done = cli_in_process("render", path, "-o", path, "--force")
    assert done.returncode == 2 and path.read_bytes() == before


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused_before_work(cli_in_process, scene_file, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        done = cli_in_process("render", scene_file(), "-o", folder / "out.exr")
        one_line_refusal(done, "ro", status=done.returncode)
        assert done.returncode in (1, 2) and list(folder.iterdir()) == []
    finally:
        folder.chmod(0o700)


def test_an_output_folder_that_does_not_exist_is_made_or_named(cli_in_process, scene_file, tmp_path):
    done = cli_in_process("render", scene_file(), "-o", tmp_path / "new" / "deeper" / "out.exr")
    if done.returncode:
        one_line_refusal(done, "new")
    else:
        assert (tmp_path / "new" / "deeper" / "out.exr").exists()


def test_an_output_under_a_file_is_refused(cli_in_process, scene_file, tmp_path):
    (tmp_path / "afile").write_text("x")
    done = cli_in_process("render", scene_file(), "-o", tmp_path / "afile" / "out.exr")
    one_line_refusal(done, "afile", status=done.returncode)
    assert done.returncode in (1, 2) and (tmp_path / "afile").read_text() == "x"


def test_a_rerun_replaces_its_own_outputs(cli_in_process, scene_file, tmp_path):
    out = tmp_path / "out.exr"
    assert cli_in_process("render", scene_file(), "-o", out).returncode == 0
    assert cli_in_process("render", scene_file(), "-o", out, "--seed", "3").returncode == 0


def test_a_symlink_output_to_the_scene_is_refused(cli_in_process, scene_file, tmp_path):
    scene = scene_file()
    before = scene.read_bytes()
    (tmp_path / "link.exr").symlink_to(scene)
    done = cli_in_process("render", scene, "-o", tmp_path / "link.exr", "--force")
    assert done.returncode == 2 and scene.read_bytes() == before


def test_a_fifo_output_is_never_opened(cli_in_process, scene_file, tmp_path):
    os.mkfifo(tmp_path / "out.json")
    done = cli_in_process("render", scene_file(), "-o", tmp_path / "out.exr", "--force")
    one_line_refusal(done, "out.json")


def test_raw_without_a_sensor_is_refused(cli_in_process, scene_file, tmp_path):
    done = cli_in_process("render", scene_file(), "-o", tmp_path / "o.exr", "--raw", tmp_path / "o.tiff")
    one_line_refusal(done, "raw")


def test_raw_with_a_bad_suffix_is_refused(cli_in_process, tmp_path):
    scene = tiny()
    scene["sensor"] = {"exposure_time": 2, "quantum_efficiency": 0.6, "gain": 0.25, "dark_noise": 6.0}
    path = write_scene(tmp_path / "s.toml", scene)
    done = cli_in_process("render", path, "-o", tmp_path / "o.exr", "--raw", tmp_path / "o.jpg")
    one_line_refusal(done, "o.jpg")


def test_raw_onto_the_exr_is_refused(cli_in_process, tmp_path):
    scene = tiny()
    scene["sensor"] = {"exposure_time": 2, "quantum_efficiency": 0.6, "gain": 0.25, "dark_noise": 6.0}
    path = write_scene(tmp_path / "s.toml", scene)
    done = cli_in_process("render", path, "-o", tmp_path / "o.exr", "--raw", tmp_path / "o.png")
    one_line_refusal(done, "o.png")


def test_a_warning_for_max_depth_zero(cli_in_process, scene_file, tmp_path):
    done = cli_in_process("render", scene_file(render__max_depth=0), "-o", tmp_path / "o.exr")
    assert done.returncode == 0 and "max_depth" in done.stderr


def _slow_scene(tmp_path):
    scene = tiny(render__spp=2**20)
    scene["camera"]["film"]["pixels"] = [64, 64]
    return write_scene(tmp_path / "slow scène.toml", scene)


def _start(tmp_path, out, *, group=False):
    return subprocess.Popen([sys.executable, "-m", "imageform", "render", str(_slow_scene(tmp_path)), "-o", str(out),
                             "--force"], env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=group)


def _wait_for_render(proc):
    """Wait until the process says it renders, then a second more (inside Mitsuba's render)."""
    line = proc.stderr.readline()
    assert "rendering" in line, line
    time.sleep(1.5)
    assert proc.poll() is None


@pytest.mark.slow
@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, None)])
def test_a_signal_mid_render_leaves_no_file(tmp_path, sig, status):
    out = tmp_path / "o.exr"
    proc = _start(tmp_path, out)
    _wait_for_render(proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if status is not None:
        assert proc.returncode == status and "interrupted" in err and "Traceback" not in err, err[-600:]
    else:
        assert proc.returncode != 0 and "Traceback" not in err, err[-600:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow scène.toml"]


@pytest.mark.slow
def test_a_signal_mid_render_keeps_the_previous_outputs(cli_in_process, tmp_path):
    out = tmp_path / "o.exr"
    assert cli_in_process("render", write_scene(tmp_path / "quick.toml", tiny()), "-o", out).returncode == 0
    before = out.read_bytes(), out.with_suffix(".json").read_bytes()
    proc = _start(tmp_path, out)
    _wait_for_render(proc)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert (out.read_bytes(), out.with_suffix(".json").read_bytes()) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".") or "tmp" in p.name]


@pytest.mark.slow
def test_two_renders_at_once_into_one_name_leave_one_consistent_pair(tmp_path):
    import json

    import imageform as imf

    out = tmp_path / "o.exr"
    scene_a = write_scene(tmp_path / "a.toml", tiny(render__seed=1, render__spp=64))
    scene_b = write_scene(tmp_path / "b.toml", tiny(render__seed=2, render__spp=64))
    procs = [subprocess.Popen([sys.executable, "-m", "imageform", "render", str(s), "-o", str(out), "--force"],
                              env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for s in (scene_a, scene_b)]
    for proc in procs:
        proc.communicate(timeout=120)
    image = imf.read_exr(out)
    sidecar = json.loads(out.with_suffix(".json").read_text())
    assert int(image.metadata["imageform:seed"]) == sidecar["render"]["seed"]
