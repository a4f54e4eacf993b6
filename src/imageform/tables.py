"""
Input tables: declared once as msgspec Structs, refused in one line
===================================================================

Every table a user writes (a scene's ``[render]``, ``[camera]``, ``[[objects]]``, ``[sensor]``,
``[isp]``, a prescription file, a sweep file) is declared as a :class:`Table`: a frozen
``msgspec.Struct`` whose fields are the table's keys, in the file's units (mm, degrees, nm, ms),
with their types, defaults and ranges. :func:`decode` turns a raw dict (from TOML or Python) into
that Struct, and every refusal is one line naming the key as the user wrote it, its value and what
is valid::

    camera.focal_length = 0 is out of range: must be > 0 mm
    camera.zoom is not a valid key; allowed keys: aperture_diameter, film, ...
    camera.film.pixels = [16.5, 16] is invalid: must be [W, H], two integers >= 1

The types:

- :func:`number` and :func:`integer`: ``Annotated[float | int, msgspec.Meta(...)]`` with the bounds
  (``gt``, ``ge``, ``lt``, ``le``) and the unit of the message (``"mm"``); booleans are not numbers,
  NaN and infinities are refused for every float;
- :func:`vector`: a fixed-length list of finite numbers (a tuple after decoding);
- :func:`array`: a list (of numbers, of tables), with its length bounds;
- :func:`text`: a non-empty string (a name or a path); ``bool``: ``true`` or ``false`` (not 0 or 1);
- ``typing.Literal``: one of the listed strings, named in the declared order;
- a nested :class:`Table` (``film``), or a list of them (``elements``).

``msgspec`` reports only the first error, at a path such as ``$.film.width``. :func:`decode`
therefore first checks what it can list together (unknown keys, missing keys, non-finite numbers),
walking the Struct's fields and the raw table side by side, and then lets msgspec convert; its
error's path is mapped back to the key as written and the field's ``Meta`` is rendered as the range.
Rules between keys (``batches <= spp``, mutually exclusive keys) are small explicit checks after
decoding, in one place per table (:func:`exclusive` helps).

Base layer: imports only msgspec and the standard library.
"""

import functools
import math
import re
import types
import typing
from typing import Annotated, Any, Literal

import msgspec
import numpy as np

from .suggest import did_you_mean

__all__ = ["Table", "decode", "check_value", "number", "integer", "vector", "array", "text", "fmt",
           "exclusive", "choice", "keys_of", "defaults", "field_info", "FieldInfo", "describe", "plain"]


class _TableMeta(msgspec.StructMeta):
    """Every subclass keyword-only too (msgspec applies ``kw_only`` to a class's own fields), so that a table may
    add required keys to a base of optional ones."""

    def __new__(mcls, name, bases, namespace, **config):
        config.setdefault("kw_only", True)
        return super().__new__(mcls, name, bases, namespace, **config)


class Table(msgspec.Struct, metaclass=_TableMeta, frozen=True, forbid_unknown_fields=True):
    """The base of every input table's model: frozen, keyword-only, unknown keys refused."""


def number(unit: str = "", *, must: str | None = None, **bounds) -> Any:
    """A float key (an int is accepted): ``number("mm", gt=0)``; ``must`` replaces the type's wording."""
    return Annotated[float, msgspec.Meta(**bounds, extra=_extra(unit, must))]


def integer(unit: str = "", *, must: str | None = None, **bounds) -> Any:
    """An integer key (not a bool, not a float): ``integer(ge=1, le=64)``."""
    return Annotated[int, msgspec.Meta(**bounds, extra=_extra(unit, must))]


def vector(length: int, unit: str = "mm", *, must: str | None = None) -> Any:
    """A list of ``length`` finite numbers (a tuple after decoding); ``unit`` names them in messages."""
    return Annotated[tuple[(float,) * length], msgspec.Meta(extra=_extra(
        unit, must or f"a list of {length} numbers ({unit})"))]


def array(item: Any = Any, *, must: str | None = None, **bounds) -> Any:
    """A list of ``item`` (``min_length``, ``max_length`` bounds); ``must`` words the whole key in messages."""
    return Annotated[list[item], msgspec.Meta(**bounds, extra=_extra("", must))]


def text(must: str = "a string") -> Any:
    """A non-empty string: a name or a path (``must`` says which)."""
    return Annotated[str, msgspec.Meta(min_length=1, extra=_extra("", must))]


def _extra(unit, must):
    return {k: v for k, v in (("unit", unit), ("must", must)) if v}


# ---------------------------------------------------------------------------------------------- the fields
class FieldInfo(typing.NamedTuple):
    """One key of a table, as :func:`field_info` reads it from the Struct."""

    name: str
    type: Any            # the annotation without Annotated (float, int, bool, str, Literal[...], a Table, ...)
    required: bool
    default: Any         # msgspec.NODEFAULT when required
    bounds: dict         # gt / ge / lt / le / min_length / max_length, from the Meta
    unit: str
    must: str | None


def _unwrap(annotation):
    """(type, bounds, extra) of an annotation: ``Annotated[T, Meta(...)]`` -> T with the Meta's bounds."""
    bounds, extra = {}, {}
    while typing.get_origin(annotation) is Annotated:
        args = typing.get_args(annotation)
        annotation = args[0]
        for meta in args[1:]:
            if isinstance(meta, msgspec.Meta):
                for key in ("gt", "ge", "lt", "le", "min_length", "max_length"):
                    if getattr(meta, key) is not None:
                        bounds[key] = getattr(meta, key)
                extra |= meta.extra or {}
    return annotation, bounds, extra


def _optional(annotation):
    """``T | None`` -> T (unwrapped); anything else unchanged."""
    args = _union_args(annotation)
    rest = [a for a in args if a is not type(None)]
    if args and len(rest) == 1:
        return rest[0]
    return annotation


def _struct_of(kind):
    """The Table a key's value decodes to (its type, or the one Struct of a union), or None."""
    kind = _unwrap(kind)[0]
    if isinstance(kind, type) and issubclass(kind, msgspec.Struct):
        return kind
    for arg in _union_args(kind):
        arg = _unwrap(arg)[0]
        if isinstance(arg, type) and issubclass(arg, msgspec.Struct):
            return arg
    return None


@functools.cache
def field_info(model: type[Table]) -> dict[str, FieldInfo]:
    """The keys of a table's Struct, in declaration order (for messages, the docs check and callers).
    ``T | None`` (an optional key without a default value) reads as T."""
    out = {}
    for f in msgspec.structs.fields(model):
        outer, outer_bounds, outer_extra = _unwrap(f.type)
        kind, bounds, extra = _unwrap(_optional(outer))
        bounds, extra = outer_bounds | bounds, outer_extra | extra
        required = f.required
        default = f.default if f.default is not msgspec.NODEFAULT else (
            f.default_factory() if f.default_factory is not msgspec.NODEFAULT else msgspec.NODEFAULT)
        out[f.encode_name] = FieldInfo(f.encode_name, kind, required, default, bounds, extra.get("unit", ""),
                                       extra.get("must"))
    return out


def keys_of(model: type[Table]) -> tuple[str, ...]:
    """The keys a table takes, in declaration order (read without resolving the annotations: cheap at import)."""
    return model.__struct_encode_fields__


def defaults(model: type[Table]) -> dict:
    """The keys with a default value and their defaults (immutable ones; cheap at import, as :func:`keys_of`)."""
    names = model.__struct_encode_fields__
    values = model.__struct_defaults__
    return dict(zip(names[len(names) - len(values):], values, strict=True))


# ---------------------------------------------------------------------------------------------- messages
def fmt(value, quote='"') -> str:
    """A value as the user wrote it: strings in TOML's double quotes (``quote="'"``: Python's repr)."""
    if isinstance(value, str):
        return f'"{value}"' if quote == '"' else repr(value)
    if isinstance(value, bool) and quote == '"':
        return "true" if value else "false"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v, quote) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {fmt(v, quote)}" for k, v in value.items()) + " }" if value else "{}"
    return repr(value)


def _bound(value) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return f"{value:g}" if isinstance(value, float) else str(value)


def _choices(kind) -> tuple | None:
    """The strings of a ``Literal`` (or of the Literal inside a union), in declared order."""
    if typing.get_origin(kind) is Literal:
        return typing.get_args(kind)
    for arg in _union_args(kind):
        arg = _unwrap(arg)[0]
        if typing.get_origin(arg) is Literal:
            return typing.get_args(arg)
    return None


def _union_args(kind):
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        return typing.get_args(kind)
    return ()


def describe(kind, unit: str = "", must: str | None = None, quote='"') -> str:
    """What a key's value must be, in words (``a number (mm)``, ``one of "a", "b"``, ``true or false``)."""
    if must:
        return must
    choices = _choices(kind)
    if choices is not None and not _union_args(kind):
        return "one of " + ", ".join(c if quote != '"' else fmt(c) for c in choices)
    unit_text = f" ({unit})" if unit else ""
    if kind is bool:
        return "true or false"
    if kind is int:
        return f"an integer{unit_text}"
    if kind is float:
        return f"a number{unit_text}"
    if kind is str:
        return "a string"
    if isinstance(kind, type) and issubclass(kind, msgspec.Struct):
        return "a table"
    origin = typing.get_origin(kind)
    if kind is list:
        return "a list"
    if origin is tuple:
        return f"a list of {len(typing.get_args(kind))} numbers{unit_text}"
    if origin is list:
        return "a list"
    if origin is dict or kind is dict:
        return "a table"
    if _union_args(kind):
        return " or ".join(describe(_unwrap(a)[0], unit, None, quote) for a in _union_args(kind))
    return str(kind)


def _range_text(bounds, unit) -> str:
    ops = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
    parts = [f"{ops[k]} {_bound(v)}" for k, v in bounds.items() if k in ops]
    return " and ".join(parts) + (f" {unit}" if unit and parts else "")


# ---------------------------------------------------------------------------------------------- decoding
def decode(table, model: type[Table], where: str, *, error: type[Exception] = ValueError, quote='"',
           what: str = "a table", label: str = "key"):
    """The raw ``table`` (a dict) as a ``model`` Struct, or ``error`` with one line.

    ``where`` is the table's name as the user writes it (``"camera"``, ``"objects[2]"``; ``""`` for a
    file's top level); ``quote`` how string values are quoted in the message (``'"'``: TOML,
    ``"'"``: Python); ``what`` what a non-table is told to be; ``label`` the noun of an unknown key
    (``"sweep key"``).

    Examples
    --------
    >>> class Film(Table):
    ...     width: number("mm", gt=0)
    ...     readout: Literal["upright", "as_formed"] = "upright"
    >>> decode({"width": 12}, Film, "camera.film")
    Film(width=12.0, readout='upright')
    >>> decode({"width": 0}, Film, "camera.film")
    Traceback (most recent call last):
    ...
    ValueError: camera.film.width = 0 is out of range: must be > 0 mm
    >>> decode({"width": 1, "iso": 100, "f": 2}, Film, "camera.film")
    Traceback (most recent call last):
    ...
    ValueError: camera.film.iso, camera.film.f are not valid keys; allowed keys: readout, width
    """
    table = plain(table)
    _precheck(table, model, where, error, quote, what, label)
    try:
        return msgspec.convert(table, model, strict=True)
    except msgspec.ValidationError as failure:
        raise error(_message(str(failure), table, model, where, quote)) from None


def check_value(value, model: type[Table], key: str, where: str, *, error: type[Exception] = ValueError,
                quote='"', unit: str | None = None):
    """One key's value checked against its field in ``model`` (for the Python API that takes the same
    values as keyword arguments); returns the converted value. ``unit`` overrides the field's unit
    in the message (SI arguments of a table in file units)."""
    info = field_info(model)[key]
    name = _join(where, key)
    value = plain(value)
    _precheck_value(value, info.type, name, error, quote, info.must)
    try:
        return getattr(msgspec.convert({key: value}, _one_key(model, key), strict=True), key)
    except msgspec.ValidationError as failure:
        text = re.sub(r" - at `\$(.*)`$", "", str(failure))
        leaf = info if unit is None else info._replace(unit=unit)
        raise error(_render(text, name, value, leaf, quote)) from None


def plain(value):
    """``value`` with numpy scalars and arrays (as a Python caller passes them) made Python numbers, bools and
    lists, in nested dicts, lists and tuples too; anything else as it is.

    >>> plain({"radius": np.float64(2.5), "pixels": np.array([4, 3]), "stop": np.bool_(True)})
    {'radius': 2.5, 'pixels': [4, 3], 'stop': True}
    """
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(plain(v) for v in value)
    return value


@functools.cache
def _one_key(model, key) -> type:
    """A Struct of one key of ``model`` (msgspec caches a Struct's decoder, not a bare annotation's)."""
    annotation = next(f.type for f in msgspec.structs.fields(model) if f.encode_name == key)
    return msgspec.defstruct(f"{model.__name__}_{key}", [(key, annotation)])


def _join(where, key):
    return f"{where}.{key}" if where else str(key)


def _precheck(table, model, where, error, quote, what, label):
    """What msgspec would report one at a time: a non-table, unknown keys (all), missing keys, NaN."""
    if not isinstance(table, dict):
        raise error(f"{where or 'file'} = {fmt(table, quote)} is invalid: must be {what}")
    fields = field_info(model)
    unknown = [k for k in table if k not in fields]
    if unknown:
        names = ", ".join(_join(where, k) for k in unknown)
        verb = f"is not a valid {label}" if len(unknown) == 1 else f"are not valid {label}s"
        hint = did_you_mean(str(unknown[0]), fields) if len(unknown) == 1 else ""
        raise error(f"{names} {verb}{hint}; allowed keys: {', '.join(sorted(fields))}")
    missing = [k for k, f in fields.items() if f.required and k not in table]
    if missing:
        names = " and ".join(_join(where, k) for k in missing)
        choices = _choices(fields[missing[0]].type) if len(missing) == 1 else None
        hint = f" (one of {', '.join(choices)})" if choices else ""
        raise error(f"{names} {'is' if len(missing) == 1 else 'are'} missing: "
                    f"{'it is' if len(missing) == 1 else 'they are'} required{hint}")
    for key, value in table.items():
        f = fields[key]
        _precheck_value(value, f.type, _join(where, key), error, quote, f.must)


def _precheck_value(value, kind, name, error, quote, must):
    """NaN and infinities in float keys and vectors; nested tables decoded with their own names."""
    if not isinstance(value, (float, list, tuple, dict)) or (isinstance(value, float) and math.isfinite(value)):
        return                                  # nothing msgspec does not say itself
    kind = _unwrap(_optional(_unwrap(kind)[0]))[0]
    if isinstance(value, float) and not math.isfinite(value) and _takes_float(kind):
        if math.isnan(value):
            raise error(f"{name} = nan is invalid: NaN is not allowed")
        raise error(f"{name} = {value!r} is out of range: must be finite")
    if isinstance(kind, type) and issubclass(kind, msgspec.Struct) and isinstance(value, dict):
        _precheck(value, kind, name, error, quote, "a table", "key")
    elif typing.get_origin(kind) is tuple and isinstance(value, (list, tuple)):
        for i, x in enumerate(value):
            if isinstance(x, float) and not math.isfinite(x):
                raise error(f"{name} = {fmt(value, quote)} is invalid: element {i} ({fmt(x)}) must be a finite "
                            "number")
    elif typing.get_origin(kind) is list and isinstance(value, (list, tuple)):
        item = _unwrap(typing.get_args(kind)[0])[0]
        for i, x in enumerate(value):
            _precheck_value(x, item, f"{name}[{i}]", error, quote, None)
    elif _union_args(kind) and isinstance(value, dict):
        for arg in _union_args(kind):
            arg = _unwrap(arg)[0]
            if isinstance(arg, type) and issubclass(arg, msgspec.Struct):
                _precheck(value, arg, name, error, quote, "a table", "key")


def _holds_tables(kind) -> bool:
    """Whether a key's value is a table or a list of tables (whose own keys are then reported)."""
    if typing.get_origin(kind) is list:
        kind = _unwrap(typing.get_args(kind)[0])[0] if typing.get_args(kind) else Any
    return _struct_of(kind) is not None


def _takes_float(kind) -> bool:
    return kind is float or any(_unwrap(a)[0] is float for a in _union_args(kind))


_PATH = re.compile(r"\.([A-Za-z_][\w]*)|\[(\d+)\]")


def _message(text, table, model, where, quote) -> str:
    """msgspec's ``Expected `float` > 0.0 - at `$.film.width``` as the one line of the contract."""
    match = re.match(r"(.*?)(?: - at `\$(.*)`)?$", text)
    body, path = match.group(1), match.group(2) or ""
    steps = [m.group(1) if m.group(1) is not None else int(m.group(2)) for m in _PATH.finditer(path)]
    name, value, leaf = where, table, None
    kind: Any = model
    for step in steps:
        if isinstance(step, str):
            struct = _struct_of(kind)
            fields = field_info(struct) if struct is not None else {}
            if step not in fields:
                break
            leaf = fields[step]
            kind = leaf.type
            name = _join(name, step)
            value = value.get(step) if isinstance(value, dict) else None
            if leaf.must and not _holds_tables(kind):   # a key with its own wording (a vector): the whole key
                break
            if _struct_of(kind) is not None:
                continue
        else:
            origin = typing.get_origin(kind)
            if origin is list:
                item = _unwrap(typing.get_args(kind)[0])[0]
                name, value, kind = f"{name}[{step}]", value[step] if isinstance(value, list) else None, item
                if isinstance(item, type) and issubclass(item, msgspec.Struct):
                    leaf = None
                    continue
            break
    missing = re.match(r"Object missing required field `(\w+)`", body)
    if missing:
        return f"{_join(name, missing.group(1))} is missing: it is required"
    if leaf is None:
        return f"{name or 'file'} = {fmt(value, quote)} is invalid: {body}"
    return _render(body, name, value, leaf, quote)


def _render(body, name, value, leaf: FieldInfo, quote) -> str:
    shown = fmt(value, quote)
    if leaf.must:
        bad_range = re.search(r"Expected `\w+` [<>]=? ", body) and not _union_args(leaf.type)
        return f"{name} = {shown} is {'out of range' if bad_range else 'invalid'}: must be {leaf.must}"
    ranged = re.match(r"Expected `(\w+)` ([<>]=?) (\S+)$", body)
    if ranged:
        op = ranged.group(2)
        key = {">": "gt", ">=": "ge", "<": "lt", "<=": "le"}[op]
        bound = leaf.bounds.get(key)
        bound_text = _bound(bound) if bound is not None else ranged.group(3)
        unit = f" {leaf.unit}" if leaf.unit else ""
        return f"{name} = {shown} is out of range: must be {op} {bound_text}{unit}"
    return f"{name} = {shown} is invalid: must be {describe(leaf.type, leaf.unit, None, quote)}"


def choice(table: dict, key: str, where: str, choices, *, error: type[Exception] = ValueError, quote='"'):
    """The value of a tag key (``type``) that selects a table's model, before the table is decoded."""
    if key not in table:
        raise error(f"{_join(where, key)} is missing: it is required (one of {', '.join(choices)})")
    value = table[key]
    if not isinstance(value, str) or value not in choices:
        raise error(f"{_join(where, key)} = {fmt(value, quote)} is invalid: must be one of "
                    + ", ".join(fmt(c, quote) if quote == '"' else c for c in choices))
    return value


def exclusive(table: dict, where: str, keys, *, required: bool = True, error: type[Exception] = ValueError):
    """Which of the mutually exclusive ``keys`` the table gives (``None`` if none and not ``required``)."""
    present = [k for k in keys if k in table]
    if len(present) > 1:
        raise error(f"{where}: {' and '.join(present)} are mutually exclusive: give exactly one of {', '.join(keys)}")
    if required and not present:
        raise error(f"{where}: one of {', '.join(keys)} is required")
    return present[0] if present else None
