"""The house's structure: layers that point one way (also inside functions), pure sensor and isp packages, few
lazy imports, each with its reason (docs/architecture.md)."""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "imageform"
LAZY_MARK = "# lazy:"
MAX_LOCAL_OWN_IMPORTS = 30
NOQA_MARK = "noqa: " + "PLC0415"          # written in two parts so that this file does not hold it


def _function_local_imports(path: Path):
    """(line, statement, is_own) of every import inside a function of ``path``."""
    tree = ast.parse(path.read_text())
    out = []
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.ImportFrom):
                own = node.level > 0 or (node.module or "").split(".")[0] == "imageform"
            elif isinstance(node, ast.Import):
                own = any(a.name.split(".")[0] == "imageform" for a in node.names)
            else:
                continue
            out.append((node.lineno, node.end_lineno, own))
    return out


def _own_local_imports():
    rows = []
    for path in sorted(PACKAGE.rglob("*.py")):
        lines = path.read_text().splitlines()
        for start, end, own in _function_local_imports(path):
            if own:
                rows.append((path.relative_to(ROOT).as_posix(), start, "\n".join(lines[start - 1:end])))
    return rows


def test_few_function_local_imports_of_imageforms_own_modules_each_with_its_reason():
    """At most 30, and each says why it is lazy (``# lazy: ...`` on the statement): a local import that dodges
    a cycle is a layer violation to mend, not to hide."""
    rows = _own_local_imports()
    unexplained = [f"{f}:{line}" for f, line, text in rows if LAZY_MARK not in text]
    assert not unexplained, f"function-local imports of imageform without a '{LAZY_MARK}' reason: {unexplained}"
    assert len(rows) <= MAX_LOCAL_OWN_IMPORTS, [f"{f}:{line}" for f, line, _ in rows]


def test_the_census_sees_a_function_local_import(tmp_path):
    """The census above can fail: it finds a relative import inside a function, and not a module-level one."""
    source = tmp_path / "m.py"
    source.write_text("from . import a\n\ndef f():\n    from .b import c  # lazy: test\n    import numpy\n")
    assert _function_local_imports(source) == [(4, 4, True), (5, 5, False)]


def test_no_noqa_marker_for_a_rule_ruff_does_not_select():
    selected = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["ruff"]["lint"]["select"]
    assert not any("PLC".startswith(s) or s.startswith("PLC") for s in selected)
    found = [f"{p.relative_to(ROOT)}:{i}" for folder in ("src", "tests", "tools", "benchmarks")
             for p in (ROOT / folder).rglob("*.py") for i, line in enumerate(p.read_text().splitlines(), 1)
             if NOQA_MARK in line]
    assert not found, found


def test_the_layers_contract_names_every_top_level_module():
    """Every module and package directly under imageform is in one layer of the contract that ``make lint``
    checks (a new module cannot sit outside the layers unchecked)."""
    contract = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"][0]
    named = {name.strip() for layer in contract["layers"] for name in layer.split("|")}
    present = {p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", "__main__")}
    present |= {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert present - named == set(), f"not in any layer: {sorted(present - named)}"
    assert named - present == set(), f"layers naming no module: {sorted(named - present)}"


PURE = [("imageform.sensor", ("mitsuba", "drjit")), ("imageform.isp", ("mitsuba", "drjit")),
        ("imageform.spectra", ("mitsuba", "drjit")), ("imageform.image", ("mitsuba", "drjit")),
        ("imageform.keys", ("mitsuba", "drjit")), ("imageform.inputs", ("mitsuba", "drjit")),
        ("imageform.optics", ("mitsuba",)), ("imageform.measure", ("mitsuba",))]


@pytest.mark.parametrize("package, blocked", PURE)
def test_the_pure_layers_import_without_mitsuba(package, blocked):
    """sensor (film values -> DN), isp (DN -> picture) and the base modules import, every submodule of them,
    with mitsuba and drjit blocked; optics (whose ray-surface kernel is Dr.Jit-generic) without mitsuba."""
    code = ("import sys, importlib, pkgutil\n"
            f"for name in {blocked!r}:\n    sys.modules[name] = None\n"
            f"m = importlib.import_module({package!r})\n"
            "for info in pkgutil.walk_packages(getattr(m, '__path__', []), m.__name__ + '.'):\n"
            "    importlib.import_module(info.name)\n"
            "print('ok')\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr[-2000:]


def test_the_render_command_imports_none_of_the_lazy_libraries():
    """``imageform render``'s imports (its command module) load none of the libraries kept lazy for their import
    time (docs/architecture.md): colour-science, matplotlib, scipy.stats, optiland, Dask."""
    lazy = ("colour", "colour_demosaicing", "matplotlib", "scipy.stats", "optiland", "dask", "distributed")
    code = ("import sys, imageform.commands.render\n"
            f"print([m for m in {lazy!r} if m in sys.modules])\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "[]", result.stdout + result.stderr[-2000:]
