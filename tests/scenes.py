"""The small scene that the command tests write as a TOML file.

A thin lens (f = 50 mm, f/2.8, the film 50 mm behind it), one plane 20 m wide 5 m in front of it, and a mono
12-bit sensor. :func:`small_scene` returns that table with a test's own keys merged in; :func:`scene_text` and
:func:`write_scene` turn a table into TOML.
"""

import copy

import tomli_w

__all__ = ["SMALL_SCENE", "small_scene", "scene_text", "write_scene"]

SMALL_SCENE = {
    "render": {},
    "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "image_distance": 50, "film": {}},
    "objects": [{"type": "plane", "center": [0, 0, 5000], "size": [20000, 20000]}],
    "sensor": {"exposure_time": 2, "quantum_efficiency": 0.6, "gain": 0.25, "dark_noise": 6.0, "full_well": 10000,
               "bits": 12},
}


def _merge(table: dict, changes: dict | None) -> dict:
    """``table`` with ``changes`` merged in: a key set to ``None`` is removed."""
    for key, value in (changes or {}).items():
        if value is None:
            table.pop(key, None)
        else:
            table[key] = value
    return table


def small_scene(*, render=None, camera=None, film=None, plane=None, lights=None, sensor=None) -> dict:
    """:data:`SMALL_SCENE` (a copy) with each argument's keys merged into its table: ``render``, ``camera``,
    ``camera.film``, the plane (``objects[0]``) and ``sensor``; a key set to ``None`` is removed, and
    ``sensor=False`` leaves the sensor out. ``lights``: the ``[[lights]]`` list."""
    scene = copy.deepcopy(SMALL_SCENE)
    _merge(scene["render"], render)
    _merge(scene["camera"], camera)
    _merge(scene["camera"]["film"], film)
    _merge(scene["objects"][0], plane)
    if lights:
        scene["lights"] = list(lights)
    if sensor is False:
        del scene["sensor"]
    else:
        _merge(scene["sensor"], sensor)
    if not scene["render"]:
        del scene["render"]
    return scene


def scene_text(scene: dict) -> str:
    """A scene table as TOML text."""
    return tomli_w.dumps(scene)


def write_scene(path, scene: dict, extra: str = ""):
    """Write a scene table (and ``extra`` TOML text after it) to ``path``; returns ``path``."""
    path.write_text(scene_text(scene) + extra)
    return path
