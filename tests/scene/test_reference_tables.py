"""The key tables of docs/scene-format.md (and the [isp] table of docs/colour.md) against the tables' models
(imageform.tables Structs): every documented key exists in its Struct, every key of the Struct is documented, and
where a table says so, the default, the range ``(A to B)`` or ``, > 0`` / ``, >= 0``, the choices and the unit
are the Struct's. The docs and the code cannot drift apart."""

import math
import re
import tomllib
import typing
from pathlib import Path

import msgspec
import pytest

from imageform.isp.settings import IspTable
from imageform.optics.lens.prescription import PrescriptionTable, SurfaceTable
from imageform.scene.camera_table import CAMERA_TABLES, FilmTable
from imageform.scene.mitsuba_file import MitsubaTable
from imageform.scene.objects import LIGHT_TABLES, OBJECT_TABLES, PATTERN_TABLES
from imageform.scene.schema import RenderTable
from imageform.sensor.model import SensorTable
from imageform.sweeps.plan import SweepTable
from imageform.tables import field_info

DOCS = Path(__file__).resolve().parents[2] / "docs"
UNITS = ("mm", "degrees", "nm", "ms", "lux", "cd")


def markdown_tables(path):
    """Every table of a markdown file: (the heading above it, its header cells, its rows as lists of cells)."""
    tables, heading, fenced, lines = [], "", False, path.read_text().splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and line.startswith("#"):
            heading = line.lstrip("#").strip()
        elif not fenced and line.startswith("|") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            header = [c.strip() for c in line.strip("|").split("|")]
            rows, i = [], i + 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append([c.strip() for c in lines[i].strip("|").split("|")])
                i += 1
            tables.append((heading, header, rows))
            continue
        i += 1
    return tables


REFERENCE = markdown_tables(DOCS / "scene-format.md")


def tables_under(heading_start, header_start="key"):
    return [(h, rows) for heading, h, rows in REFERENCE
            if heading.startswith(heading_start) and h[0].endswith(header_start)]


def keys_of_row(row) -> list:
    names = re.findall(r"`([^`]+)`", row[0])
    return ["film" if n == "[camera.film]" else n for n in names]


def numeric_bounds(annotation) -> dict:
    """The Meta bounds of a key's number (the numeric arm of a union too)."""
    found = {}
    for arg in [annotation, *typing.get_args(annotation)]:
        if typing.get_origin(arg) is typing.Annotated:
            base, *metas = typing.get_args(arg)
            if base in (int, float):
                for meta in metas:
                    found |= {k: getattr(meta, k) for k in ("gt", "ge", "lt", "le") if getattr(meta, k) is not None}
            else:
                found |= numeric_bounds(base)
        elif typing.get_origin(arg) in (typing.Union, __import__("types").UnionType) and arg is not annotation:
            found |= numeric_bounds(arg)
    return found


def annotation(model, key):
    return next(f.type for f in msgspec.structs.fields(model) if f.encode_name == key)


def plain(value):
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def parse_default(cell):
    text = cell.strip()
    if text.startswith("required"):        # "required (not on the stop)": required where the row says
        return "required" if text == "required" else "required where"
    if text.startswith("none"):
        return None
    return tomllib.loads(f"v = {text.replace('`', '')}")["v"]


def check_row(model, key, row, columns, instead):
    """One documented key of one model: its default, range, choices and unit as the row says."""
    info = field_info(model)[key]
    text = " | ".join(row[1:])
    if text.startswith("as for every camera"):        # the row of the [camera] table says it
        return
    if "default" in columns:
        documented = parse_default(row[columns.index("default")])
        if documented == "required":
            assert info.required or (info.default is None and key in instead), (model.__name__, key)
        elif documented == "required where":
            assert info.required or info.default is None, (model.__name__, key)
        else:
            assert not info.required, (model.__name__, key, "documented with a default but required")
            assert plain(info.default) == plain(documented), (model.__name__, key, info.default, documented)
    bounds = numeric_bounds(annotation(model, key))
    for low, high in re.findall(r"\((-?[\d ]+?) to (-?[\d ]+?)[,)]", text):
        low, high = float(low.replace(" ", "")), float(high.replace(" ", ""))
        assert bounds.get("ge") == low and bounds.get("le") == high, (model.__name__, key, bounds, low, high)
    for op, value in re.findall(r"(?:^|, )(>=?|<=?) (-?\d+(?:\.\d+)?)(?= |$|,|\))", text):
        name = {">": "gt", ">=": "ge", "<": "lt", "<=": "le"}[op]
        assert name in bounds and math.isclose(bounds[name], float(value), rel_tol=0.05), (model.__name__, key, op)
    choices = typing.get_args(info.type) if typing.get_origin(info.type) is typing.Literal else ()
    for choice in choices:
        assert f'"{choice}"' in text, (model.__name__, key, choice)
    if info.unit in UNITS:
        assert re.search(rf"\b{info.unit}\b", text), (model.__name__, key, info.unit)


def check_table(models: dict, rows, columns, types_column=None):
    """``models``: type -> Struct (one Struct: a table of one model). Both ways: documented == declared."""
    instead = {k for row in rows for k in re.findall(r"instead of `(\w+)`", " ".join(row))}
    documented = {kind: set() for kind in models}
    for row in rows:
        kinds = set(models)
        if types_column is not None:
            cell = row[columns.index(types_column)]
            if cell == "all":
                kinds = set(models)
            elif cell.startswith("all but "):
                kinds = set(models) - {k.strip() for k in cell[len("all but "):].split(",")}
            else:
                kinds = {k.strip() for k in cell.split(",")}
            assert kinds <= set(models), (cell, set(models))
        for key in keys_of_row(row):
            for kind in kinds:
                assert key in field_info(models[kind]), f"documented {key} is not a key of {kind}"
                check_row(models[kind], key, row, columns, instead)
                documented[kind].add(key)
    return documented


def test_the_reference_has_its_tables():
    assert len(REFERENCE) >= 12


@pytest.mark.parametrize("heading, model, header", [
    ("`[render]`", RenderTable, "key"),
    ("`[camera.film]`", FilmTable, "key"),
    ("`[mitsuba]`", MitsubaTable, "key"),
    ("The sensor", SensorTable, "key"),
    ("Sweeps", SweepTable, "key"),
])
def test_a_table_of_one_model(heading, model, header):
    ((columns, rows),) = [t for t in tables_under(heading, header) if "default" in t[0]]
    documented = check_table({"": model}, rows, columns)[""]
    assert documented == set(field_info(model)), set(field_info(model)) ^ documented


def test_the_prescription_tables():
    tables = {h[0]: (h, rows) for h, rows in tables_under("Real lenses", "key") if "default" in h}
    columns, rows = tables["key"]
    assert check_table({"": PrescriptionTable}, rows, columns)[""] == set(field_info(PrescriptionTable))
    columns, rows = tables["`[[surfaces]]` key"]
    assert check_table({"": SurfaceTable}, rows, columns)[""] == set(field_info(SurfaceTable))


def test_the_camera_tables():
    """[camera] documents each type's keys (its ``cameras`` column); a lens camera's keys also have their table
    in "Real lenses"."""
    ((columns, rows),) = tables_under("`[camera]`")
    documented = check_table(CAMERA_TABLES, rows, columns, "cameras")
    ((lens_columns, lens_rows),) = [t for t in tables_under("Real lenses") if "default" not in t[0]]
    documented["lens"] |= check_table({"lens": CAMERA_TABLES["lens"]}, lens_rows, lens_columns)["lens"]
    for kind, model in CAMERA_TABLES.items():
        assert documented[kind] == set(field_info(model)), (kind, set(field_info(model)) ^ documented[kind])


@pytest.mark.parametrize("header, models", [("objects", OBJECT_TABLES), ("patterns", PATTERN_TABLES)])
def test_the_object_tables(header, models):
    ((columns, rows),) = [t for t in tables_under("`[[objects]]`") if header in t[0]]
    documented = check_table(models, rows, columns, header)
    for kind, model in models.items():
        assert documented[kind] == set(field_info(model)), (kind, set(field_info(model)) ^ documented[kind])


def test_the_light_table():
    ((columns, rows),) = tables_under("`[[lights]]`")
    documented = check_table(LIGHT_TABLES, rows, columns, "lights")
    for kind, model in LIGHT_TABLES.items():
        assert documented[kind] == set(field_info(model)), (kind, set(field_info(model)) ^ documented[kind])


def test_the_isp_table_of_the_colour_guide():
    ((columns, rows),) = [(h, rows) for _, h, rows in markdown_tables(DOCS / "colour.md") if h[0] == "`[isp]` key"]
    assert check_table({"": IspTable}, rows, columns)[""] == set(field_info(IspTable))


def test_a_drifted_table_is_caught():
    """The check can fail: a default, a range and a key that are not the model's."""
    columns = ["key", "default", "meaning"]
    with pytest.raises(AssertionError):
        check_table({"": RenderTable}, [["`spp`", "64", "samples"]], columns)
    with pytest.raises(AssertionError):
        check_table({"": RenderTable}, [["`spp`", "256", "samples per pixel (1 to 64)"]], columns)
    with pytest.raises(AssertionError):
        check_table({"": RenderTable}, [["`exposure`", "1", "seconds"]], columns)
