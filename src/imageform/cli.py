"""
The ``imageform`` command
=========================

Subcommands:

- ``imageform example N``: worked example N of the notes (1-6), computed by
  the analytic model, beside the values the notes print;
- ``imageform render SCENE.toml [-o OUT.exr] [--spp N] [--seed S] [--variant V] [--force] [--preview]
  [--isp PICTURE [--isp-bits 16]]``;
- ``imageform simulate PICTURE --camera CAMERA.toml [-o OUT.exr] [--distance MM] [--width MM] [--depth DEPTH]
  ...``: a picture (or RGB-D) through a camera;
- ``imageform lens PRESCRIPTION [-o DIR] [--f-number N | --stop-diameter MM] [--focus-distance MM]``: a real
  lens's first-order table and analysis figures;
- ``imageform focus SCENE [--region U0,V0,U1,V1] [--key KEY]``: autofocus by gradient (JSON);
- ``imageform show FILE.exr``: header, units and statistics of an EXR;
- ``imageform colorchecker CAMERA.toml [-o DIR] [--illuminant NAME]``: the ColorChecker through a colour camera,
  its fitted colour correction matrix and Delta E 2000;
- ``imageform emva1288 SCENE.toml [-o DIR] [--steps N]``: the EMVA 1288 photon transfer series;
- ``imageform sweep FILE [-o DIR] [--scheduler ADDRESS] [--workers N]``: parameter grids on Dask;
- ``imageform validate [--quick]``: the validation report;
- ``imageform figures``: every figure into ``renders/figures``;
- ``imageform variants``: which Mitsuba variants work here (probed in
  subprocesses) and which one ``auto`` picks;
- ``imageform demo``: what ``make demo`` runs.
"""

from __future__ import annotations

import argparse
import sys

from ._version import __version__

__all__ = ["main", "run", "build_parser"]


def _cmd_example(args) -> int:
    from .optics.examples import EXAMPLES, example  # noqa: PLC0415

    numbers = sorted(EXAMPLES) if args.number == "all" else [int(args.number)]
    for i, number in enumerate(numbers):
        if i:
            print()
        print(example(number).format())
    return 0


def _cmd_lens(args) -> int:
    import os  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from .outputs import check_folder_writable  # noqa: PLC0415
    from .procedures.lens_report import format_table, is_lens_report, write_lens_report  # noqa: PLC0415
    from .units import MM  # noqa: PLC0415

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
    report = write_lens_report(
        args.prescription, folder, f_number=args.f_number,
        stop_diameter=None if args.stop_diameter is None else args.stop_diameter * MM,
        focus_distance=None if args.focus_distance is None else args.focus_distance * MM,
        field=None if args.field is None else __import__("math").radians(args.field))
    print(format_table(report))
    print()
    for path in report["files"]:
        print(f"wrote {os.path.relpath(path)}")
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
    output = args.output or f"renders/{scene.name}.exr"
    isp = _isp_plan(args, scene)
    # every output (EXR, sidecar, preview, raw, picture) against each other and the scene's inputs, before any work
    _check_render_outputs(output, args.force, scene_path=args.scene, raw=args.raw, inputs=scene.input_files,
                          preview=args.preview, isp=args.isp)
    if args.raw:
        _check_raw(args.raw, scene)
    print(f"imageform: rendering {args.scene} -> {output}", file=sys.stderr, flush=True)
    exr, side, image, _ = render_to_files(scene, output, spp=args.spp, seed=args.seed, variant=args.variant,
                                          force=args.force, scene_path=args.scene, process=isp and isp.run)
    _print_written(args, exr, side, image, isp)
    return 0


def _isp_plan(args, scene):
    """Check ``--isp`` and ``--isp-bits`` against the scene before any work (one line): the suffix, the depth,
    a [sensor], the curves an illuminant white balance or an "auto" CCM needs."""
    if args.isp is None:
        if getattr(args, "isp_bits", None) is not None:
            raise ValueError(f"--isp-bits {args.isp_bits} needs --isp (the picture it sets the depth of)")
        return None
    from .isp.output import IspOutput  # noqa: PLC0415

    return IspOutput(args.isp, scene, args.isp_bits)


def _cmd_simulate(args) -> int:
    from pathlib import Path  # noqa: PLC0415

    from .procedures.simulate import simulate_scene, simulate_variant  # noqa: PLC0415
    from .scene.output import render_to_files  # noqa: PLC0415

    output = args.output or f"renders/{Path(args.picture).stem}.exr"
    inputs = [Path(args.picture), *([Path(args.depth)] if args.depth else [])]
    if args.isp is not None:
        from .isp.picture import picture_bits  # noqa: PLC0415

        picture_bits(args.isp, args.isp_bits)
    _check_render_outputs(output, args.force, scene_path=args.camera, raw=args.raw, inputs=inputs,
                          preview=args.preview, isp=args.isp)
    scene, colour = simulate_scene(args.picture, args.camera, distance=args.distance, width=args.width,
                                   luminance=args.luminance, depth=args.depth, depth_scale=args.depth_scale)
    variant = simulate_variant(scene, colour)
    isp = _isp_plan(args, scene)
    if args.raw:
        _check_raw(args.raw, scene)
    print(f"imageform: simulating {args.picture} through {args.camera} -> {output}", file=sys.stderr, flush=True)
    exr, side, image, _ = render_to_files(scene, output, spp=args.spp, seed=args.seed, variant=variant,
                                          force=args.force, scene_path=args.camera, process=isp and isp.run)
    _print_written(args, exr, side, image, isp)
    return 0


def _print_written(args, exr, side, image, isp=None):
    """Write the --preview, --raw and --isp files of a render, and print what ``render``/``simulate`` wrote."""
    meta = image.metadata
    print(f"{exr}  ({image.data.shape[1]}x{image.data.shape[0]}, {meta['imageform:spp']} spp, "
          f"{meta['imageform:variant']}, {meta['imageform:integrator']}, {image.info['seconds']:.1f} s)")
    print(f"{side}")
    if args.preview:
        from .preview import write_preview  # noqa: PLC0415

        print(write_preview(image, _preview_path(exr)))
    if args.raw:
        import numpy as np  # noqa: PLC0415

        from .sensor.rawfile import write_raw  # noqa: PLC0415

        names = [c for c in image.channels if c.startswith("DN")]
        planes = image.channel(names[0]) if len(names) == 1 else np.stack([image.channel(n) for n in names], -1)
        print(write_raw(args.raw, planes))
    if isp is not None:
        print(isp.write())


def _check_raw(path, scene):
    """Refuse a ``--raw`` the scene cannot give before the render: no [sensor], or a suffix other than
    .png/.tif/.tiff (any DN layout fits either container: grey, or 16-bit RGB). The path itself is checked with
    every other output by :func:`_check_render_outputs`."""
    from pathlib import Path  # noqa: PLC0415

    from .sensor.rawfile import RAW_SUFFIXES  # noqa: PLC0415

    path = Path(path)
    if scene.sensor is None:
        raise ValueError(f"--raw {str(path)!r} needs a [sensor] table in the scene (the raw file holds its DN)")
    if path.suffix.lower() not in RAW_SUFFIXES:
        raise ValueError(f"--raw {str(path)!r} is invalid: must end in {', '.join(RAW_SUFFIXES)}")


def _cmd_sweep(args) -> int:
    from .sweeps import sweep  # noqa: PLC0415

    frame = sweep(args.file, args.output, workers=args.workers, scheduler=args.scheduler, force=args.force)
    folder = frame.attrs["folder"]
    errors = int(frame.attrs["errors"])
    moved = int(frame.attrs.get("previous", 0))
    print(f"{folder}/results.parquet: {len(frame)} cases, {errors} failed"
          + (f"; {moved} rows of cases no longer in this sweep moved to {folder}/previous/results.parquet"
             if moved else ""))
    if errors:
        for _, row in frame[frame["error"].astype(bool)].iterrows():
            print(f"  case {row['case']}: {row['error']}", file=sys.stderr)
        return 1
    return 0


def _cmd_emva1288(args) -> int:
    from pathlib import Path  # noqa: PLC0415

    from .procedures.emva1288 import run  # noqa: PLC0415
    from .scene import load_scene  # noqa: PLC0415
    from .sensor.emva1288 import QUANTITIES  # noqa: PLC0415

    scene = load_scene(args.scene)
    folder = Path(args.output or f"renders/emva1288/{scene.name}")
    report = run(scene, folder, steps=args.steps, spp=args.spp, seed=args.seed, force=args.force,
                 scene_path=args.scene)
    m, c = report["measured"], report["configured"]
    print(f"{folder}/EMVA1288descriptor.txt, report.json, report.md ({report['seconds']:.1f} s)")
    for key in ("K", "QE", "sigma_d", "saturation_capacity", "dark_current_mean", "dsnu", "prnu"):
        row, q = m[key], QUANTITIES[key]
        value = f"{row['value']:.6g}" if isinstance(row["value"], float) else str(row["value"])
        note = "" if row["valid"] else f"  INVALID: {row['reason']}"
        print(f"  {key} ({q.symbol}): {value} {q.unit} (configured {c[key]:.6g}){note}")
    return 0


def _preview_path(exr):
    from pathlib import Path  # noqa: PLC0415

    return Path(exr).with_suffix(".png")


def _check_render_outputs(output, force, *, scene_path=None, raw=None, inputs=(), preview=True, isp=None):
    """The render command's outputs (EXR, sidecar, the preview PNG when asked, --raw, --isp) through the one
    output check (:func:`imageform.scene.output.check_output`)."""
    from pathlib import Path  # noqa: PLC0415

    from .outputs import Output  # noqa: PLC0415
    from .scene.output import check_output  # noqa: PLC0415

    extra = ()
    if isp is not None:
        from .isp.picture import is_imageform_picture  # noqa: PLC0415

        extra = (Output(Path(isp), "--isp", is_imageform_picture),)
    check_output(output, scene_path, force, preview=_preview_path(output) if preview else None, raw=raw,
                 inputs=inputs, extra=extra)


def _cmd_focus(args) -> int:
    from .jsonio import json_text  # noqa: PLC0415
    from .procedures.focus import focus, key_value, parse_region, region_pixels  # noqa: PLC0415
    from .scene import load_scene  # noqa: PLC0415

    scene = load_scene(args.scene)
    region = None if args.region is None else parse_region(args.region)
    key_value(scene, args.key)                      # bad key and region: one line, before any work
    region_pixels(scene, region)
    result = focus(scene, args.key, region=region, spp=args.spp, seed=args.seed)
    if not result.converged:
        print(f"imageform: warning: no convergence in {result.evaluations} evaluations: the value is the last "
              "bracket's best estimate", file=sys.stderr)
    print(json_text(result.to_json()), end="")
    return 0


def _cmd_show(args) -> int:
    from .image import describe  # noqa: PLC0415

    print(describe(args.file))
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


def _cmd_colorchecker(args) -> int:
    import os  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from .procedures.chart import write_colorchecker  # noqa: PLC0415

    folder = Path(args.output or f"renders/colorchecker/{Path(args.camera).stem}_{args.illuminant}")
    print(f"imageform: rendering the ColorChecker under {args.illuminant} through {args.camera}", file=sys.stderr,
          flush=True)
    report = write_colorchecker(args.camera, folder, args.illuminant, spp=args.spp, seed=args.seed, force=args.force)
    floor = report["floor"]
    print(f"Delta E 2000 through {report['sensitivity']} under {report['illuminant']}: mean {report['mean']:.3f}, "
          f"max {report['max']:.3f} (the 3x3 floor of these curves: mean {floor['mean']:.3f}, max "
          f"{floor['max']:.3f})")
    for path in report["files"]:
        print(f"wrote {os.path.relpath(path)}")
    return 0


def _cmd_demo(args) -> int:
    from . import demo  # noqa: PLC0415

    return demo.main(args)


def _add_isp_options(p):
    p.add_argument("--isp", default=None, help="also write the processed picture (.png, .jpg, .tiff): the sensor's "
                                               "DN through the scene's [isp] (or its defaults); needs a [sensor]")
    p.add_argument("--isp-bits", type=int, default=None, help="bits per channel of the --isp picture: 8 (PNG, "
                                                              "JPEG; the default) or 16 (PNG, TIFF; TIFF's default)")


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

    p = sub.add_parser("render", help="render a scene file to EXR plus a JSON sidecar",
                       description="Render SCENE through its physical camera. Writes OUT.exr (float32 film "
                                   "illuminance in lux, or irradiance in W/m^2) and OUT.json (the resolved scene, "
                                   "analytic predictions, OpenCV intrinsics, timing), committed together. Every "
                                   "output (EXR, sidecar, --preview, --raw) is checked before rendering, against "
                                   "the others and the files the scene reads: an existing file that imageform did "
                                   "not write is never replaced without --force; a directory, FIFO or input "
                                   "never; a folder must take a file (tried). Predictions that cannot be made for "
                                   "the set-up are listed in the sidecar's predictions.missing.")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", default=None, help="output EXR, must end in .exr (default "
                                                        "renders/<scene-name>.exr); the sidecar is OUT.json")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel, 1 to 2^24 (overrides the file)")
    p.add_argument("--seed", type=int, default=None, help="random seed, 0 to 2^31-1 (overrides the file)")
    p.add_argument("--variant", default=None, help="Mitsuba variant (overrides the file; default auto; "
                                                   "'imageform variants' lists the working ones)")
    p.add_argument("--force", action="store_true", help="replace existing output files that imageform did not write")
    p.add_argument("--preview", action="store_true", help="also write OUT.png, a tone-mapped 8-bit view (exposure "
                                                         "and scale in its text chunk)")
    p.set_defaults(func=_cmd_render)

    p.add_argument("--raw", default=None, help="also write the sensor's DN as a 16-bit file (.tiff or .png; "
                                              "needs a [sensor] table)")
    _add_isp_options(p)

    p = sub.add_parser("simulate", help="render a picture (or RGB-D) through a scene file's camera",
                       description="PICTURE (PNG, JPEG or TIFF of 8 or 16 bits, sRGB-decoded; or EXR, linear) "
                                   "becomes a self-luminous Lambertian plane facing the camera of CAMERA.toml, "
                                   "centred on its axis; with --depth, a mesh at each pixel's depth. Written as "
                                   "by 'imageform render': OUT.exr, OUT.json, --raw, --preview, every output "
                                   "checked before any work.")
    p.add_argument("picture", help="picture file (.png, .jpg, .jpeg, .tif, .tiff, .exr)")
    p.add_argument("--camera", required=True, help="scene file (TOML) whose [render], [camera] and [sensor] "
                                                   "are used (its objects are rendered too)")
    p.add_argument("-o", "--output", default=None, help="output EXR (default renders/<picture-name>.exr)")
    p.add_argument("--distance", type=float, default=None, help="mm from the camera's position along its axis "
                                                                "(default: the focus distance; required for "
                                                                "a pinhole)")
    p.add_argument("--width", type=float, default=None, help="mm (default: the width whose image fills the "
                                                             "film's width)")
    p.add_argument("--luminance", type=float, default=100.0, help="cd/m^2 of a linear value 1 (W m^-2 sr^-1 in "
                                                                  "irradiance scenes; default 100)")
    p.add_argument("--depth", default=None, help="depth map, mm along the axis from the camera's position "
                                                 "(EXR, or 16-bit PNG times --depth-scale)")
    p.add_argument("--depth-scale", type=float, default=None, help="mm per count of a 16-bit PNG depth map")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel, 1 to 2^24 (overrides the file)")
    p.add_argument("--seed", type=int, default=None, help="random seed, 0 to 2^31-1 (overrides the file)")
    p.add_argument("--raw", default=None, help="also write the sensor's DN (.tiff or .png; needs a [sensor])")
    _add_isp_options(p)
    p.add_argument("--preview", action="store_true", help="also write OUT.png, a tone-mapped 8-bit view")
    p.add_argument("--force", action="store_true", help="replace existing output files that imageform did not write")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("emva1288", help="the EMVA 1288 photon transfer series of the scene's camera and sensor",
                       description="Render the scene's film once, expose a uniform film at its mean level through "
                                   "the [sensor] from dark to beyond saturation (two images and two dark images "
                                   "per step, 16 of each at half saturation) and write DIR/EMVA1288descriptor.txt "
                                   "(the EMVA 1288 reference implementation's format), the 16-bit TIFF images, "
                                   "DIR/report.json and report.md (K, QE, sigma_d, saturation capacity, SNR_max, "
                                   "dynamic range, linearity error, dark current, DSNU, PRNU beside the configured "
                                   "values; results the measurement cannot stand behind are marked invalid with "
                                   "the reason) and the photon transfer, SNR and linearity figures. The folder is "
                                   "written as a unit: a failed run leaves the previous one whole.")
    p.add_argument("scene", help="scene file (TOML) with a [sensor] table")
    p.add_argument("-o", "--output", default=None, help="output folder (default renders/emva1288/<scene-name>)")
    p.add_argument("--steps", type=int, default=50, help="exposure steps, 50 to 1000 (default 50)")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel of the one render (overrides the file)")
    p.add_argument("--seed", type=int, default=None, help="seed of the render and the sensor noise")
    p.add_argument("--force", action="store_true", help="replace files in the folder that imageform did not write "
                                                        "(EMVA1288descriptor.txt, report.json, report.md, and "
                                                        "everything in images/ and figures/)")
    p.set_defaults(func=_cmd_emva1288)

    p = sub.add_parser("sweep", help="render a grid of scene parameters on Dask into one Parquet table",
                       description="Render every case of a sweep file (a base scene, a [grid] and [zip] of dotted "
                                   "scene keys) as Dask tasks, on an embedded local cluster (one worker process per "
                                   "core) or a running cluster (--scheduler), into DIR/cases/*.exr (+ sidecars) and "
                                   "DIR/results.parquet (one row per case: parameters, pred.* predictions, "
                                   "measurements with .se columns, exr, seconds, error), DIR/figures and the "
                                   "manifest DIR/sweep.json. A rerun renders only the cases whose row, EXR or "
                                   "sidecar is missing or incomplete; rows of an earlier sweep file move to "
                                   "DIR/previous. Exit status 1 when a case failed (its row holds the error).")
    p.add_argument("file", help="sweep file (TOML)")
    p.add_argument("-o", "--output", default=None, help="output folder (default renders/sweeps/<sweep-name>)")
    p.add_argument("--workers", type=int, default=None, help="worker processes of the embedded cluster "
                                                              "(default and most: one per core, as many as "
                                                              "the memory holds)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (tcp://host:8786); "
                                                     "it must answer within 20 s")
    p.add_argument("--force", action="store_true", help="use a non-empty folder that holds no sweep manifest, "
                                                        "replacing files of the sweep's names")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("lens", help="a real lens's first-order table and analysis figures",
                       description="Read a prescription (TOML, or a pbrt-v4 .dat lens file), optionally resize its "
                                   "stop and focus it, print the first-order table (focal length, focal distances, "
                                   "principal planes, pupils, f-numbers, image distance) and write DIR/"
                                   "first_order.json and .txt and the figures layout (ray fans), spots, distortion "
                                   "and relative_illumination (PNG and PDF).")
    p.add_argument("prescription", help="prescription file (.toml or .dat)")
    p.add_argument("-o", "--output", default=None, help="output folder (default renders/lenses/<name>)")
    p.add_argument("--f-number", type=float, default=None, help="resize the stop to this f-number")
    p.add_argument("--stop-diameter", type=float, default=None, help="stop diameter (mm)")
    p.add_argument("--focus-distance", type=float, default=None,
                   help="object distance in front of the front vertex (mm; default infinity)")
    p.add_argument("--field", type=float, default=None,
                   help="half field angle of the analysis (deg; default: a 36 x 24 mm film's corner)")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder that holds no lens report")
    p.set_defaults(func=_cmd_lens)

    p = sub.add_parser("focus", help="autofocus by gradient: the key value of the sharpest film (JSON)",
                       description="Find by gradient the value of KEY (default camera.image_distance) that maximises "
                                   "the sharpness of the film (the mean squared image gradient) in the region, and "
                                   "print JSON {key, value, sharpness, evaluations} (value in the key's file unit, "
                                   "mm). Each evaluation is one reverse-mode gradient (imageform.gradient) with the "
                                   "same seed; the search brackets the maximum by the derivative's sign and refines "
                                   "it by the cubic through the bracket's values and derivatives (safeguarded by the "
                                   "secant and by halving).")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--region", default=None, help="U0,V0,U1,V1: mm on the film (u right, v up; default the whole "
                                                  "film); --region=-1,... when the first is negative")
    p.add_argument("--key", default="camera.image_distance", help="dotted scene key to move (default "
                                                                   "camera.image_distance)")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel of each evaluation (default the file's)")
    p.add_argument("--seed", type=int, default=None, help="seed of every evaluation (default the file's)")
    p.set_defaults(func=_cmd_focus)

    p = sub.add_parser("show", help="print the header, units and statistics of an EXR",
                       description="Print an EXR's size, channels, units, imageform header attributes (camera, "
                                   "variant, spp, seed) and per-channel statistics (min, mean, max over the finite "
                                   "pixels; NaN, +inf and -inf counted). A truncated or damaged file is refused.")
    p.add_argument("file", help="EXR file")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser("validate", help="render every validation experiment and write the report")
    p.add_argument("--quick", action="store_true", help="the fast tier (about 3 minutes on 2 cores)")
    p.add_argument("--output", default="renders/validation", help="report folder (default renders/validation)")
    p.add_argument("--only", nargs="*", help="run only these experiments (function names)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("figures", help="redraw every figure into renders/figures")
    p.add_argument("--output", default="renders/figures")
    p.add_argument("--data", default="renders/validation/figure_data.json",
                   help="measured series from imageform validate (run if missing)")
    p.set_defaults(func=_cmd_figures)

    p = sub.add_parser("colorchecker", help="a camera's colour through the ColorChecker: the fitted CCM and Delta E",
                       description="Render the 24-patch ColorChecker (colour-science's N Ohta spectra) under the "
                                   "illuminant through the camera and [sensor] (with spectral_sensitivity) of "
                                   "CAMERA.toml, centred at its focus distance and filling 85 % of the film, "
                                   "exposed so that the white patch reaches 40 % of the full well; process it "
                                   "up to linear sRGB (black level, the illuminant's white balance, [isp].demosaic), "
                                   "fit the colour correction matrix on the patch means (least squares in linear "
                                   "sRGB, rows summing to one) and write DIR/ccm.json (matrix, white_balance, "
                                   "illuminant, sensitivity), DIR/report.json (per patch reference and measured "
                                   "L*a*b* and Delta E 2000, the mean and the max, and the floor: the same fit on "
                                   "the camera's noise-free spectral patch values) and DIR/chart.png. Every output "
                                   "is checked before the render.")
    p.add_argument("camera", help="scene file (TOML) with [camera] and a [sensor] with spectral_sensitivity")
    p.add_argument("-o", "--output", default=None, help="output folder (default "
                                                        "renders/colorchecker/<camera-name>_<illuminant>)")
    p.add_argument("--illuminant", default="D65", help="the light and the white balance: an illuminant of "
                                                       "colour-science (default D65; A, D50, FL2, ...)")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel (overrides the file)")
    p.add_argument("--seed", type=int, default=None, help="seed of the render and the sensor noise")
    p.add_argument("--force", action="store_true", help="replace ccm.json, report.json, chart.png that imageform "
                                                        "did not write")
    p.set_defaults(func=_cmd_colorchecker)

    p = sub.add_parser("demo", help="what 'make demo' runs")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel (default: the scene's)")
    p.set_defaults(func=_cmd_demo)
    return parser


_INTERRUPTED = False


def _on_sigint(signum, frame):
    global _INTERRUPTED
    _INTERRUPTED = True
    raise KeyboardInterrupt


def run() -> None:
    """The ``imageform`` program: :func:`main`, then exit. After a Ctrl-C the process ends at once with 130:
    Dr.Jit can be stopped inside a kernel's tracing, and its clean-up at interpreter exit would then abort
    (measured: 2 of 60 interrupts at random moments ended in SIGABRT). Every file was already removed or
    committed by then (temporary files are cleaned as the KeyboardInterrupt unwinds)."""
    import os  # noqa: PLC0415

    status = main()
    if status == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    raise SystemExit(status)


def main(argv: list[str] | None = None) -> int:
    import signal  # noqa: PLC0415
    import warnings  # noqa: PLC0415

    global _INTERRUPTED
    _INTERRUPTED = False
    # Ctrl-C anywhere ends with one line and status 130, also where native code (a Mitsuba kernel, a
    # callback) turns the KeyboardInterrupt into another exception: the flag says it was the user
    signal.signal(signal.SIGINT, _on_sigint)
    warnings.showwarning = lambda message, category, *rest, **kw: print(f"imageform: warning: {message}",
                                                                          file=sys.stderr)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        return args.func(args)
    except BaseException as error:  # noqa: BLE001 - every exit path is one line
        if _INTERRUPTED or isinstance(error, KeyboardInterrupt):
            print("imageform: interrupted", file=sys.stderr)
            return 130
        if isinstance(error, SystemExit):
            raise
        if isinstance(error, ValueError):
            print(f"imageform: error: {str(error).splitlines()[0] if str(error) else type(error).__name__}",
                  file=sys.stderr)
            return 2
        if isinstance(error, OSError):
            where = f" {error.filename!r}:" if getattr(error, "filename", None) else ""
            print(f"imageform: error:{where} {error.strerror or error}", file=sys.stderr)
            return 1
        raise

if __name__ == "__main__":
    run()
