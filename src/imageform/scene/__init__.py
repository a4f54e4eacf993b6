"""
imageform.scene: scene files, builders, predictions and rendering
=================================================================

- :mod:`~imageform.scene.schema`: TOML / dict -> validated :class:`Scene` (SI), the ``[render]`` table and the loader;
- :mod:`~imageform.scene.camera_table`: the ``[camera]`` tables (shared with :mod:`imageform.mitsuba`);
- :mod:`~imageform.scene.objects`: the ``[[objects]]``, their patterns, and the ``[[lights]]``;
- :mod:`~imageform.scene.errors`: :class:`~imageform.scene.errors.SceneError`, the one-line refusal of a scene;
- :mod:`~imageform.scene.files`: the input files a raw scene names, made absolute;
- :mod:`~imageform.scene.mesh`: mesh files (PLY, OBJ, STL) in a scene, and in-memory triangle meshes;
- :mod:`~imageform.scene.mitsuba_file`: Mitsuba 3 scene files in a scene (the ``[mitsuba]`` table);
- :mod:`~imageform.scene.builders`: objects and lights -> Mitsuba dict entries;
- :mod:`~imageform.scene.predict`: what :mod:`imageform.optics` predicts for it;
- :mod:`~imageform.scene.render`: rendering in bounded-memory passes -> :class:`~imageform.image.Image`
  (:mod:`~imageform.scene.lighttrace`: bit-identical light tracing);
- :mod:`~imageform.scene.output`: ``imageform render``'s EXR and JSON sidecar;
- :mod:`~imageform.scene.gradient`: derivatives of a render with respect to scene-file keys;
- autofocus, inverse fits and pictures through the camera render scenes: they are :mod:`imageform.procedures`.
"""

from .schema import Scene, SceneError, load_scene

__all__ = ["Scene", "SceneError", "load_scene"]
