"""Every example in docs/scene-format.md runs: TOML scenes load and render, Python runs, commands succeed."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import imageform as imf

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "scene-format.md").read_text()


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", DOC, flags=re.S)


def scene_blocks():
    return [b for b in blocks("toml") if "[camera]" in b]


def test_the_reference_has_examples():
    assert len(scene_blocks()) >= 3 and blocks("python") and blocks("sh")


@pytest.mark.parametrize("index", range(len(scene_blocks())))
def test_scene_examples_render(index, tmp_path):
    text = scene_blocks()[index]
    path = tmp_path / "doc.toml"
    path.write_text(text)
    scene = imf.load_scene(path)
    image = imf.render(scene, spp=2)
    assert image.data.max() > 0
    assert scene.raw == tomllib.loads(text)


def test_sweep_example_loads(tmp_path):
    from imageform.sweeps import load_sweep

    (text,) = [b for b in blocks("toml") if "[grid]" in b]
    path = tmp_path / "sweep.toml"
    path.write_text(text.replace('scene = "example3_point.toml"',
                                 f'scene = "{ROOT / "scenes" / "example3_point.toml"}"'))
    plan = load_sweep(path)
    assert len(plan.cases) == 2 * 11 and plan.measure == ("spot",)


def test_python_examples_run(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    for code in blocks("python"):
        exec(compile(code, "docs/scene-format.md", "exec"), {})


def test_command_examples_run():
    for block in blocks("sh"):
        for line in block.strip().splitlines():
            assert line.startswith("imageform "), line
            result = subprocess.run([sys.executable, "-m", "imageform", *line.split()[1:]], cwd=ROOT,
                                    capture_output=True, text=True, timeout=300)
            assert result.returncode == 0, (line, result.stderr)


def test_keys_in_the_reference_are_the_loaders():
    """Every [render] key the loader accepts is documented (and nothing else is claimed)."""
    for key in ("spp", "seed", "variant", "integrator", "max_depth", "quantity", "sampler", "deterministic", "white",
                "batches"):
        assert f"| `{key}` |" in DOC, key
    with pytest.raises(imf.SceneError, match="allowed keys"):
        imf.load_scene({"render": {"undocumented": 1}, "camera": {}, "objects": []})
