"""
imageform
=========

A physically based image-formation simulator: every model of the reference
optics notes implemented twice, as an analytic model (:mod:`imageform.optics`,
pure numpy) and as a physical simulation in Mitsuba 3 (film-plane irradiance
sensors in :mod:`imageform.cameras`), compared by a validation suite.

Python API (contract)::

    import imageform as imf
    scene = imf.load_scene("scenes/example6.toml")
    image = imf.render(scene, spp=256, seed=0)
    image.save("renders/x.exr")
    image = imf.read_exr("renders/x.exr")
    grads = imf.gradient(scene, ["camera.image_distance"], spp=16)   # d(pixel)/d(key) images
    best = imf.focus(scene, region=(-1, -1, 1, 1))        # autofocus: best.value (mm), best.sharpness

``import imageform`` is cheap: Mitsuba is imported only when rendering.
"""

from ._version import __version__

# imported on first use (PEP 562): ``imageform render`` and ``--help`` do not pay for the scene schema, the
# camera model and the image module before they need them
_LAZY = {"Image": ".image", "read_exr": ".image", "SceneError": ".scene.schema", "load_scene": ".scene.schema",
         "simulate": ".procedures.simulate"}       # simulate: pictures and RGB-D through the camera


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


def render(scene, spp=None, seed=None, **kwargs):
    """Render a scene: a loaded :class:`~imageform.scene.schema.Scene`, a scene file path or a dict
    (see :func:`imageform.scene.render.render`)."""
    from .scene.render import render as _render  # lazy: the facade (import imageform loads no scene)
    from .scene.schema import Scene, load_scene  # lazy: the facade, as above

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    return _render(scene, spp, seed, **kwargs)


def gradient(scene, parameters, *, spp=None, seed=None, loss=None, boundary=True):
    """Derivatives of a render with respect to scene-file keys: ``{name: Image}`` (forward mode) or, with
    ``loss``, ``(value, {name: float})`` (reverse mode); see :func:`imageform.scene.gradient.gradient`."""
    from .scene.gradient import gradient as _gradient  # lazy: the facade, as above

    return _gradient(scene, parameters, spp=spp, seed=seed, loss=loss, boundary=boundary)


def focus(scene, key="camera.image_distance", **kwargs):
    """Autofocus by gradient: the value of ``key`` that maximises the film's sharpness (a
    :class:`~imageform.procedures.focus.FocusResult`: ``converged`` only where the value was verified to be a
    maximum, else ``reason``); ``max_time`` (seconds, default 3600) refuses a search estimated to take longer;
    see :func:`imageform.procedures.focus.focus`."""
    from .procedures.focus import focus as _focus  # lazy: the facade, as above

    return _focus(scene, key, **kwargs)


def sweep(source, output=None, **kwargs):
    """Run a parameter sweep on Dask; returns a pandas DataFrame (see :func:`imageform.sweeps.sweep`)."""
    from .sweeps import sweep as _sweep  # lazy: the facade, as above

    return _sweep(source, output, **kwargs)


__all__ = ["__version__", "Image", "SceneError", "focus", "gradient", "load_scene", "read_exr", "render", "simulate",
           "sweep"]
