"""
``imageform render`` and ``imageform simulate``: a render and its files
=======================================================================
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..isp.output import IspOutput
from ..isp.picture import picture_bits
from ..outputs import Output
from ..preview import is_imageform_view, preview_path
from ..procedures.simulate import simulate_scene, simulate_variant
from ..scene import load_scene
from ..scene.output import check_output, render_to_files
from ..sensor.rawfile import RAW_SUFFIXES, write_raw


def render(args) -> int:
    scene = load_scene(args.scene)
    output = args.output or f"renders/{scene.name}.exr"
    isp = _isp_plan(args, scene)
    # every output (EXR, sidecar, preview, raw, picture) against each other and the scene's inputs, before any work
    preview = wants_preview(args, output)
    _check_render_outputs(output, args.force, scene_path=args.scene, raw=args.raw, inputs=scene.input_files,
                          preview=preview, isp=args.isp)
    if args.raw:
        _check_raw(args.raw, scene)
    print(f"imageform: rendering {args.scene} -> {output}", file=sys.stderr, flush=True)
    exr, side, image, _ = render_to_files(scene, output, spp=args.spp, seed=args.seed, variant=args.variant,
                                          force=args.force, scene_path=args.scene, process=isp and isp.run,
                                          preview=preview)
    _print_written(args, exr, side, image, isp)
    return 0


def simulate(args) -> int:
    output = args.output or f"renders/{Path(args.picture).stem}.exr"
    inputs = [Path(args.picture), *([Path(args.depth)] if args.depth else [])]
    if args.isp is not None:
        picture_bits(args.isp, args.isp_bits)
    preview = wants_preview(args, output)
    _check_render_outputs(output, args.force, scene_path=args.camera, raw=args.raw, inputs=inputs,
                          preview=preview, isp=args.isp)
    scene, colour = simulate_scene(args.picture, args.camera, distance=args.distance, width=args.width,
                                   luminance=args.luminance, depth=args.depth, depth_scale=args.depth_scale)
    variant = simulate_variant(scene, colour)
    isp = _isp_plan(args, scene)
    if args.raw:
        _check_raw(args.raw, scene)
    print(f"imageform: simulating {args.picture} through {args.camera} -> {output}", file=sys.stderr, flush=True)
    exr, side, image, _ = render_to_files(scene, output, spp=args.spp, seed=args.seed, variant=variant,
                                          force=args.force, scene_path=args.camera, process=isp and isp.run,
                                          preview=preview)
    _print_written(args, exr, side, image, isp)
    return 0


def wants_preview(args, output) -> bool:
    """Whether the render writes its tone-mapped preview ``OUT.png``: always, unless ``--no-preview``, or
    ``--isp`` names ``OUT.png`` itself (the processed picture is then the preview). ``--preview`` is accepted
    and changes nothing."""
    if getattr(args, "no_preview", False):
        return False
    isp = getattr(args, "isp", None)
    return not (isp is not None and Path(isp).resolve() == preview_path(output).resolve())


def _isp_plan(args, scene):
    """Check ``--isp`` and ``--isp-bits`` against the scene before any work (one line): the suffix, the depth,
    a [sensor], the curves an illuminant white balance or an "auto" CCM needs."""
    if args.isp is None:
        if getattr(args, "isp_bits", None) is not None:
            raise ValueError(f"--isp-bits {args.isp_bits} needs --isp (the picture it sets the depth of)")
        return None

    return IspOutput(args.isp, scene, args.isp_bits)


def _print_written(args, exr, side, image, isp=None):
    """Write the --raw and --isp files of a render, and print what ``render``/``simulate`` wrote (the preview
    was written with the pair)."""
    meta = image.metadata
    print(f"{exr}  ({image.data.shape[1]}x{image.data.shape[0]}, {meta['imageform:spp']} spp, "
          f"{meta['imageform:variant']}, {meta['imageform:integrator']}, {image.info['seconds']:.1f} s)")
    print(f"{side}")
    if wants_preview(args, exr):
        print(preview_path(exr))
    if args.raw:
        names = [c for c in image.channels if c.startswith("DN")]
        planes = image.channel(names[0]) if len(names) == 1 else np.stack([image.channel(n) for n in names], -1)
        print(write_raw(args.raw, planes))
    if isp is not None:
        print(isp.write())


def _check_raw(path, scene):
    """Refuse a ``--raw`` the scene cannot give before the render: no [sensor], or a suffix other than
    .png/.tif/.tiff (any DN layout fits either container: grey, or 16-bit RGB). The path itself is checked with
    every other output by :func:`_check_render_outputs`."""


    path = Path(path)
    if scene.sensor is None:
        raise ValueError(f"--raw {str(path)!r} needs a [sensor] table in the scene (the raw file holds its DN)")
    if path.suffix.lower() not in RAW_SUFFIXES:
        raise ValueError(f"--raw {str(path)!r} is invalid: must end in {', '.join(RAW_SUFFIXES)}")


def _check_render_outputs(output, force, *, scene_path=None, raw=None, inputs=(), preview=True, isp=None):
    """The render command's outputs (EXR, sidecar, the preview PNG when asked, --raw, --isp) through the one
    output check (:func:`imageform.scene.output.check_output`)."""


    extra = ()
    if isp is not None:
        extra = (Output(Path(isp), "--isp", is_imageform_view),)
    check_output(output, scene_path, force, preview=preview_path(output) if preview else None, raw=raw,
                 inputs=inputs, extra=extra)
