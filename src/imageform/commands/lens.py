"""
``imageform lens PRESCRIPTION``: a real lens's report
=====================================================
"""

from __future__ import annotations

import os
from pathlib import Path

from ..outputs import check_folder_writable
from ..procedures.lens_report import format_table, is_lens_report, write_lens_report
from ..units import MM


def main(args) -> int:
    for name in ("f_number", "stop_diameter", "focus_distance", "field"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise ValueError(f"--{name.replace('_', '-')} = {value!r} is out of range: must be > 0")
    folder = Path(args.output or f"renders/lenses/{Path(args.prescription).stem}")
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--output = {str(folder)!r} is not a folder: give a new or empty folder")
    if folder.is_dir() and any(folder.iterdir()) and not is_lens_report(folder) and not args.force:
        raise ValueError(f"--output = {str(folder)!r} is a non-empty folder that holds no lens report: give an "
                         "empty or new folder (or --force)")
    check_folder_writable(folder, "--output")
    try:
        report = write_lens_report(
            args.prescription, folder, f_number=args.f_number,
            stop_diameter=None if args.stop_diameter is None else args.stop_diameter * MM,
            focus_distance=None if args.focus_distance is None else args.focus_distance * MM,
            field=None if args.field is None else __import__("math").radians(args.field))
    except ValueError as error:
        # the f-number is the user's, unchanged: name it as written on the command line
        if str(error).startswith("f_number = "):
            raise ValueError(f"--f-number{str(error)[len('f_number'):]}") from None
        raise
    print(format_table(report))
    print()
    for path in report["files"]:
        print(f"wrote {os.path.relpath(path)}")
    return 0
