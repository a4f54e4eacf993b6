"""
Rendering a physical camera
===========================

:func:`render_film` renders a Mitsuba scene (given as dict entries: shapes,
emitters, ...) through a :class:`~imageform.cameras.model.CameraModel` and
returns the film as a numpy array. :func:`render_batches` renders independent
seeds and returns the per-pixel mean and its standard error, the statistics
that every Monte Carlo check in imageform is built on.
"""

from __future__ import annotations

import numpy as np

from . import sensor_dict
from .model import CameraModel

__all__ = ["render_film", "render_batches", "BatchResult"]


def _scene(model, entries, pose, spp, seed, integrator, max_depth, sampler, pixel_format):
    import mitsuba as mi

    position, look_at, up = pose
    scene = {"type": "scene",
             "integrator": {"type": integrator, "max_depth": max_depth} if isinstance(integrator, str) else integrator,
             "sensor": sensor_dict(model, position, look_at, up, spp=spp, seed=seed, sampler=sampler,
                                   pixel_format=pixel_format)}
    for key, value in entries.items():
        if key in scene:
            raise ValueError(f"scene entry {key!r} clashes with a reserved key ({sorted(scene)})")
        scene[key] = value
    return mi.load_dict(scene)


def render_film(model: CameraModel, entries: dict, *, pose=((0, 0, 0), (0, 0, 1), (0, 1, 0)), spp=64, seed=0,
                integrator="path", max_depth=3, sampler="independent", pixel_format="luminance") -> np.ndarray:
    """Render and return the film (float64, H x W for luminance, H x W x 3 for rgb).

    The current Mitsuba variant is used; set it first (``imageform.variants``).
    """
    import mitsuba as mi

    scene = _scene(model, entries, pose, spp, seed, integrator, max_depth, sampler, pixel_format)
    image = np.array(mi.render(scene, seed=seed, spp=spp), dtype=np.float64)
    return image[..., 0] if pixel_format == "luminance" else image


def render_batches(model: CameraModel, entries: dict, *, batches=4, seed=0, **kwargs) -> "BatchResult":
    """Render ``batches`` independent seeds (``seed``, ``seed+1``, ...)."""
    if isinstance(batches, bool) or not isinstance(batches, int) or batches < 2:
        raise ValueError(f"batches = {batches!r} is out of range: must be an integer >= 2 (SE needs two)")
    films = np.stack([render_film(model, entries, seed=seed + i, **kwargs) for i in range(batches)])
    return BatchResult(films)


class BatchResult:
    """Independent renders of one scene: means and standard errors of pixels and regions."""

    def __init__(self, films: np.ndarray):
        self.films = films

    @property
    def batches(self) -> int:
        return self.films.shape[0]

    @property
    def mean(self) -> np.ndarray:
        return self.films.mean(axis=0)

    @property
    def stderr(self) -> np.ndarray:
        return self.films.std(axis=0, ddof=1) / np.sqrt(self.batches)

    def region(self, mask) -> tuple[float, float]:
        """Mean over the pixels in ``mask`` and its SE from the spread of batch means."""
        values = self.films[:, mask].mean(axis=1)
        return float(values.mean()), float(values.std(ddof=1) / np.sqrt(len(values)))
