"""
``imageform validate`` and ``imageform figures``: the validation report and its figures
=======================================================================================
"""

from __future__ import annotations

import json
from pathlib import Path

from ..figures import measured, raydiagrams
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
    """Refuse unknown ``--only`` names before any work: one line naming the nearest experiment."""
    for name in names or ():
        if name not in EXPERIMENTS:
            raise ValueError(f"--only {name!r} is not an experiment{did_you_mean(name, EXPERIMENTS)}: "
                             "'imageform validate --list' lists them")


def validate(args) -> int:
    if getattr(args, "list", False):
        print(experiment_list())
        return 0
    check_only(args.only)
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
    drawn = raydiagrams.draw_all(folder)
    data_file = Path(args.data)
    if not data_file.is_file():
        print(f"{data_file} not found: running the quick validation for the measured figures ...")
        validation_report(quick=True, folder=str(data_file.parent), progress=None)
        data = json.loads(data_file.read_text())
    else:
        data = json.loads(data_file.read_text())
    drawn |= measured.draw_all(data, folder)
    for name, paths in drawn.items():
        if paths:
            print(f"{name}: {', '.join(paths)}")
    return 0
