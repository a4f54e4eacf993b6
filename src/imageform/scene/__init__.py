"""
imageform.scene: scene files, builders, predictions and rendering
=================================================================

- :mod:`~imageform.scene.schema`: TOML / dict -> validated :class:`Scene` (SI);
- :mod:`~imageform.scene.mesh`: mesh files (PLY, OBJ, STL) in a scene, and in-memory triangle meshes;
- :mod:`~imageform.scene.mitsuba_file`: Mitsuba 3 scene files in a scene (the ``[mitsuba]`` table);
- :mod:`~imageform.scene.builders`: objects and lights -> Mitsuba dict entries;
- :mod:`~imageform.scene.predict`: what :mod:`imageform.optics` predicts for it;
- :mod:`~imageform.scene.render`: rendering in bounded-memory passes -> :class:`~imageform.image.Image`
  (:mod:`~imageform.scene.lighttrace`: bit-identical light tracing);
- :mod:`~imageform.scene.output`: ``imageform render``'s EXR and JSON sidecar;
- :mod:`~imageform.scene.gradient`: derivatives of a render with respect to scene-file keys;
- :mod:`~imageform.scene.focus`, :mod:`~imageform.scene.inverse`, :mod:`~imageform.scene.simulate`: autofocus,
  inverse rendering, and pictures and RGB-D through the camera.
"""

from .schema import Scene, SceneError, load_scene

__all__ = ["Scene", "SceneError", "load_scene"]
