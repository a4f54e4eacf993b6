"""Every example in the user documentation (docs/*.md: the reference, docs/scene-format.md, and the guides beside
it) runs: TOML scenes load and render, Python runs, commands succeed."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import imageform as imf

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md"))
DOC = "\n".join(path.read_text() for path in DOCS)


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", DOC, flags=re.S)


def scene_blocks():
    return [b for b in blocks("toml") if "[camera]" in b]


def test_the_reference_has_examples():
    assert len(scene_blocks()) >= 3 and blocks("python") and blocks("sh")


@pytest.mark.parametrize("index", range(len(scene_blocks())))
def test_scene_examples_render(index, tmp_path):
    text = scene_blocks()[index]
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")      # examples may name the shipped files (scenes/room.xml)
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
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    monkeypatch.chdir(tmp_path)
    for code in blocks("python"):
        exec(compile(code, "docs/*.md", "exec"), {})


def test_command_examples_run(tmp_path, monkeypatch, capsys):
    """Every command of the reference, in one process (``imageform.cli.main``, what the ``imageform`` script
    calls), from a folder whose ``scenes`` is the checkout's: the outputs land in the test's folder."""
    import signal
    import warnings

    from imageform.cli import main

    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    monkeypatch.chdir(tmp_path)
    handler, showwarning = signal.getsignal(signal.SIGINT), warnings.showwarning
    try:
        for block in blocks("sh"):
            for line in block.strip().splitlines():
                assert line.startswith("imageform "), line
                status = main(line.split()[1:])
                assert status == 0, (line, capsys.readouterr().err)
    finally:
        signal.signal(signal.SIGINT, handler)
        warnings.showwarning = showwarning
    assert (tmp_path / "renders" / "docs").is_dir()


def test_the_command_runs_as_a_program():
    """``python -m imageform`` is the same program (one subprocess)."""
    result = subprocess.run([sys.executable, "-m", "imageform", "example", "3"], cwd=ROOT, capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0 and "Example 3" in result.stdout, result.stderr


def make_recipe(target: str) -> list[str]:
    """The recipe lines of a Makefile target."""
    lines = (ROOT / "Makefile").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{target}:"))
    recipe = []
    for line in lines[start + 1:]:
        if not line.startswith("\t"):
            break
        recipe.append(line.strip())
    return recipe


def test_ci_runs_ruff_and_the_fast_tier():
    """What the README says of `make test`: CI calls it; it runs ruff and the fast tier, prints the 15 slowest
    tests, and no exit status is swallowed (pytest's 5, no test collected, fails the target)."""
    assert "make test" in (ROOT / ".ci" / "run").read_text()
    lint, test = make_recipe("lint"), make_recipe("test")
    assert any("ruff check" in line for line in lint)
    assert (ROOT / "Makefile").read_text().count("test: lint") == 1
    assert any("pytest" in line and '-m "not slow"' in line and "--durations=15" in line for line in test)
    for line in lint + test:
        assert not line.startswith("-") and "|| true" not in line and "; true" not in line, line
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    assert any(r.startswith("ruff") for r in extra)


def xml_sensor_blocks():
    """The XML examples of imageform's plain Mitsuba plugins (``<sensor type="imageform_...">``)."""
    return [b for b in blocks("xml") if re.search(r'<sensor type="imageform_', b)]


@pytest.mark.parametrize("index", range(len(xml_sensor_blocks())))
def test_xml_sensor_examples_render(index):
    """Each plain-plugin XML example loads in a Mitsuba scene (a uniform sky of radiance 1 W m^-2 sr^-1 around
    it) and renders: the central pixel holds the on-axis film irradiance pi L sin^2(alpha) of the camera
    (within 5 %: one sample per pixel, the aperture weight varies by less than 2 % at f/2.8)."""
    import mitsuba as mi

    from imageform.variants import select_variant

    mi.set_variant(select_variant("mono"))
    import imageform.mitsuba as plain_mitsuba

    plain_mitsuba.register()
    block = xml_sensor_blocks()[index]
    scene = mi.load_string('<scene version="3.0.0"><integrator type="path"/>' + block +
                           '<emitter type="constant"><float name="radiance" value="1"/></emitter></scene>',
                           parallel=False)
    image = np.array(mi.render(scene, spp=1), dtype=np.float64)[..., 0]
    sensor = scene.sensors()[0]
    h, w = image.shape
    centre = image[h // 2 - 1:h // 2 + 1, w // 2 - 1:w // 2 + 1].mean()
    assert centre == pytest.approx(sensor.model.on_axis_illuminance(1.0), rel=0.05)
