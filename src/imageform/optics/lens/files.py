"""
Lens files
==========

:func:`load_prescription` reads a lens file by its extension: a prescription TOML (the contract's format,
:func:`~imageform.optics.lens.prescription.prescription_from_table`), a pbrt-v4 ``.dat`` lens file
(:func:`~imageform.optics.lens.prescription.prescription_from_dat`) or a Zemax ``.zmx`` file
(:func:`~imageform.optics.lens.zemax.read_zemax`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from .prescription import Prescription, prescription_from_dat, prescription_from_table
from .zemax import read_zemax

__all__ = ["load_prescription"]


def load_prescription(path) -> Prescription:
    """Read a prescription file: TOML (contract), a pbrt-v4 ``.dat`` lens file or a Zemax ``.zmx`` file
    (:mod:`~imageform.optics.lens.zemax`; its stop sized to the file's aperture), by extension."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"prescription = {str(path)!r} is not a file")
    if path.suffix.lower() == ".zmx":                   # a Zemax file: its own encodings and messages
        return read_zemax(path).prescription
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"prescription = {str(path)!r} cannot be read: {error}") from None
    try:
        if path.suffix.lower() == ".dat":
            return prescription_from_dat(text, name=path.name)
        if path.suffix.lower() != ".toml":
            raise ValueError("must end in .toml (a prescription), .dat (a pbrt-v4 lens file) or .zmx (Zemax)")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise ValueError(f"not valid TOML: {error}") from None
        return prescription_from_table(data, name=path.stem)
    except ValueError as error:
        raise ValueError(f"prescription {path.name}: {error}") from None
