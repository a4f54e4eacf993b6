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

from dataclasses import dataclass

import numpy as np

from .. import measure

__all__ = ["FIGURE_DATA", "Settings", "world", "render_batches", "point_source", "SpotMeasurement", "measure_spot",
           "spot_films", "wall_films"]


FIGURE_DATA: dict = {}
"""Measured series that experiments leave for the report's figures (name -> dict of lists)."""


@dataclass(frozen=True)
class Settings:
    """Effort of a validation run: ``quick`` for the fast test tier, full otherwise."""

    quick: bool = True
    batches: int = 4
    spp_scale: int = 1
    seed: int = 1000

    @classmethod
    def make(cls, quick: bool):
        # 16 batches: the SE estimate has 15 degrees of freedom, so a K = 4 bound is exceeded by chance with
        # p = 1.2e-3 per check (Student t), not the 2.8e-2 that 4 batches would give
        return cls(quick=True, batches=16, spp_scale=1) if quick else cls(quick=False, batches=16, spp_scale=8)


def world(x_right, y_up, z_front):
    """World coordinates (mm) of a point X right, Y up, Z in front of the default camera."""
    return [-float(x_right), float(y_up), float(z_front)]


def point_source(x_right, y_up, z_front, radius, luminance=1e7):
    return {"type": "point", "center": world(x_right, y_up, z_front), "radius": radius, "luminance": luminance}


def render_batches(settings: Settings, scene: dict, spp: int, integrator: str, salt: int = 0):
    """Render ``settings.batches`` seeds of a scene dict; returns ``(films B x H x W, u, v, scene)``."""
    import imageform as imf  # noqa: PLC0415

    resolved = imf.load_scene(scene)
    films, u, v = [], None, None
    for b in range(settings.batches):
        image = imf.render(resolved, spp=spp * settings.spp_scale, seed=settings.seed + 97 * salt + b,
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


@dataclass(frozen=True)
class SpotMeasurement:
    centroid_u: measure.Measurement
    centroid_v: measure.Measurement
    diameter: measure.Measurement       # second-moment (uniform-disk equivalent)
    major: measure.Measurement          # equivalent-ellipse full axes
    minor: measure.Measurement
    flux: measure.Measurement           # sum of pixel values x pixel area (lux mm^2 = 1e-6 lm)
    pitch: float                        # mm


def measure_spot(films, u, v) -> SpotMeasurement:
    cu, cv, dia, major, minor, flux = [], [], [], [], [], []
    pitch = abs(u[1] - u[0])
    for film in films:
        if not film.sum() > 0:
            raise ValueError("a spot window received no light: the predicted position or window is wrong")
        c = measure.centroid(film, u, v)
        cu.append(c[0])
        cv.append(c[1])
        dia.append(measure.second_moment_diameter(film, u, v))
        a, b, _ = measure.spot_ellipse(film, u, v)
        major.append(a)
        minor.append(b)
        flux.append(film.sum() * pitch * abs(v[1] - v[0]))
    return SpotMeasurement(*(measure.combine_batches(x) for x in (cu, cv, dia, major, minor, flux)), pitch=pitch)
