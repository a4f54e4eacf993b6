"""
imageform.scene: scene files, builders, predictions and rendering
=================================================================

- :mod:`~imageform.scene.schema`: TOML / dict -> validated :class:`Scene` (SI);
- :mod:`~imageform.scene.builders`: objects and lights -> Mitsuba dict entries;
- :mod:`~imageform.scene.predict`: what :mod:`imageform.optics` predicts for it;
- :mod:`~imageform.scene.render`: rendering in bounded-memory passes -> :class:`~imageform.image.Image`.
"""

from .schema import Scene, SceneError, load_scene

__all__ = ["Scene", "SceneError", "load_scene"]
