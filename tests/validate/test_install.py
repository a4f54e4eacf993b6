"""imageform on an ordinary install.

Fast: the built wheel ships every scene, sweep and lens file, and no library module imports a test extra
(optiland, OpenCV, prysm, pytest, ...) when it is imported. Slow: the wheel in a fresh virtual environment
that holds only the core dependencies runs ``imageform lens`` on a shipped lens and a quick validation from a
folder outside the checkout, and nothing fails (rows that need a test extra are ``skipped``).
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SCENES = ROOT / "src" / "imageform" / "scenes"
IMPORT_NAME = {"opencv-python-headless": "cv2"}
"""Import names of the test extra's distributions where they differ from the distribution name."""


def requirement_name(text: str) -> str:
    from packaging.requirements import Requirement

    return Requirement(text).name


TEST_EXTRA_MODULES = sorted(IMPORT_NAME.get(requirement_name(r), requirement_name(r).replace("-", "_"))
                            for r in PYPROJECT["project"]["optional-dependencies"]["test"])


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built by pip from a copy of the checkout's sources (the build stays out of the checkout)."""
    work = tmp_path_factory.mktemp("wheel")
    source = work / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, source / name)
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    out = work / "dist"
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(source)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    (built,) = out.glob("imageform-*.whl")
    return built


def shipped_files() -> set[str]:
    """Every scene, sweep and lens file of the checkout, as wheel paths."""
    files = {p for p in SCENES.rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and not p.name.startswith(".")}
    return {"imageform/" + p.relative_to(ROOT / "src" / "imageform").as_posix() for p in files}


def test_the_checkout_has_the_documented_scene_paths():
    """``scenes/...`` of the docs works from the checkout: the top-level link leads to the package's folder."""
    assert (ROOT / "scenes").resolve() == SCENES.resolve()
    assert (ROOT / "scenes" / "lenses" / "dgauss.50mm.dat").is_file()
    assert len(shipped_files()) >= 26        # 20 scenes, 2 sweeps, 4 lenses today


def test_wheel_ships_every_scene_sweep_and_lens(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = shipped_files() - names
    assert not missing, f"not in the wheel: {sorted(missing)}"
    assert "imageform/resources.py" in names
    assert not [n for n in names if n.startswith(("tests/", "scenes/")) or "__pycache__" in n]


def test_wheel_ships_the_report_page_template(wheel):
    """The reports' page (report.html) is built from package data: imageform/figures/report.html.j2."""
    assert "imageform/figures/report.html.j2" in zipfile.ZipFile(wheel).namelist()


def test_core_dependencies_exclude_the_test_extra():
    core = {requirement_name(r) for r in PYPROJECT["project"]["dependencies"]}
    assert not core & {requirement_name(r) for r in PYPROJECT["project"]["optional-dependencies"]["test"]}
    assert "optiland" in TEST_EXTRA_MODULES and "prysm" in TEST_EXTRA_MODULES and "pytest" in TEST_EXTRA_MODULES
    assert "cv2" not in TEST_EXTRA_MODULES     # OpenCV reads the 16-bit RGB raw PNG: a core dependency


BLOCKER = """
import importlib, importlib.abc, pkgutil, sys
BLOCKED = set(sys.argv[1].split(","))
class Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked: a test extra)", name=name)
sys.meta_path.insert(0, Blocker())
import imageform
import mitsuba
mitsuba.set_variant("scalar_rgb")          # the camera plugin modules define their classes for the set variant
failed = []
for info in pkgutil.walk_packages(imageform.__path__, "imageform."):
    if info.name == "imageform.__main__":    # runs the command line
        continue
    try:
        importlib.import_module(info.name)
    except Exception as error:
        failed.append(f"{info.name}: {type(error).__name__}: {error}")
print("\\n".join(failed))
sys.exit(1 if failed else 0)
"""


def test_no_library_module_imports_a_test_extra():
    """Import every module of the package with the test extras made unimportable."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    result = subprocess.run([sys.executable, "-c", BLOCKER, ",".join(TEST_EXTRA_MODULES)], capture_output=True,
                            text=True, timeout=300, env=env, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_blocker_bites():
    """The check above can fail: a module that imports optiland at module level is caught."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    probe = BLOCKER.replace("import imageform\n", "import imageform\nimport optiland\n")
    result = subprocess.run([sys.executable, "-c", probe, "optiland"], capture_output=True, text=True, timeout=300,
                            env=env, cwd=ROOT)
    assert result.returncode == 1 and "blocked: a test extra" in result.stderr


def test_demo_finds_its_scene_from_any_folder(tmp_path, monkeypatch, capsys):
    """``imageform demo`` renders the shipped default scene from a folder that has no ``scenes/``."""
    import types

    from imageform import demo

    monkeypatch.chdir(tmp_path)
    assert demo.main(types.SimpleNamespace(spp=2)) == 0
    out = capsys.readouterr().out
    assert "rendered default.toml" in out
    assert (tmp_path / "renders" / "default.exr").is_file() and not (tmp_path / "scenes").exists()
    # it ends with the colour camera's processed picture, its path the last line printed
    picture = out.strip().splitlines()[-1]
    assert picture.endswith("colour_camera.png") and (tmp_path / picture).is_file()


# ------------------------------------------------------------------------------------- the slow tier
def core_distributions() -> list[importlib.metadata.Distribution]:
    """The core dependencies of imageform and theirs (with the extras asked for), as installed here."""
    from packaging.requirements import Requirement

    todo = [Requirement(r) for r in PYPROJECT["project"]["dependencies"]]
    found: dict[str, importlib.metadata.Distribution] = {}
    extras_done: set[tuple[str, str]] = set()
    while todo:
        req = todo.pop()
        key = req.name.lower().replace("_", "-")
        try:
            dist = importlib.metadata.distribution(req.name)
        except importlib.metadata.PackageNotFoundError:
            continue        # an optional platform dependency that is not installed here
        new = key not in found
        found[key] = dist
        for extra in [""] + sorted(req.extras):
            if (key, extra) in extras_done:
                continue
            extras_done.add((key, extra))
            if not new and not extra:
                continue
            for text in dist.requires or []:
                sub = Requirement(text)
                env = {"extra": extra} if extra else {"extra": ""}
                if sub.marker is None or sub.marker.evaluate(env):
                    todo.append(sub)
    return list(found.values())


def link_core_site(target: Path) -> list[str]:
    """A folder of links to the installed files of the core dependencies only (no test extra, no imageform)."""
    target.mkdir(parents=True)
    names = []
    for dist in core_distributions():
        names.append(dist.metadata["Name"])
        site = Path(dist.locate_file(""))
        for entry in {Path(str(f)).parts[0] for f in dist.files or [] if not str(f).startswith("..")}:
            source, link = site / entry, target / entry
            if source.exists() and not link.exists():
                link.symlink_to(source)
    return names


@pytest.mark.slow
def test_the_wheel_without_extras_validates(wheel, tmp_path):
    """A fresh venv (no system site-packages) sees the core dependencies through a .pth file that names a folder
    of links to them; the wheel goes in with ``--no-deps``. From a folder outside the checkout it runs
    ``imageform lens`` on a shipped lens and ``imageform validate --quick``: nothing fails, and the rows that
    need a test extra are skipped with the reason."""
    names = link_core_site(tmp_path / "core-site")
    assert not {n.lower() for n in names} & {"optiland", "prysm", "pytest", "imageform"}
    assert "opencv-python-headless" in {n.lower() for n in names}       # core: raw files
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True).stdout.strip()
    (Path(purelib) / "imageform-core-deps.pth").write_text(str(tmp_path / "core-site") + "\n")
    # the caller's PYTHONPATH (a checkout's src/ with its egg-info) must not make pip think imageform is installed
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True,
                   timeout=300, env=env)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"

    def run(*args, timeout=900):
        result = subprocess.run([str(python), *args], cwd=outside, env=env, capture_output=True, text=True,
                                timeout=timeout)
        assert result.returncode == 0, (args, result.stdout[-4000:], result.stderr[-4000:])
        return result.stdout

    check = subprocess.run([str(python), "-c", "import optiland"], cwd=outside, env=env, capture_output=True,
                           text=True)
    assert check.returncode != 0, "the fresh venv sees optiland: it is not an install without extras"
    location = run("-c", "import imageform; print(imageform.__file__)").strip()
    assert location.startswith(str(venv)), location
    lens = run("-c", "from imageform.resources import lens_path; print(lens_path('dgauss.50mm.dat'))").strip()
    lens_out = run("-m", "imageform", "lens", lens, "-o", str(outside / "lens"))
    assert "focal" in lens_out.lower() and (outside / "lens" / "first_order.json").is_file()
    demo = run("-m", "imageform", "demo")
    assert "default.toml" in demo and (outside / "renders" / "default.exr").is_file()
    report_folder = outside / "validation"
    run("-m", "imageform", "validate", "--quick", "--output", str(report_folder), timeout=1800)
    report = json.loads((report_folder / "report.json").read_text())
    statuses = {c["id"]: c["status"] for c in report["checks"]}
    assert "failed" not in statuses.values(), [k for k, s in statuses.items() if s == "failed"]
    skipped = {c["id"]: c["evidence_note"] for c in report["checks"] if c["status"] == "skipped"}
    assert "lens_calibration" not in skipped        # OpenCV is a core dependency
    assert "lens_first_order" in skipped and "optiland" in skipped["lens_first_order"]
    assert report["summary"]["skipped"] == len(skipped)
