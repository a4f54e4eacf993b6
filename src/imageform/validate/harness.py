"""
Rendering harness for the validation experiments
================================================

Experiments describe scenes with the contract's keys (millimetres, degrees)
and render them in independent batches (seeds ``base``, ``base + 1``, ...),
so that every measurement has a standard error from the batch spread.

Point sources are measured on small film *windows*: the film is shifted so
that its centre lies on the predicted image position (asked of
:mod:`imageform.optics`) and made just larger than the predicted spot, which
gives fine pixels at low cost. They are rendered by light tracing.

Coordinates: the default camera pose looks along +z with up +y, so a point X
right, Y up and Z in front of the camera is the world point ``(-X, Y, Z)``
(contract: right = forward x up).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np

from .. import measure
from ..cameras import register
from ..optics import pinhole
from ..scene.render import render
from ..scene.schema import load_scene
from ..variants import select_variant
from . import bounds

__all__ = ["Settings", "through_focus_apex", "source_image_diameter", "world", "render_batches", "point_source",
           "SpotMeasurement", "measure_spot", "spot_films", "wall_films", "mitsuba_variant"]


@contextlib.contextmanager
def mitsuba_variant(kind: str = "spectral", requested: str = "auto"):
    """Run a block under a chosen Mitsuba variant, with imageform's camera plugins registered for it.

    For experiments that build Mitsuba scenes themselves (a spectral render, say) instead of going
    through :func:`render_batches`. The variant in force before the block is restored after it, also when
    the block raises.

    Parameters
    ----------
    kind : {"mono", "rgb", "spectral"}
        Colour representation the block needs (:func:`imageform.variants.select_variant`).
    requested : str
        ``"auto"`` (the first working JIT variant of ``kind``) or a Mitsuba variant name.

    Yields
    ------
    str
        The variant set for the block.
    """
    import mitsuba as mi

    chosen = select_variant(kind, requested)
    previous = mi.variant()
    mi.set_variant(chosen)
    register()
    try:
        yield chosen
    finally:
        if previous is not None and previous != chosen:
            mi.set_variant(previous)
            register()


def source_image_diameter(radius, object_distance, image_distance):
    """Diameter of a source disk's geometric (chief-ray) image, ``2 |R_I|`` of Notes eq. (3) (any unit)."""
    return 2 * abs(float(pinhole.image_radius(radius, object_distance, image_distance)))


@dataclass(frozen=True)
class Settings:
    """Effort of a validation run: ``quick`` for the fast test tier, full otherwise."""

    quick: bool = True
    batches: int = 4
    spp_scale: int = 1
    seed: int = 1000

    @classmethod
    def make(cls, quick: bool, seed: int = 1000):
        """16 batches (15 degrees of freedom for every SE; k follows in :mod:`.bounds`); the full run has 8x
        the samples. ``seed``: the first batch's seed (a fresh seed set is any other value)."""
        return cls(quick=bool(quick), batches=16, spp_scale=1 if quick else 8, seed=int(seed))


def world(x_right, y_up, z_front):
    """World coordinates (mm) of a point X right, Y up, Z in front of the default camera."""
    return [-float(x_right), float(y_up), float(z_front)]


def point_source(x_right, y_up, z_front, radius, luminance=1e7):
    return {"type": "point", "center": world(x_right, y_up, z_front), "radius": radius, "luminance": luminance}


def render_batches(settings: Settings, scene: dict, spp: int, integrator: str, salt: int = 0):
    """Render ``settings.batches`` seeds of a scene dict; returns ``(films B x H x W, u, v, scene)``."""
    resolved = load_scene(scene)
    films, u, v = [], None, None
    for b in range(settings.batches):
        image = render(resolved, spp=spp * settings.spp_scale, seed=settings.seed + 97 * salt + b,
                           integrator=integrator, progress=False)
        films.append(image.channel("Y").astype(np.float64))
        u, v = image.u, image.v
    return np.stack(films), u, v, resolved


def spot_films(settings: Settings, camera: dict, source: dict, centre_mm, size_mm, pixels=64, spp=64, salt=0):
    """Render one point source on a square film window centred on ``centre_mm`` (upright u, v)."""
    film = dict(camera.get("film", {}))
    film.update({"width": size_mm, "height": size_mm, "pixels": [pixels, pixels],
                 "shift": [float(centre_mm[0]), float(centre_mm[1])]})
    scene = {"render": {"integrator": "ptracer", "max_depth": 2}, "camera": {**camera, "film": film},
             "objects": [source]}
    return render_batches(settings, scene, spp, "ptracer", salt)


def wall_films(settings: Settings, camera: dict, luminance: float, distance: float, size: float, spp=32, salt=0,
               reflectance=None, light=None):
    """Render a uniform Lambertian wall (self-luminous, or a reflector under ``light``)."""
    wall = {"type": "plane", "center": [0, 0, distance], "size": [size, size]}
    if reflectance is None:
        wall["luminance"] = luminance
    else:
        wall["reflectance"] = reflectance
    scene = {"render": {"integrator": "path", "max_depth": 2}, "camera": camera, "objects": [wall]}
    if light is not None:
        scene["lights"] = [light]
    return render_batches(settings, scene, spp, "path", salt)


SpotMeasurement = measure.SpotMeasurement
measure_spot = measure.measure_spot


def through_focus_apex(settings: Settings, camera: dict, source: dict, image_distance: float, offsets, salt: int):
    """Film distance (mm) where an on-axis point source is sharp, from a through-focus series.

    The film is rendered at ``image_distance + offsets`` (two offsets on each side, mm). On each arm the
    blur, the source's own image removed in quadrature, is linear in the film distance,
    ``C = D |s - S_I'| / S_I'``; each arm's line is extended to zero and the two apexes are averaged.
    Returns ``(apex, apex_se, apex_bound)``: the bound moves each diameter by its pixel-sampling error
    (:func:`.bounds.spot_sampling_error`), divided by the arm's slope.
    """
    offsets = sorted(float(o) for o in offsets)
    if len(offsets) != 4 or not offsets[1] < 0 < offsets[2]:
        raise ValueError(f"offsets = {offsets!r} is invalid: must be two negative and two positive film offsets")
    aperture = camera["focal_length"] / camera["f_number"]
    depth = source["center"][2]
    radius = source["radius"]
    diam, diam_se, diam_bound = [], [], []
    for k, delta in enumerate(offsets):
        cam = {**camera, "image_distance": image_distance + delta, "film": {**camera.get("film", {}),
                                                                            "readout": "upright"}}
        cam.pop("focus_distance", None)
        blur = aperture * abs(delta) / image_distance
        films, u, v, _ = spot_films(settings, cam, source, (0, 0), 1.8 * blur + 0.05, 64, 64, salt=salt + k)
        sp = measure_spot(films, u, v)
        diam.append(sp.diameter.value)
        diam_se.append(sp.diameter.stderr)
        diam_bound.append(bounds.spot_sampling_error(sp.pitch, sp.diameter.value))
    a_at = [source_image_diameter(radius, depth, image_distance + o) for o in offsets]
    c = [math.sqrt(max(dm**2 - aa**2, 0.0)) for dm, aa in zip(diam, a_at, strict=True)]
    slope_left = (c[0] - c[1]) / (offsets[1] - offsets[0])
    apex_left = image_distance + offsets[1] + c[1] / slope_left
    slope_right = (c[3] - c[2]) / (offsets[3] - offsets[2])
    apex_right = image_distance + offsets[2] - c[2] / slope_right
    apex = 0.5 * (apex_left + apex_right)
    apex_se = 0.5 * math.hypot(*[diam_se[i] / slope_left for i in (0, 1)],
                               *[diam_se[i] / slope_right for i in (2, 3)])
    apex_bound = 0.5 * (sum(diam_bound[i] for i in (0, 1)) * 2 / abs(slope_left)
                        + sum(diam_bound[i] for i in (2, 3)) * 2 / abs(slope_right))
    return apex, apex_se, apex_bound
