"""
Zemax OpticStudio ``.zmx`` files: a reader of sequential lenses
===============================================================

A ``.zmx`` file is a list of operand lines (four capital letters, then values). The global ones come first
(``UNIT``, ``ENPD``, ``GCAT``, ...), then one ``SURF n`` block per surface: surface 0 is the object, the last one
the image, and those between are the lens. This module reads what a rotationally symmetric refracting lens needs
and refuses what it cannot represent, naming the surface and the line:

- ``UNIT`` (the lens unit: ``MM``, ``CM``, ``IN`` or ``METER``; every length, curvature and aspheric
  coefficient of the file is in it);
- per surface: ``TYPE`` (``STANDARD`` or ``EVENASPH``; any other type, such as ``COORDBRK``, ``TOROIDAL`` or
  a grating, is refused), ``CURV`` (1/radius), ``DISZ`` (the thickness to the next surface; ``INFINITY`` only
  for the object), ``CONI`` (the conic constant ``k``), ``PARM 1..8`` (of ``EVENASPH``: the coefficients of
  ``r^2, r^4, ..., r^16``), ``DIAM`` (the semi-diameter), ``CLAP`` (a circular aperture: its outer radius is the
  rim), ``STOP``, and ``GLAS`` (the medium behind the surface: a catalogue name looked up through opticalglass,
  the file's ``GCAT`` catalogues first; ``___BLANK`` for a model glass of the line's ``n_d`` and ``V_d``, with
  no dispersion when ``V_d`` is 0; an unknown name falls back to the line's ``n_d`` and ``V_d`` with a
  :class:`ZemaxWarning`; ``MIRROR`` is refused);
- the aperture: ``ENPD`` (the entrance-pupil diameter), ``FNUM v 0`` (the image-space f-number ``f / D_EP``),
  or ``FLOA`` (the stop's own ``DIAM``); without any of them the stop's ``DIAM``;
- the object surface's ``DISZ`` is the object distance (:attr:`ZemaxLens.object_distance`) and the last lens
  surface's ``DISZ`` the image distance (:attr:`ZemaxLens.image_distance`).

Conversions to imageform's conventions (:mod:`imageform.optics.lens`):

- **The stop** becomes the flat stop in air that a prescription needs. A stop on a dummy surface (flat, no
  aspheric terms, air on both sides) is that stop. A stop on a lens surface with air in front of it becomes a
  flat stop at the surface's vertex plane, followed by the surface (the paraxial pupils are unchanged: a
  paraxial stop lies at its vertex); this needs the surface to lie behind that plane over its clear aperture
  (convex towards the object, or flat), otherwise the flat stop would cut the glass and the file is refused. A
  stop with glass in front of it is refused.
- **Dummy surfaces** that are not the stop are dropped, their thickness added to the surface before them (to the
  object distance for those in front of the first lens surface). Zemax does not clip rays at a ``DIAM`` unless
  a surface aperture is set; imageform clips at every surface's rim (its ``DIAM``), the aperture of the glass.
- **The aperture** sets the stop's diameter: the entrance pupil is the stop imaged through the surfaces in front
  of it, so the stop is the ``ENPD`` times the stop's paraxial magnification into object space
  (:func:`~imageform.optics.lens.paraxial.entrance_pupil`).

Encodings: UTF-8 (with or without a byte-order mark), ISO-8859-1 and UTF-16 with a byte-order mark, with LF,
CRLF or CR line ends. A file that decodes to control characters (UTF-16 without a mark, a binary file) is
refused naming the line; so is a broken line (a value that is no number) or a truncated file (a surface block
without ``DISZ``, no ``STOP``, the file ending inside the lens). Every error is one line naming the file and
line.

References
----------
:cite:`Zemax2019` Zemax LLC, *OpticStudio 19.4 User Manual* (2019): the ``.zmx`` sequential file, the Standard
and Even Asphere surfaces (``z = c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) + sum_i a_i r^(2i)``), the
aperture types, the model glass.
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 2-4 (the pupils).
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

from ...units import MM
from .. import glass as _glass
from ..glass import AIR, Medium
from . import paraxial as _paraxial
from .prescription import MAX_SURFACES, Prescription, Surface, stop_diameter_for_f_number

__all__ = ["ZEMAX_UNITS", "ZEMAX_SURFACE_TYPES", "ZEMAX_MAX_PARM", "MODEL_GLASS", "ZemaxWarning", "ZemaxLens",
           "decode_zemax", "zemax_from_text", "read_zemax"]

ZEMAX_UNITS = {"MM": 1e-3, "CM": 1e-2, "IN": 0.0254, "METER": 1.0}
"""The lens units of a ``UNIT`` line, in metres."""

ZEMAX_SURFACE_TYPES = ("STANDARD", "EVENASPH")
"""The surface types read; any other is refused."""

ZEMAX_MAX_PARM = 8
"""The even asphere's coefficients ``PARM 1..8``: ``r^2`` up to ``r^16``."""

MODEL_GLASS = "___BLANK"
"""Zemax's name of a model glass (given by ``n_d`` and ``V_d`` on the ``GLAS`` line)."""

_APERTURE_OPERANDS = ("SQAP", "ELAP", "SPID", "UDAP", "OBSC", "OBDC", "ELOB", "SQOB", "UDOB")
"""Surface apertures other than the circular ``CLAP``: refused (obscurations, rectangles, decentred)."""

_CONTROL = re.compile(r"[\x00-\x08\x0b\x0e-\x1f\x7f]")
"""Characters that no text ``.zmx`` holds (tab, LF, CR and FF excepted)."""


class ZemaxWarning(UserWarning):
    """A ``.zmx`` value read with a fallback (an unknown glass name read by its ``n_d`` and ``V_d``)."""


@dataclass(frozen=True)
class ZemaxLens:
    """A lens read from a ``.zmx`` file (SI).

    Attributes
    ----------
    prescription : Prescription
        The lens, its stop sized to the file's aperture (:attr:`aperture`).
    object_distance : float
        The object surface's ``DISZ`` (m, from the front vertex; ``inf`` for ``INFINITY``).
    image_distance : float
        The last lens surface's ``DISZ`` (m, from the last vertex to the image surface).
    aperture : str
        What sized the stop: ``"ENPD = 25 mm"``, ``"FNUM = 4"`` or ``"stop DIAM"``.
    unit : str
        The file's lens unit (``"MM"``, ``"CM"``, ``"IN"``, ``"METER"``).
    warnings : tuple of str
        The fallbacks taken (also issued as :class:`ZemaxWarning`).
    front_offset : float
        How far (m) the prescription's front vertex lies behind the file's first lens surface: the thickness of
        the dummy surfaces dropped in front of the lens (0 without them).
    """

    prescription: Prescription
    object_distance: float
    image_distance: float
    aperture: str
    unit: str = "MM"
    warnings: tuple = ()
    front_offset: float = 0.0


# ============================================================================================ decoding
def decode_zemax(data: bytes) -> str:
    """The text of a ``.zmx`` file's bytes: UTF-16 with a byte-order mark, UTF-8 (mark optional) or ISO-8859-1.

    Raises
    ------
    ValueError
        ``"line N: ..."``: the bytes are not text in one of these encodings (control characters, such as the NUL
        bytes of UTF-16 without a mark, or a UTF-16 file cut inside a character).

    Examples
    --------
    >>> decode_zemax("UNIT MM\\r\\n".encode("utf-16"))
    'UNIT MM\\r\\n'
    >>> decode_zemax("NAME Linse f\\xfcr 50 mm\\n".encode("iso-8859-1"))
    'NAME Linse f\\xfcr 50 mm\\n'
    """
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            text = data.decode("utf-16")
        except UnicodeDecodeError as error:
            line = data[:error.start].decode("utf-16", "replace").count("\n") + 1
            raise ValueError(f"line {line}: not valid UTF-16 (the file has a UTF-16 byte-order mark; a truncated "
                             "file?)") from None
    elif data.startswith(b"\xef\xbb\xbf"):
        try:
            text = data[3:].decode("utf-8")
        except UnicodeDecodeError as error:
            line = data[:error.start + 3].count(b"\n") + 1
            raise ValueError(f"line {line}: not valid UTF-8 (the file has a UTF-8 byte-order mark)") from None
    else:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            text = data.decode("iso-8859-1")
    bad = _CONTROL.search(text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        raise ValueError(f"line {line}: character {bad.group()!r} is not text: a .zmx file must be UTF-8, "
                         "ISO-8859-1 or UTF-16 with a byte-order mark")
    return text


# ============================================================================================ parsing
@dataclass
class _Raw:
    """One ``SURF`` block as written (the file's units)."""

    number: int
    line: int
    type: str = "STANDARD"
    curv: float = 0.0
    disz: float | None = None
    coni: float = 0.0
    parm: dict = dataclasses.field(default_factory=dict)
    diam: float | None = None
    clap: float | None = None
    stop: bool = False
    glass: tuple | None = None          # (name, n_d, V_d, line)
    type_line: int = 0

    @property
    def where(self) -> str:
        return f"SURF {self.number} (line {self.line})"


def _value(tokens, i, line_no, what="a number"):
    if len(tokens) <= i:
        raise ValueError(f"line {line_no}: {tokens[0]} needs {what}, got nothing (a broken or truncated line)")
    try:
        value = float(tokens[i])
    except ValueError:
        raise ValueError(f"line {line_no}: {tokens[0]} {tokens[i]!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"line {line_no}: {tokens[0]} {tokens[i]!r} is out of range: must be finite")
    return value


def _parse(text):
    """Global settings and the raw surface blocks of a ``.zmx`` text."""
    settings = {"unit": ("MM", 0), "aperture": None, "enpd": None, "gcat": (), "name": None}
    surfaces: list[_Raw] = []
    for line_no, line in enumerate(text.splitlines(), 1):
        tokens = line.split()
        if not tokens:
            continue
        op = tokens[0]
        s = surfaces[-1] if surfaces else None
        if op == "SURF":
            number = int(_value(tokens, 1, line_no, "a surface number"))
            if number != len(surfaces):
                raise ValueError(f"line {line_no}: SURF {number} follows {len(surfaces) - 1 if surfaces else 'no'} "
                                 f"surface{'' if surfaces else 's'}: surfaces must be numbered 0, 1, 2, ... (a "
                                 "broken file?)")
            surfaces.append(_Raw(number, line_no))
        elif op == "UNIT":
            unit = tokens[1].upper() if len(tokens) > 1 else ""
            if unit not in ZEMAX_UNITS:
                raise ValueError(f"line {line_no}: UNIT {unit or '(none)'} is not supported: must be one of "
                                 f"{', '.join(ZEMAX_UNITS)}")
            settings["unit"] = (unit, line_no)
        elif op == "MODE":
            if len(tokens) < 2 or tokens[1].upper() != "SEQ":
                raise ValueError(f"line {line_no}: MODE {' '.join(tokens[1:]) or '(none)'} is not supported: "
                                 "imageform reads sequential files (MODE SEQ)")
        elif op == "NAME":
            settings["name"] = " ".join(tokens[1:]) or None
        elif op == "ENPD":
            settings["enpd"] = (_value(tokens, 1, line_no), line_no)
        elif op == "FLOA":
            settings["aperture"] = ("FLOA", None, line_no)
        elif op == "FNUM":
            value = _value(tokens, 1, line_no)
            kind = int(_value(tokens, 2, line_no)) if len(tokens) > 2 else 0
            if kind != 0:
                raise ValueError(f"line {line_no}: FNUM {value:g} {kind} (the paraxial working f-number) is not "
                                 "supported: give the image-space f-number (FNUM v 0) or ENPD")
            settings["aperture"] = ("FNUM", value, line_no)
        elif op == "OBNA":
            raise ValueError(f"line {line_no}: the aperture type OBNA (object-space numerical aperture) is not "
                             "supported: give ENPD or FNUM")
        elif op == "GCAT":
            settings["gcat"] = tuple(tokens[1:])
        elif op in ("TYPE", "CURV", "DISZ", "CONI", "PARM", "DIAM", "STOP", "GLAS", "CLAP") + _APERTURE_OPERANDS:
            if s is None:
                raise ValueError(f"line {line_no}: {op} before the first SURF block (a broken file)")
            _surface_operand(s, op, tokens, line_no)
    return settings, surfaces


def _surface_operand(s: _Raw, op, tokens, line_no):
    if op == "TYPE":
        s.type = tokens[1].upper() if len(tokens) > 1 else ""
        s.type_line = line_no
    elif op == "CURV":
        s.curv = _value(tokens, 1, line_no)
    elif op == "DISZ":
        if len(tokens) > 1 and tokens[1].upper() == "INFINITY":
            s.disz = math.inf
        else:
            s.disz = _value(tokens, 1, line_no)
    elif op == "CONI":
        s.coni = _value(tokens, 1, line_no)
    elif op == "PARM":
        index = _value(tokens, 1, line_no, "a parameter number")
        value = _value(tokens, 2, line_no)
        s.parm[int(index)] = (value, line_no)
    elif op == "DIAM":
        s.diam = _value(tokens, 1, line_no)
    elif op == "CLAP":
        r_min, r_max = _value(tokens, 1, line_no), _value(tokens, 2, line_no)
        if r_min != 0:
            raise ValueError(f"line {line_no}: {s.where} has an annular aperture (CLAP {r_min:g} {r_max:g}): not "
                             "supported, only a circular one (minimum radius 0)")
        s.clap = r_max
    elif op == "STOP":
        s.stop = True
    elif op == "GLAS":
        if len(tokens) < 2:
            raise ValueError(f"line {line_no}: GLAS needs a glass name, got nothing (a broken or truncated line)")
        n_d = _value(tokens, 4, line_no) if len(tokens) > 4 else 0.0
        v_d = _value(tokens, 5, line_no) if len(tokens) > 5 else 0.0
        s.glass = (tokens[1], n_d, v_d, line_no)
    else:                                   # _APERTURE_OPERANDS
        values = [float(t) for t in tokens[1:] if _is_number(t)]
        if any(values):
            raise ValueError(f"line {line_no}: {s.where} has a surface aperture {op} (obscuration, rectangular, "
                             "elliptical or decentred): not supported, only a circular CLAP")


def _is_number(token):
    try:
        float(token)
        return True
    except ValueError:
        return False


# ============================================================================================ glass
def _medium(s: _Raw, catalogues, notes) -> Medium:
    """The medium behind a surface (its ``GLAS`` line; air without one)."""
    if s.glass is None:
        return AIR
    name, n_d, v_d, line = s.glass
    where = f"{s.where}, GLAS line {line}"
    key = name.upper()
    if key == "AIR":
        return AIR
    if key == "MIRROR":
        raise ValueError(f"{s.where}: a mirror (GLAS MIRROR, line {line}) is not supported: imageform's lenses "
                         "refract only")
    if key != MODEL_GLASS:
        # the file's GCAT catalogues first, then imageform's order; a name is looked up in each one's name list
        wanted = [k for c in catalogues for k in _glass.CATALOGUES if c.upper() == k.upper()]
        for cat in dict.fromkeys(wanted + list(_glass.CATALOGUES)):
            match = next((n for n in _glass.catalogue_names(cat) if n.upper() == key), None)
            if match is not None:
                return _glass.catalogue_glass(f"{cat}:{match}")
    if not n_d > 1.0:
        raise ValueError(f"{where}: glass {name!r} is not in the {'/'.join(_glass.CATALOGUES)} catalogues and the "
                         f"line gives no n_d (got {n_d:g}): give a catalogue name or the line's n_d and V_d")
    try:
        medium = _glass.abbe_glass(n_d, v_d, name=f"{where} n_d") if v_d else \
            _glass.fixed_index(n_d, name=f"{where} n_d")
    except ValueError as error:
        raise ValueError(str(error).replace("abbe =", f"{where} V_d =")) from None
    if key != MODEL_GLASS:
        text = (f"{s.where}: glass {name!r} is not in the {'/'.join(_glass.CATALOGUES)} catalogues: read as n_d = "
                f"{n_d:g}, V_d = {v_d:g} from its GLAS line {line}" + ("" if v_d else " (no dispersion)"))
        notes.append(text)
        warnings.warn(text, ZemaxWarning, stacklevel=4)
    return medium


# ============================================================================================ the lens
def _is_dummy(s: _Raw, medium, before) -> bool:
    return s.curv == 0 and not any(v for v, _ in s.parm.values()) and medium.is_air and before.is_air


def _labelled(error: ValueError, labels) -> ValueError:
    """A prescription's message with each ``surfaces[i]`` followed by its ``SURF`` block and line."""
    def name(match):
        i = int(match.group(1))
        return f"{match.group(0)} ({labels[i]})" if i in labels else match.group(0)

    return ValueError(re.sub(r"surfaces\[(\d+)\]", name, str(error)))


def zemax_from_text(text: str, *, name: str = "lens") -> ZemaxLens:
    """A lens from the text of a ``.zmx`` file (see the module docstring for what is read and how).

    Parameters
    ----------
    text : str
        The file's text (:func:`decode_zemax`).
    name : str
        The lens's name when the file has no ``NAME`` line.

    Returns
    -------
    ZemaxLens
        The prescription (SI) with the file's object and image distances and aperture.

    Raises
    ------
    ValueError
        One line naming the line (and the ``SURF`` block) of what cannot be read.

    Examples
    --------
    >>> lens = zemax_from_text('''UNIT MM
    ... ENPD 10
    ... SURF 0
    ...   DISZ INFINITY
    ... SURF 1
    ...   STOP
    ...   DISZ 2
    ...   DIAM 5
    ... SURF 2
    ...   CURV 0.02
    ...   DISZ 4
    ...   GLAS ___BLANK 1 0 1.5 0
    ...   DIAM 10
    ... SURF 3
    ...   CURV -0.02
    ...   DISZ 48.6
    ...   DIAM 10
    ... SURF 4
    ... ''')
    >>> [round(s.radius / MM, 6) for s in lens.prescription.surfaces]
    [0.0, 50.0, -50.0]
    >>> round(lens.prescription.stop_diameter / MM, 6), round(lens.image_distance / MM, 6)
    (10.0, 48.6)
    """
    settings, raw = _parse(text)
    unit_name, _ = settings["unit"]
    unit = ZEMAX_UNITS[unit_name]
    if not raw:
        raise ValueError("the file has no SURF blocks: not a Zemax sequential file (or truncated)")
    if len(raw) < 3:
        raise ValueError(f"the file has {len(raw)} SURF block{'s' if len(raw) > 1 else ''}: a lens needs the object "
                         "surface, at least one lens surface and the image surface (a truncated file?)")
    if len(raw) - 2 > MAX_SURFACES:
        raise ValueError(f"the file has {len(raw) - 2} lens surfaces: out of range, a lens may have at most "
                         f"{MAX_SURFACES}")
    for s in raw:
        if s.type not in ZEMAX_SURFACE_TYPES:
            raise ValueError(f"{s.where}: surface type {s.type or '(none)'} (line {s.type_line}) is not supported: "
                             f"imageform reads {' and '.join(ZEMAX_SURFACE_TYPES)} surfaces")
    obj, image, lens = raw[0], raw[-1], raw[1:-1]
    if obj.glass is not None and obj.glass[0].upper() != "AIR":
        raise ValueError(f"{obj.where}: the object space is {obj.glass[0]} (GLAS line {obj.glass[3]}): it must be "
                         "air")
    if obj.curv != 0:
        raise ValueError(f"{obj.where}: the object surface is curved (CURV {obj.curv:g}): it must be flat")
    if image.curv != 0:
        raise ValueError(f"{image.where}: the image surface is curved (radius {unit / image.curv / MM:.6g} mm): "
                         "imageform's film is flat (or the file is truncated inside the lens)")
    if image.glass is not None and image.glass[0].upper() != "AIR":
        raise ValueError(f"{image.where}: the file ends with glass ({image.glass[0]}) behind its last surface: the "
                         "file is truncated inside the lens, or the image lies in glass")
    for s in [obj, *lens]:
        if s.disz is None:
            raise ValueError(f"{s.where} has no DISZ (thickness): the file is broken or truncated")
    stops = [s for s in raw if s.stop]
    if not stops:
        raise ValueError("no surface is marked STOP: a Zemax file always has one (a truncated file?)")
    if len(stops) > 1:
        raise ValueError(f"{', '.join(s.where for s in stops)} are all marked STOP: exactly one is the stop")
    if obj.stop or image.stop:
        raise ValueError(f"{stops[0].where}: the stop is the {'object' if obj.stop else 'image'} surface: it must "
                         "be a surface of the lens")
    notes: list[str] = []
    object_distance, front_offset = obj.disz * unit, 0.0
    surfaces, labels, before = [], {}, AIR
    placeholder = None
    aperture = settings["aperture"]
    sized = aperture is not None and aperture[0] == "FNUM" or (aperture is None and settings["enpd"] is not None)
    for s in lens:
        medium = _medium(s, settings["gcat"], notes)
        if not math.isfinite(s.disz):
            raise ValueError(f"{s.where}: DISZ INFINITY is out of range: only the object surface may be at infinity")
        thickness = s.disz * unit
        if s.disz < 0:
            raise ValueError(f"{s.where}: DISZ {s.disz:g} is out of range: must be >= 0 (imageform reads surfaces "
                             "front to back)")
        if _is_dummy(s, medium, before) and not s.stop:
            if surfaces:
                last = surfaces[-1]
                surfaces[-1] = dataclasses.replace(last, thickness=last.thickness + thickness)
            else:
                object_distance += thickness
                front_offset += thickness
            before = medium
            continue
        radius = 0.0 if s.curv == 0 else unit / s.curv
        extra = sorted(k for k, (v, _) in s.parm.items() if v and not 1 <= k <= ZEMAX_MAX_PARM)
        if s.type == "EVENASPH" and extra:
            k = extra[0]
            raise ValueError(f"{s.where}: PARM {k} (line {s.parm[k][1]}) is out of range: an even asphere has "
                             f"PARM 1..{ZEMAX_MAX_PARM} (r^2 .. r^16)")
        coefficients = [s.parm.get(i, (0.0, 0))[0] * unit ** (1 - 2 * i) for i in range(1, ZEMAX_MAX_PARM + 1)] \
            if s.type == "EVENASPH" else []
        while coefficients and coefficients[-1] == 0:
            coefficients.pop()
        rim = s.clap if s.clap is not None else s.diam
        if s.stop:
            semi = (rim or 0.0) * unit
            if not sized and not semi > 0:
                raise ValueError(f"{s.where} is the stop, without a DIAM (its semi-diameter), and the file gives no "
                                 "ENPD or FNUM: the aperture is unknown")
            flat_in_air = radius == 0 and not coefficients and medium.is_air
            if not before.is_air:
                raise ValueError(f"{s.where}: the stop lies behind glass ({before.name} in front of it): imageform's "
                                 "stop is a flat surface in air; move the stop to a dummy surface in an air space")
            if flat_in_air:
                labels[len(surfaces)] = f"{s.where}, the stop"
                surfaces.append(Surface(0.0, thickness, AIR, semi or 1.0, True))
                placeholder = len(surfaces) - 1
                before = medium
                continue
            # a stop on a lens surface with air in front: a flat stop at its vertex plane, then the surface
            if not (rim or 0) > 0:
                raise ValueError(f"{s.where}: the stop lies on a lens surface without a DIAM (semi-diameter)")
            front = Surface(radius, thickness, medium, rim * unit, conic=s.coni,
                            aspheric=tuple(coefficients)).sag_extent[0]
            if front < -1e-12:
                raise ValueError(f"{s.where}: the stop lies on a surface that bulges towards the object (inside its "
                                 f"DIAM it reaches {-front / MM:.4g} mm in front of its vertex): a flat stop at its "
                                 "vertex plane would cut the glass; move the stop to a dummy surface in front of "
                                 "the lens")
            labels[len(surfaces)] = f"{s.where}, the stop at its vertex plane"
            surfaces.append(Surface(0.0, 0.0, AIR, semi or 1.0, True))
            placeholder = len(surfaces) - 1
        labels[len(surfaces)] = s.where
        if not (rim or 0) > 0:
            raise ValueError(f"{s.where} has no DIAM (semi-diameter, > 0): every lens surface needs its rim (a broken "
                             "or truncated file?)")
        surfaces.append(Surface(radius, thickness, medium, rim * unit, conic=s.coni, aspheric=tuple(coefficients)))
        before = medium
    if not before.is_air:
        last = lens[-1]
        raise ValueError(f"{last.where}, the last lens surface, has {before.name} behind it (GLAS line "
                         f"{last.glass[3]}) and no surface follows before the image: the file is truncated inside the "
                         "lens, or the image lies in glass")
    if placeholder is None or len(surfaces) < 2:
        raise ValueError(f"the file's lens ({lens[0].where} to {lens[-1].where}) has no refracting surface besides "
                         "its stop and dummy surfaces (a truncated file?)")
    image_distance = surfaces[-1].thickness
    surfaces[-1] = dataclasses.replace(surfaces[-1], thickness=0.0)
    enpd = settings["enpd"]
    if sized:
        # a small stop first (any stop the rims pass), then sized to the file's aperture
        small = 1e-3 * min(s.semi_diameter for i, s in enumerate(surfaces) if i != placeholder) \
            if len(surfaces) > 1 else 1e-6
        surfaces[placeholder] = dataclasses.replace(surfaces[placeholder], semi_diameter=small)
    title = settings["name"] or name
    try:
        p = Prescription(tuple(surfaces), name=title).validated()
    except ValueError as error:
        raise _labelled(error, labels) from None
    if aperture is not None and aperture[0] == "FNUM":
        _, f_number, line = aperture
        try:
            p = p.with_stop(stop_diameter_for_f_number(p, f_number))
        except ValueError as error:
            raise ValueError(f"line {line}: FNUM {f_number:g}: {error}") from None
        described = f"FNUM = {f_number:g}"
    elif sized:
        value, line = enpd
        if not value > 0:
            raise ValueError(f"line {line}: ENPD {value:g} is out of range: the entrance-pupil diameter must be > 0")
        ep_per_stop = _paraxial.entrance_pupil(p)[1] / p.stop_diameter
        p = p.with_stop(value * unit / ep_per_stop, what=f"line {line}: ENPD {value:g} (the stop "
                                                         f"{value * unit / ep_per_stop / MM:.6g} mm)")
        described = f"ENPD = {value * unit / MM:g} mm"
    else:
        described = "stop DIAM"
    return ZemaxLens(p, object_distance, image_distance, described, unit_name, tuple(notes), front_offset)


def read_zemax(path) -> ZemaxLens:
    """Read a ``.zmx`` file (:func:`zemax_from_text`); every error is one line naming the file and line.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.zmx`` file.

    Returns
    -------
    ZemaxLens
        The prescription (named by the file's ``NAME`` line, else the file name) and the file's object and image
        distances and aperture.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"prescription = {str(path)!r} is not a file")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ValueError(f"prescription = {str(path)!r} cannot be read: {error}") from None
    try:
        return zemax_from_text(decode_zemax(data), name=path.name)
    except ValueError as error:
        raise ValueError(f"prescription {path.name}: {error}") from None
