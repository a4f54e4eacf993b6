"""The README's "Using it" block runs as printed: every line, verbatim, through ``sh``, from a folder laid out as
a checkout after ``make env`` (``scenes`` and ``.venv/bin/imageform``), writing under ``renders/`` only.

About two minutes on 2 cores: the slow tier.
"""

import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MARK = "<!-- runnable: tests/test_readme.py runs this block verbatim -->"


def runnable_block() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(re.escape(MARK) + r"\n```sh\n(.*?)```", text, flags=re.S)
    assert block, "README.md has no runnable block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_the_block_has_no_placeholders_and_writes_under_renders():
    for line in runnable_block():
        command = line.split("#")[0]
        assert line.startswith(".venv/bin/imageform "), line
        assert not re.search(r"\b[A-Z]{3,}\b", command), f"a placeholder in {line!r}"
        for path in re.findall(r"(?:-o|--raw|--isp)\s+(\S+)", command):
            assert path.startswith("renders/"), line
        if " --spp " in command:
            assert int(command.split(" --spp ")[1].split()[0]) <= 16, line


@pytest.mark.slow
def test_the_block_runs_verbatim(tmp_path):
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    program = tmp_path / ".venv" / "bin" / "imageform"
    program.parent.mkdir(parents=True)
    program.write_text(f"#!/bin/sh\nexec {sys.executable} -m imageform \"$@\"\n")
    program.chmod(program.stat().st_mode | stat.S_IEXEC)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OPENBLAS_NUM_THREADS": "1"}
    for line in runnable_block():
        done = subprocess.run(["sh", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, (line, done.stderr[-2000:])
    written = {p.relative_to(tmp_path).parts[0] for p in tmp_path.iterdir()}
    assert written == {"scenes", ".venv", "renders"}
    for name in ("example3", "example6_seed1", "sensor_example6", "lens_dgauss", "mesh_square", "bar_target",
                 "colour_camera", "aspheric_chart", "focus_thin_lens"):
        for suffix in (".exr", ".json", ".png"):
            assert (tmp_path / "renders" / f"{name}{suffix}").is_file(), name + suffix
    assert (tmp_path / "renders" / "sweeps" / "example3_dof" / "report.html").is_file()
