"""
The files a scene names
=======================

One rule places every input file a scene or camera table names (lens prescriptions, pattern pictures,
meshes, ``[mitsuba]`` files, a colour sensor's CSV, a ccm json): a relative path is relative to the folder
of the file that names it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["input_path"]


def input_path(value, base_folder) -> Path:
    """The file a scene names, as the loader reads it: a relative path is relative to the scene file's folder
    ``base_folder`` (``None`` for a dict scene: the working folder), an absolute one stays as it is.

    The one rule for every file of a scene (prescriptions, pattern pictures, meshes, a colour sensor's CSV);
    :attr:`Scene.folder` is the ``base_folder`` of a loaded scene.

    Examples
    --------
    >>> str(input_path("lenses/a.dat", Path("/data/scenes")))
    '/data/scenes/lenses/a.dat'
    >>> str(input_path("/abs/a.dat", Path("/data/scenes"))), str(input_path("a.dat", None))
    ('/abs/a.dat', 'a.dat')
    """
    path = Path(value)
    return path if path.is_absolute() or base_folder is None else Path(base_folder) / path

