"""
The ``imageform`` command
=========================

Subcommands:

- ``imageform example N``: worked example N of the notes (1-6), computed by
  the analytic model, beside the values the notes print;
- ``imageform render SCENE.toml [-o OUT.exr] [--spp N] [--seed S] [--variant V]``;
- ``imageform validate [--quick]``: the validation report;
- ``imageform figures``: every figure into ``renders/figures``;
- ``imageform variants``: which Mitsuba variants work here (probed in
  subprocesses) and which one ``auto`` picks;
- ``imageform demo``: what ``make demo`` runs.
"""

from __future__ import annotations

import argparse
import sys

from . import __version__

__all__ = ["main", "build_parser"]


def _cmd_example(args) -> int:
    from .optics.examples import EXAMPLES, example  # noqa: PLC0415

    numbers = sorted(EXAMPLES) if args.number == "all" else [int(args.number)]
    for i, number in enumerate(numbers):
        if i:
            print()
        print(example(number).format())
    return 0


def _cmd_variants(args) -> int:
    from . import variants  # noqa: PLC0415

    for kind in ("mono", "rgb", "spectral"):
        report = variants.probe_report(kind, refresh=args.refresh)
        chosen = next((v for v, (ok, _) in report.items() if ok), None)
        print(f"{kind}: auto -> {chosen}")
        for variant, (ok, reason) in report.items():
            print(f"  {'ok  ' if ok else 'FAIL'} {variant:<20} {reason}")
    return 0


def _cmd_render(args) -> int:
    from .scene import load_scene  # noqa: PLC0415
    from .scene.output import render_to_files  # noqa: PLC0415

    scene = load_scene(args.scene)
    exr, side, image, _ = render_to_files(scene, args.output, spp=args.spp, seed=args.seed, variant=args.variant)
    meta = image.metadata
    print(f"{exr}  ({image.data.shape[1]}x{image.data.shape[0]}, {meta['imageform:spp']} spp, "
          f"{meta['imageform:variant']}, {meta['imageform:integrator']}, {image.info['seconds']:.1f} s)")
    print(f"{side}")
    return 0


def _cmd_validate(args) -> int:
    from .validate.report import validate  # noqa: PLC0415

    print(f"imageform validate ({'quick' if args.quick else 'full'}): rendering every experiment ...")
    report = validate(quick=args.quick, folder=args.output, only=args.only or None)
    from .validate.report import summary_text  # noqa: PLC0415

    print(f"{summary_text(report['summary'])}; {report['seconds']:.0f} s")
    print(f"report: {args.output}/report.md, {args.output}/report.json")
    failed = [c["id"] for c in report["checks"] if c["status"] == "failed"]
    if failed:
        print("FAILED: " + ", ".join(failed))
    return 1 if failed else 0


def _cmd_figures(args) -> int:
    import json  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from .figures import measured, raydiagrams  # noqa: PLC0415

    folder = Path(args.output)
    drawn = raydiagrams.draw_all(folder)
    data_file = Path(args.data)
    if not data_file.is_file():
        from .validate.report import validate  # noqa: PLC0415

        print(f"{data_file} not found: running the quick validation for the measured figures ...")
        validate(quick=True, folder=str(data_file.parent), progress=None)
        data = json.loads(data_file.read_text())
    else:
        data = json.loads(data_file.read_text())
    drawn |= measured.draw_all(data, folder)
    for name, paths in drawn.items():
        if paths:
            print(f"{name}: {', '.join(paths)}")
    return 0


def _cmd_demo(args) -> int:
    from . import demo  # noqa: PLC0415

    return demo.main(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="imageform", description=__doc__.split("\n\n")[0].strip("= \n"))
    parser.add_argument("--version", action="version", version=f"imageform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("example", help="print a worked example of the notes, computed by the model")
    p.add_argument("number", choices=[str(n) for n in range(1, 7)] + ["all"], help="1-6 or 'all'")
    p.set_defaults(func=_cmd_example)

    p = sub.add_parser("variants", help="probe which Mitsuba variants work on this machine")
    p.add_argument("--refresh", action="store_true", help="ignore the cached probe results")
    p.set_defaults(func=_cmd_variants)

    p = sub.add_parser("render", help="render a scene file to EXR plus a JSON sidecar")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", default=None, help="output EXR (default renders/<scene-name>.exr)")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel (overrides the file)")
    p.add_argument("--seed", type=int, default=None, help="random seed (overrides the file)")
    p.add_argument("--variant", default=None, help="Mitsuba variant (overrides the file; default auto)")
    p.set_defaults(func=_cmd_render)

    p = sub.add_parser("validate", help="render every validation experiment and write the report")
    p.add_argument("--quick", action="store_true", help="the fast tier (within 3 minutes on 2 cores)")
    p.add_argument("--output", default="renders/validation", help="report folder (default renders/validation)")
    p.add_argument("--only", nargs="*", help="run only these experiments (function names)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("figures", help="redraw every figure into renders/figures")
    p.add_argument("--output", default="renders/figures")
    p.add_argument("--data", default="renders/validation/figure_data.json",
                   help="measured series from imageform validate (run if missing)")
    p.set_defaults(func=_cmd_figures)

    p = sub.add_parser("demo", help="what 'make demo' runs")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel (default: the scene's)")
    p.set_defaults(func=_cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except ValueError as error:
        print(f"imageform: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("imageform: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
