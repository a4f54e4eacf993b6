"""
The ``imageform`` command
=========================

Subcommands (``imageform --help`` gives a line for each, ``imageform COMMAND --help`` its options):

- ``imageform example N``: worked example N of the notes (1-6), computed by
  the analytic model, beside the values the notes print;
- ``imageform render SCENE.toml [-o OUT.exr] [--spp N] [--seed S] [--variant V] [--force] [--no-preview]
  [--raw RAW] [--isp PICTURE [--isp-bits 16]]``: OUT.exr, its sidecar OUT.json and the preview OUT.png;
- ``imageform simulate PICTURE --camera CAMERA.toml [-o OUT.exr] [--distance MM] [--width MM] [--depth DEPTH]
  ...``: a picture (or RGB-D) through a camera;
- ``imageform lens PRESCRIPTION [-o DIR] [--f-number N | --stop-diameter MM] [--focus-distance MM]``: a real
  lens's (TOML, .dat, .zmx) first-order table and analysis figures (PSF and MTF among them);
- ``imageform focus SCENE [--region U0,V0,U1,V1] [--key KEY] [-o OUT.exr]``: autofocus by gradient (JSON);
- ``imageform show FILE.exr``: header, units and statistics of an EXR;
- ``imageform preview FILE.exr [-o PNG] [--exposure STOPS] [--channel NAME]``: the tone-mapped view of an EXR;
- ``imageform colorchecker CAMERA.toml [-o DIR] [--illuminant NAME]``: the ColorChecker through a colour camera,
  its fitted colour correction matrix and Delta E 2000;
- ``imageform emva1288 SCENE.toml [-o DIR] [--steps N]``: the EMVA 1288 photon transfer series;
- ``imageform sweep FILE [-o DIR] [--scheduler ADDRESS] [--workers N]``: parameter grids on Dask;
- ``imageform validate [--quick] [-o DIR] [--only NAME ...] [--list]``: the validation report (md, json, html);
- ``imageform figures [-o DIR]``: every figure into ``renders/figures``;
- ``imageform variants``: which Mitsuba variants work here (probed in
  subprocesses) and which one ``auto`` picks;
- ``imageform demo``: what ``make demo`` runs.

A mistyped subcommand or option is refused with the nearest valid one (:func:`imageform.suggest.did_you_mean`).
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import warnings

from ._version import __version__
from .commands import run_command
from .suggest import did_you_mean

__all__ = ["main", "run", "build_parser", "DESCRIPTION", "EPILOG"]

DESCRIPTION = ("imageform simulates how a physical camera forms an image. A scene file (TOML, in mm and degrees) "
               "places objects and lights before a camera -- a pinhole, a thin or thick lens, or a real lens "
               "prescription -- and an optional sensor and image processing; imageform renders it with Mitsuba 3 "
               "through its own film-plane cameras into a linear EXR of the film's illuminance (lux) with a JSON "
               "sidecar of the analytic predictions, a PNG preview beside it, and optionally the sensor's raw DN "
               "and the processed picture. The same analytic model (imageform.optics) predicts blur, depth of "
               "field, illuminance and distortion, and 'imageform validate' checks every prediction against "
               "renders.")
"""The top-level help's paragraph: what the tool does."""

EPILOG = ("'imageform COMMAND --help' gives a command's options. Scene files: docs/scene-format.md; the shipped "
          "scenes are under scenes/ (e.g. 'imageform render scenes/default.toml --spp 16').")
"""The top-level help's last lines."""


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose refusals of a subcommand or an option name the nearest valid one."""

    _CHOICE = re.compile(r"invalid choice: '(?P<given>[^']*)' \(choose from (?P<valid>.*)\)")
    _TYPE = re.compile(r"^argument (?P<option>[^:]+): invalid (?P<type>int|float) value: (?P<value>.*)$")
    _OWN = re.compile(r"^argument (?P<option>[^:]+): (?P=option) = ")
    _KIND = {"int": "an integer", "float": "a number"}

    def error(self, message):
        match = self._CHOICE.search(message)
        if match:
            valid = re.findall(r"'([^']*)'", match["valid"])
            message += did_you_mean(match["given"], valid)
        # a value an option's type refuses: one line naming the option, its value and what it must be
        own = self._OWN.match(message)
        if own:
            self.exit(2, f"imageform: error: {message[len('argument ') + len(own['option']) + 2:]}\n")
        typed = self._TYPE.match(message)
        if typed:
            option = typed["option"].split("/")[-1]
            self.exit(2, f"imageform: error: {option} = {typed['value']} is invalid: must be "
                         f"{self._KIND[typed['type']]}\n")
        super().error(message)

    def refuse_unknown(self, unknown: list[str]) -> None:
        """Refuse arguments this parser does not know, naming the nearest option of each unknown one."""
        options = [o for action in self._actions for o in action.option_strings]
        hints = "".join(did_you_mean(u.split("=")[0], options) for u in unknown if u.startswith("-"))
        self.error(f"unrecognized arguments: {' '.join(unknown)}{hints}")


def _integer(option: str, valid: str):
    """An option's type: an integer written as one (``1e3``, ``nan``, ``abc`` refused in one line naming
    ``option`` and ``valid``, its range; the range itself is checked where the value is used)."""
    def parse(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} = {text!r} is invalid: must be an integer {valid}") from None
    parse.__name__ = "int"
    return parse


SPP = _integer("--spp", "1 to 16777216 (2^24)")
SEED = _integer("--seed", "0 to 2147483647 (2^31-1)")


def _variant(text: str) -> str:
    """``--variant``'s type: a name, never empty (an empty one would be taken as auto)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"--variant = {text!r} is invalid: must be a Mitsuba variant name or "
                                         "'auto' ('imageform variants' lists the working ones)")
    return text


SPP_HELP = ("samples per pixel, 1 to 2^24 (default: the scene file's [render].spp); the film's Monte Carlo noise "
            "falls as 1/sqrt(spp)")


def _add_preview_options(p):
    p.add_argument("--no-preview", action="store_true", help="do not write OUT.png, the tone-mapped 8-bit view "
                                                             "written beside every render")
    p.add_argument("--preview", action="store_true", help="accepted, changes nothing: the preview OUT.png is "
                                                         "written by default (when --isp names OUT.png, that "
                                                         "picture is the preview)")


def _add_isp_options(p):
    p.add_argument("--isp", default=None, help="also write the processed picture (.png, .jpg, .tiff): the sensor's "
                                               "DN through the scene's [isp] (or its defaults); needs a [sensor]")
    p.add_argument("--isp-bits", type=int, default=None, help="bits per channel of the --isp picture: 8 (PNG, "
                                                              "JPEG; the default) or 16 (PNG, TIFF; TIFF's default)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="imageform", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"imageform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("example", help="print a worked example of the notes, computed by the model",
                       description="Print worked example N of the optics notes (1-6: pinhole, thin lens, depth of "
                                   "field, tilted planes, illuminance, photometry), every quantity computed by the "
                                   "analytic model (imageform.optics) beside the value the notes print; where the "
                                   "printed value is wrong, the erratum (docs/errata.md) is named. Renders nothing.")
    p.add_argument("number", choices=[str(n) for n in range(1, 7)] + ["all"], help="1-6 or 'all'")
    p.set_defaults(command="example")

    p = sub.add_parser("variants", help="probe which Mitsuba variants work on this machine",
                       description="Probe every Mitsuba variant imageform may use (CUDA, LLVM, scalar; mono, rgb, "
                                   "spectral), each by rendering a tiny scene in a subprocess, and print which work "
                                   "and which one render.variant = 'auto' picks for each kind (a failing one with "
                                   "its reason: 'no CUDA device', an LLVM too old, ...). Results are cached per "
                                   "mitsuba and drjit version; IMAGEFORM_VARIANT overrides the choice.")
    p.add_argument("--refresh", action="store_true", help="ignore the cached probe results")
    p.set_defaults(command="variants")

    p = sub.add_parser("render", help="render a scene file to EXR, its JSON sidecar and a PNG preview",
                       description="Render SCENE through its physical camera. Writes OUT.exr (float32 film "
                                   "illuminance in lux, or irradiance in W/m^2) and OUT.json (the resolved scene, "
                                   "analytic predictions, OpenCV intrinsics, timing), committed together, and "
                                   "OUT.png, a tone-mapped 8-bit view in the camera's readout orientation (exposure "
                                   "and scale in its text chunk; --no-preview skips it). Every "
                                   "output (EXR, sidecar, preview, --raw, --isp) is checked before rendering, against "
                                   "the others and the files the scene reads: an existing file that imageform did "
                                   "not write is never replaced without --force; a directory, FIFO or input "
                                   "never; a folder must take a file (tried). Predictions that cannot be made for "
                                   "the set-up are listed in the sidecar's predictions.missing.")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", default=None, help="output EXR, must end in .exr (default "
                                                        "renders/<scene-name>.exr); the sidecar is OUT.json")
    p.add_argument("--spp", type=SPP, default=None, help=SPP_HELP)
    p.add_argument("--seed", type=SEED, default=None, help="random seed, 0 to 2^31-1 (overrides the file)")
    p.add_argument("--variant", type=_variant, default=None, help="Mitsuba variant (overrides the file; default auto; "
                                                   "'imageform variants' lists the working ones)")
    p.add_argument("--force", action="store_true", help="replace existing output files that imageform did not write")
    _add_preview_options(p)
    p.set_defaults(command="render")

    p.add_argument("--raw", default=None, help="also write the sensor's DN as a 16-bit file (.tiff or .png; "
                                              "needs a [sensor] table)")
    _add_isp_options(p)

    p = sub.add_parser("simulate", help="render a picture (or RGB-D) through a scene file's camera",
                       description="PICTURE (PNG, JPEG or TIFF of 8 or 16 bits, sRGB-decoded; or EXR, linear) "
                                   "becomes a self-luminous Lambertian plane facing the camera of CAMERA.toml, "
                                   "centred on its axis; with --depth, a mesh at each pixel's depth. Written as "
                                   "by 'imageform render': OUT.exr, OUT.json, the preview OUT.png, --raw, every output "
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
    p.add_argument("--spp", type=SPP, default=None, help=SPP_HELP)
    p.add_argument("--seed", type=SEED, default=None, help="random seed, 0 to 2^31-1 (overrides the file)")
    p.add_argument("--raw", default=None, help="also write the sensor's DN (.tiff or .png; needs a [sensor])")
    _add_isp_options(p)
    _add_preview_options(p)
    p.add_argument("--force", action="store_true", help="replace existing output files that imageform did not write")
    p.set_defaults(command="simulate")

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
    p.add_argument("--spp", type=SPP, default=None, help="samples per pixel of the one render, 1 to 2^24 "
                                                         "(default: the scene file's [render].spp)")
    p.add_argument("--seed", type=SEED, default=None, help="seed of the render and the sensor noise")
    p.add_argument("--force", action="store_true", help="replace files in the folder that imageform did not write "
                                                        "(EMVA1288descriptor.txt, report.json, report.md, and "
                                                        "everything in images/ and figures/)")
    p.set_defaults(command="emva1288")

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
    p.set_defaults(command="sweep")

    p = sub.add_parser("lens", help="a real lens's first-order table and its PSF, MTF and other analysis figures",
                       description="Read a prescription (imageform TOML, a pbrt-v4 .dat lens file or a Zemax .zmx "
                                   "file), optionally resize its "
                                   "stop and focus it, print the first-order table (focal length, focal distances, "
                                   "principal planes, pupils, f-numbers, image distance) and write DIR/"
                                   "first_order.json and .txt and the figures layout (ray fans), spots, distortion "
                                   "and relative_illumination, and the PSF and MTF figures (PNG and PDF).")
    p.add_argument("prescription", help="prescription file (.toml, .dat or .zmx; a shipped lens by its name, e.g. "
                                        "scenes/lenses/dgauss.50mm.dat)")
    p.add_argument("-o", "--output", default=None, help="output folder (default renders/lenses/<name>)")
    p.add_argument("--f-number", type=float, default=None, help="resize the stop to this f-number")
    p.add_argument("--stop-diameter", type=float, default=None, help="stop diameter (mm)")
    p.add_argument("--focus-distance", type=float, default=None,
                   help="object distance in front of the front vertex (mm; default infinity)")
    p.add_argument("--field", type=float, default=None,
                   help="half field angle of the analysis (deg; default: a 36 x 24 mm film's corner)")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder that holds no lens report")
    p.set_defaults(command="lens")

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
    p.add_argument("--spp", type=SPP, default=None, help="samples per pixel of each evaluation, 1 to 2^24 "
                                                         "(default: the scene file's [render].spp)")
    p.add_argument("--seed", type=SEED, default=None, help="seed of every evaluation (default the file's)")
    p.add_argument("-o", "--output", default=None, help="also render the scene at the found value to OUT.exr "
                                                        "(with its sidecar and preview OUT.png)")
    p.add_argument("--force", action="store_true", help="replace -o files that imageform did not write")
    p.add_argument("--max-time", type=float, default=3600.0, help="seconds the search may be estimated to take "
                                                                  "(default 3600); a longer one is refused")
    p.set_defaults(command="focus")

    p = sub.add_parser("preview", help="write the tone-mapped PNG view of an existing EXR",
                       description="Write EXR's tone-mapped 8-bit PNG view, as every render writes beside its "
                                   "EXR: the film quantity (Y, or R, G, B) scaled so that its 99.5th percentile "
                                   "is white, sRGB-encoded, in the file's readout orientation; the scale is in "
                                   "the PNG's text chunk. For looking at, never for measuring.")
    p.add_argument("file", help="EXR file")
    p.add_argument("-o", "--output", default=None, help="output PNG (default: beside the EXR, FILE.png)")
    p.add_argument("--exposure", type=float, default=0.0, help="stops brighter (+) or darker (-) than the 99.5th "
                                                               "percentile's white (default 0)")
    p.add_argument("--channel", default=None, help="show this channel (or group: DN for DN.R, DN.G, DN.B) "
                                                   "instead of the film quantity")
    p.set_defaults(command="preview")

    p = sub.add_parser("show", help="print the header, units and statistics of an EXR",
                       description="Print an EXR's size, channels, units, imageform header attributes (camera, "
                                   "variant, spp, seed) and per-channel statistics (min, mean, max over the finite "
                                   "pixels; NaN, +inf and -inf counted). A truncated or damaged file is refused.")
    p.add_argument("file", help="EXR file")
    p.set_defaults(command="show")

    p = sub.add_parser("validate", help="render every validation experiment and write the report",
                       description="Render every validation experiment through the physical cameras, measure the "
                                   "films and compare each measurement with the analytic model and the value the "
                                   "notes print: each claim passes, fails, or is an erratum or an approximation "
                                   "(docs/errata.md). Writes DIR/report.md, DIR/report.json, DIR/report.html (the "
                                   "page: sortable claims, figures inline, errata with their derivations), "
                                   "DIR/figure_data.json and DIR/figures. Exit status 1 when a claim failed. The "
                                   "full run takes hours on 2 cores; --quick runs the fast tier.")
    p.add_argument("--quick", action="store_true", help="the fast tier (about 5 minutes on an idle 2-core machine)")
    p.add_argument("-o", "--output", default="renders/validation", help="report folder (default renders/validation)")
    p.add_argument("--only", nargs="*", metavar="EXPERIMENT", help="run only these experiments, by name "
                                                                   "('imageform validate --list' lists them)")
    p.add_argument("--list", action="store_true", help="list the experiments, their tier and the claims each "
                                                       "reports, and exit (renders nothing)")
    p.set_defaults(command="validate")

    p = sub.add_parser("figures", help="redraw every figure into renders/figures",
                       description="Draw the notes' ray diagrams from the model and the validation's measured "
                                   "figures from its series (DATA, written by 'imageform validate'; when missing, "
                                   "the quick validation runs first) into DIR, as PNG and PDF.")
    p.add_argument("-o", "--output", default="renders/figures", help="figure folder (default renders/figures)")
    p.add_argument("--data", default=None,
                   help="measured series written by imageform validate (default "
                        "renders/validation/figure_data.json, made by the quick validation when missing; a file "
                        "given here must exist)")
    p.set_defaults(command="figures")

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
    p.add_argument("--spp", type=SPP, default=None, help="samples per pixel, 1 to 2^24 (default: the scene "
                                                         "file's [render].spp)")
    p.add_argument("--seed", type=SEED, default=None, help="seed of the render and the sensor noise")
    p.add_argument("--force", action="store_true", help="replace ccm.json, report.json, chart.png that imageform "
                                                        "did not write")
    p.set_defaults(command="colorchecker")

    p = sub.add_parser("demo", help="what 'make demo' runs",
                       description="Render the shipped scenes/default.toml into renders/ and print the measured "
                                   "blur, magnification and illuminance beside the analytic predictions; then "
                                   "render the shipped colour camera (scenes/colour_camera.toml) through its "
                                   "sensor and image processing and print the path of its picture, the thing to "
                                   "look at first.")
    p.add_argument("--spp", type=SPP, default=None, help="samples per pixel, 1 to 2^24 (default: the scene's)")
    p.set_defaults(command="demo")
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
    status = main()
    if status == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    raise SystemExit(status)


def main(argv: list[str] | None = None) -> int:
    global _INTERRUPTED
    _INTERRUPTED = False
    # Ctrl-C anywhere ends with one line and status 130, also where native code (a Mitsuba kernel, a
    # callback) turns the KeyboardInterrupt into another exception: the flag says it was the user
    signal.signal(signal.SIGINT, _on_sigint)
    warnings.showwarning = lambda message, category, *rest, **kw: print(f"imageform: warning: {message}",
                                                                          file=sys.stderr)
    try:
        parser = build_parser()
        args, unknown = parser.parse_known_args(argv)
        if unknown:
            command = getattr(args, "command", None)
            subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            (subparsers.choices.get(command, parser) if command else parser).refuse_unknown(unknown)
        if not getattr(args, "command", None):
            parser.print_help()
            return 2
        return run_command(args.command, args)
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
