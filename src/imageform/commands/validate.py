"""
``imageform validate`` and ``imageform figures``: the validation report and its figures
=======================================================================================
"""

from __future__ import annotations

import json
from pathlib import Path

from ..figures import measured, raydiagrams
from ..outputs import check_folder_writable
from ..suggest import did_you_mean
from ..validate.experiments import planned
from ..validate.registry import EXPERIMENTS
from ..validate.report import summary_text
from ..validate.report import validate as validation_report


def experiment_list() -> str:
    """``imageform validate --list``: every experiment in report order, its tier and the claims it reports
    (read from the registry's declarations: nothing is rendered)."""
    lines = []
    for entry in planned(quick=False):
        claims = entry.claims + entry.full_claims
        lines.append(f"{entry.name}  [{entry.tier}]  {entry.title}")
        lines.append(f"    claims: {', '.join(claims)}")
    return "\n".join(lines)


def check_only(names) -> None:
    """Refuse unknown ``--only`` names, and ``--only`` with none, before any work: one line naming the nearest
    experiment."""
    if names is not None and not names:
        raise ValueError("--only needs at least one experiment name ('imageform validate --list' lists them)")
    for name in names or ():
        if name not in EXPERIMENTS:
            raise ValueError(f"--only {name!r} is not an experiment{did_you_mean(name, EXPERIMENTS)}: "
                             "'imageform validate --list' lists them")


def check_folder(folder, option: str) -> None:
    """Refuse an output folder that is a file or cannot take one, before any work."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{option} = {str(folder)!r} is a file, not a folder: give a new or existing folder")
    check_folder_writable(folder, option)


DEFAULT_DATA = Path("renders/validation/figure_data.json")
"""Where ``imageform validate`` writes the measured series by default; ``imageform figures`` reads it."""


def read_figure_data(path: Path) -> dict:
    """The measured series of ``path`` (JSON object of figure name -> series), or one line naming the file."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"--data = {str(path)!r} does not exist: give the figure_data.json that "
                         "'imageform validate' writes") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"--data = {str(path)!r} cannot be read ({getattr(error, 'strerror', None) or error})"
                         ) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"--data = {str(path)!r} is not JSON (line {error.lineno}, column {error.colno}: "
                         f"{error.msg}): it must hold the JSON object 'imageform validate' writes") from None
    if not isinstance(data, dict):
        raise ValueError(f"--data = {str(path)!r} holds a JSON {type(data).__name__}: it must hold a JSON object "
                         "of figure name -> measured series, as 'imageform validate' writes")
    return data


def validate(args) -> int:
    if getattr(args, "list", False):
        print(experiment_list())
        return 0
    check_only(args.only)
    check_folder(args.output, "--output")
    if args.only:
        print(f"imageform validate (only {', '.join(args.only)}): rendering ...")
    else:
        print(f"imageform validate ({'quick' if args.quick else 'full'}): rendering every experiment ...")
    report = validation_report(quick=args.quick, folder=args.output, only=args.only or None)
    print(f"{summary_text(report['summary'])}; {report['seconds']:.0f} s")
    print(f"report: {args.output}/report.html, {args.output}/report.md, {args.output}/report.json")
    failed = [c["id"] for c in report["checks"] if c["status"] == "failed"]
    if failed:
        print("FAILED: " + ", ".join(failed))
    return 1 if failed else 0


def figures(args) -> int:
    folder = Path(args.output)
    check_folder(folder, "--output")
    data_file = DEFAULT_DATA if args.data is None else Path(args.data)
    if args.data is None and not data_file.exists():
        check_folder(data_file.parent, "--data")
        print(f"{data_file} not found: running the quick validation for the measured figures ...")
        validation_report(quick=True, folder=str(data_file.parent), progress=None)
    data = read_figure_data(data_file)
    drawn = raydiagrams.draw_all(folder)
    drawn |= measured.draw_all(data, folder)
    for name, paths in drawn.items():
        if paths:
            print(f"{name}: {', '.join(paths)}")
    return 0
