"""
Scene builders: objects and lights as Mitsuba scene-dict entries
================================================================

Every object is a Lambertian surface, self-luminous (constant luminance, an
``area`` emitter on a black BSDF, so nothing reflects off it) or a reflector
(``diffuse`` BSDF) lit by ``[[lights]]``.

Patterns, and how exact they are:

- ``checker`` and ``slanted_edge`` are **exact geometry**: triangle meshes
  (``mi.Mesh`` built in memory) whose edges are the pattern's edges, so edge
  measurements are limited only by the film.
- ``siemens_star``, ``grid``, ``dots`` and ``image`` are **textures** of known
  resolution (:data:`TEXTURE_TEXELS` texels on the longer side, nearest-texel
  lookup; each texel is the pattern's area coverage from 4 x 4 supersampling).
  Edge positions are then exact to half a texel. ``filter = "bilinear"``
  interpolates the texels instead: a continuous texture, which automatic
  differentiation (:mod:`imageform.scene.gradient`) differentiates exactly.

Emissive textures cannot be sampled by Mitsuba's light tracer; scenes with
them are rendered by camera tracing (``integrator = "auto"``).

Lights: ``uniform`` is a constant environment of radiance ``E / pi`` (a surface
facing any half of it receives ``E``); ``directional`` gives ``E`` on a
surface facing it; ``point`` has intensity ``I`` (cd or W/sr).

Frames: a plane's local frame is ``x`` = its width direction (left to right
seen from the side its normal points to), ``y`` = ``up`` made perpendicular to
the normal, ``z`` = the normal. Pattern coordinates have their origin at the
centre.

Spectra (:mod:`imageform.spectra`): in spectral variants of illuminance
scenes a light or self-luminous surface of shape ``S`` (its ``spectrum``, else
``render.white``) is Mitsuba's ``regular`` spectrum ``X S int y_bar / int S
y_bar`` (photometric value ``X`` exactly; shape E stays a constant), and a
spectral reflectance is its own ``regular`` spectrum. In rgb variants each
becomes its linear sRGB colour under the scene's white (Bradford-adapted to
D65; a reflectance's components are clipped to [0, 1], a light's negative
ones to 0); in mono variants a
reflectance is its luminance factor Y and a light its photometric value:
:func:`spectral_shortcuts` states it, once per render. An emissive bitmap
pattern (image, siemens star, grid, dots, any pattern on a mesh) has the white's
shape too: Mitsuba's bitmap texture carries no spectrum, so in spectral variants
of illuminance scenes with ``render.white`` other than E its texels are
multiplied by the white's photometrically scaled spectrum (the texture plugin
:data:`SHAPED_TEXTURE`), exactly as a checker's or slanted edge's levels are.

The ``colorchecker`` object: 24 square patches (:func:`colorchecker_patches`)
in the chart's standard order, 4 rows of 6 from dark skin (top left, seen from
the side the normal points to) to black, on a black ground (reflectance 0,
exact geometry: the ground is the chart less its patches, as quads).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import spectra
from ..variants import channel_kind
from .mesh import mesh_shape, triangle_mesh
from .mitsuba_file import mitsuba_entries
from .schema import LightSpec, ObjectSpec, Scene

__all__ = ["TEXTURE_TEXELS", "object_entries", "light_entries", "scene_entries", "plane_frame", "pattern_value",
           "colorchecker_patches", "PATCH_FILL", "spectral_shortcuts", "Colour",
           "reflectance_curve", "SHAPED_TEXTURE", "shaped_textures"]

TEXTURE_TEXELS = 2048
PATCH_FILL = 0.8
"""A ColorChecker patch's side over the pitch of the 6 x 4 grid (``min(width / 6, height / 4)``): the rest is
the black ground between and around the patches."""
BLACK = {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}}


def plane_frame(normal, up):
    """Orthonormal ``(right, up, normal)`` of a surface seen from its normal side."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    u = np.asarray(up, float)
    u = u - np.dot(u, n) * n
    u /= np.linalg.norm(u)
    right = np.cross(-n, u)
    return right, u, n


def _to_world(mi, center, right, up, normal, scale):
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right * scale[0], up * scale[1], normal * scale[2], center
    return mi.ScalarTransform4f(m)


class Colour:
    """How a scene's spectra become Mitsuba values in the current variant (module docstring)."""

    def __init__(self, kind: str = "mono", white: str = "E", quantity: str = "illuminance"):
        self.kind, self.white, self.quantity = kind, white, quantity

    @property
    def spectral(self) -> bool:
        return self.kind == "spectral" and self.quantity == "illuminance"

    def emission(self, value: float, shape: str | None) -> dict:
        """A radiance, irradiance or intensity ``value`` (photometric) of spectral shape ``shape``."""
        shape = shape or self.white
        if float(value) == 0.0:    # black whatever its shape: a regular spectrum of all zeros cannot be sampled
            return {"type": "uniform", "value": 0.0}
        if self.quantity != "illuminance" or shape == "E" and self.kind == "spectral":
            return {"type": "uniform", "value": float(value)}
        if self.kind == "spectral":
            curve = spectra.illuminant(shape)
            return curve.mitsuba(float(value) * spectra.photometric_scale(curve))
        if self.kind == "rgb" and shape != self.white:
            rgb = spectra.light_rgb(spectra.illuminant(shape), self.white) * float(value)
            return {"type": "rgb", "value": [float(c) for c in np.clip(rgb, 0, None)]}
        return {"type": "uniform", "value": float(value)}

    def emission_texture(self, mi, texture: dict) -> dict:
        """The area emitter's radiance for a bitmap ``texture`` of photometric texel values: in spectral variants
        of illuminance scenes whose white is not E, the texels times the white's spectrum of photometric value 1
        (:data:`SHAPED_TEXTURE`), as :meth:`emission` shapes a uniform value; else the texture itself."""
        if not self.spectral or self.white == "E":
            return texture
        curve = spectra.illuminant(self.white)
        _register_shaped_texture(mi)
        return {"type": SHAPED_TEXTURE, "texture": texture,
                "spectrum": curve.mitsuba(spectra.photometric_scale(curve))}

    def reflectance(self, spec: ObjectSpec) -> dict:
        """A surface's reflectance: its spectrum, its sRGB colour or its luminance factor."""
        if spec.reflectance_spectrum is None:
            return {"type": "uniform", "value": float(spec.reflectance)}
        curve = reflectance_curve(spec.reflectance_spectrum)
        if self.kind == "spectral" and self.quantity == "illuminance":
            return curve.mitsuba()
        if self.kind == "rgb":
            rgb = np.clip(spectra.reflectance_rgb(curve, self.white), 0.0, 1.0)
            return {"type": "rgb", "value": [float(c) for c in rgb]}
        # mono: the luminance factor Y of the curve under the scene's white, from the curve itself (the chart's
        # patches carry no scalar reflectance of their own)
        return {"type": "uniform", "value": spectra.luminance_factor(curve, self.white)}


SHAPED_TEXTURE = "imageform_shaped_texture"
"""The Mitsuba texture plugin ``texture x spectrum`` (a scalar texture, e.g. a bitmap, times a spectrum) that
gives an emissive bitmap pattern the white's spectral shape (registered per variant on first use)."""

_SHAPED_REGISTERED: set = set()


def _register_shaped_texture(mi) -> None:
    """Register :data:`SHAPED_TEXTURE` for the current variant (once): ``eval`` = the scalar texture's
    ``eval_1`` times the spectrum's ``eval``; wavelengths are sampled from the spectrum (``sample_spectrum``,
    weight times the texel), so a light tracer sees the same emission."""
    variant = mi.variant()
    if variant in _SHAPED_REGISTERED:
        return

    class ShapedTexture(mi.Texture):
        def __init__(self, props):
            mi.Texture.__init__(self, props)
            self.texture = props["texture"]
            self.spectrum = props["spectrum"]

        def eval(self, si, active=True):
            return self.texture.eval_1(si, active) * self.spectrum.eval(si, active)

        def sample_spectrum(self, si, sample, active=True):
            wavelengths, weight = self.spectrum.sample_spectrum(si, sample, active)
            return wavelengths, weight * self.texture.eval_1(si, active)

        def pdf_spectrum(self, si, active=True):
            return self.spectrum.pdf_spectrum(si, active)

        def mean(self):
            return self.texture.mean() * self.spectrum.mean()

        def is_spatially_varying(self):
            return True

        def traverse(self, callback):
            pass

        def to_string(self):
            return f"ShapedTexture[texture={self.texture}, spectrum={self.spectrum}]"

    mi.register_texture(SHAPED_TEXTURE, lambda props: ShapedTexture(props))
    _SHAPED_REGISTERED.add(variant)


def shaped_textures(scene: Scene) -> list[int]:
    """The objects whose emission is a :data:`SHAPED_TEXTURE` in spectral variants: emissive bitmap patterns
    (anything but a checker or slanted edge on a plane) of illuminance scenes whose ``render.white`` is not E.
    Mitsuba's light tracer (``ptracer``) renders them black through imageform's cameras: the renderer refuses
    that pair."""
    if scene.render.white == "E" or scene.render.quantity != "illuminance":
        return []
    return [i for i, o in enumerate(scene.objects) if o.pattern is not None and o.emissive
            and (o.type == "mesh" or o.pattern["type"] not in ("checker", "slanted_edge"))]


def reflectance_curve(descriptor: dict):
    """The :class:`~imageform.spectra.Spectrum` of an ``ObjectSpec.reflectance_spectrum``."""
    if "colorchecker" in descriptor:
        return spectra.colorchecker_patch(descriptor["colorchecker"])
    return spectra.tabulated(descriptor["spectrum"], "reflectance.spectrum", maximum=1.0)


def _surface(spec: ObjectSpec, value=None, colour: Colour | None = None):
    """bsdf and emitter entries for a uniform surface (value overrides the spec's)."""
    colour = colour or Colour()
    if spec.luminance is not None or (spec.pattern is not None and spec.emissive):
        radiance = spec.luminance if value is None else value
        shape = spec.luminance_spectrum if value is None else None
        return {"bsdf": BLACK, "emitter": {"type": "area", "radiance": colour.emission(radiance, shape)}}
    if value is None:
        return {"bsdf": {"type": "diffuse", "reflectance": colour.reflectance(spec)}}
    return {"bsdf": {"type": "diffuse", "reflectance": {"type": "uniform", "value": float(value)}}}


# ---------------------------------------------------------------------------------------------- patterns
def pattern_value(pattern: dict, x, y, half_width, half_height):
    """Pattern value at plane coordinates ``(x, y)`` (m, origin at the centre)."""
    low, high = pattern["low"], pattern["high"]
    kind = pattern["type"]
    if kind == "checker":
        p = pattern["period"]
        parity = (np.floor(x / p) + np.floor(y / p)) % 2 == 0
        return np.where(parity, high, low)
    if kind == "slanted_edge":
        a = pattern["angle"]
        return np.where(x * math.cos(a) - y * math.sin(a) >= 0, high, low)
    if kind == "siemens_star":
        theta = np.arctan2(y, x)
        return np.where(np.floor(theta / (2 * np.pi) * 2 * pattern["spokes"]) % 2 == 0, high, low)
    if kind == "grid":
        p, w = pattern["period"], pattern["line_width"]
        on = (np.abs(((x + p / 2) % p) - p / 2) < w / 2) | (np.abs(((y + p / 2) % p) - p / 2) < w / 2)
        return np.where(on, high, low)
    if kind == "dots":
        p, r = pattern["period"], pattern["dot_radius"]
        dx = ((x + p / 2) % p) - p / 2
        dy = ((y + p / 2) % p) - p / 2
        return np.where(dx * dx + dy * dy < r * r, high, low)
    raise ValueError(f"pattern type {kind!r} has no analytic value")


def _texture_array(pattern, width, height):
    """Texture (rows top to bottom) of the pattern over a width x height plane, 4x4 supersampled."""
    if pattern["type"] == "image":
        import matplotlib.image

        path = Path(pattern["path"])
        if not path.is_file():
            raise ValueError(f"pattern.path = {str(path)!r} is not a file")
        img = np.asarray(matplotlib.image.imread(path), float)
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        img = img / (img.max() if img.max() > 0 else 1.0)
        return pattern["low"] + (pattern["high"] - pattern["low"]) * img
    if width >= height:
        nx, ny = TEXTURE_TEXELS, max(1, round(TEXTURE_TEXELS * height / width))
    else:
        nx, ny = max(1, round(TEXTURE_TEXELS * width / height)), TEXTURE_TEXELS
    if pattern["type"] == "siemens_star":
        return _star_texture(pattern, width, height, nx, ny)
    sub = (np.arange(4) + 0.5) / 4
    xs = ((np.arange(nx)[:, None] + sub[None, :]).ravel() / nx - 0.5) * width
    ys = (0.5 - (np.arange(ny)[:, None] + sub[None, :]).ravel() / ny) * height
    values = pattern_value(pattern, xs[None, :], ys[:, None], width / 2, height / 2)
    return values.reshape(ny, 4, nx, 4).mean(axis=(1, 3))


def _star_sector(pattern, x, y):
    return np.floor(np.arctan2(y, x) / (2 * np.pi) * 2 * pattern["spokes"])


def _star_texture(pattern, width, height, nx, ny):
    """The Siemens star's 4x4-supersampled texture, as :func:`_texture_array` computes every other pattern, with
    the 16 subsamples taken only in the texels a spoke edge crosses: a texel whose four corners lie in one sector
    lies wholly in it (a sector is a convex wedge of angle pi/spokes, and a texel that holds the centre has its
    corners in different sectors), so each of its subsamples has that sector's value (about 40x faster at 2048^2
    texels; the same values, ``tests/scene/test_textures.py``)."""
    low, high = pattern["low"], pattern["high"]
    xc = (np.arange(nx + 1) / nx - 0.5) * width
    yc = (0.5 - np.arange(ny + 1) / ny) * height
    corner = _star_sector(pattern, xc[None, :], yc[:, None])
    first = corner[:-1, :-1]
    uniform = (first == corner[:-1, 1:]) & (first == corner[1:, :-1]) & (first == corner[1:, 1:])
    values = np.where(first % 2 == 0, high, low).astype(float)
    rows, cols = np.nonzero(~uniform)
    sub = (np.arange(4) + 0.5) / 4
    xs = ((cols[:, None] + sub[None, :]) / nx - 0.5) * width          # (n, 4)
    ys = (0.5 - (rows[:, None] + sub[None, :]) / ny) * height
    inside = _star_sector(pattern, xs[:, None, :], ys[:, :, None]) % 2 == 0   # (n, 4 rows, 4 columns)
    values[rows, cols] = np.where(inside, high, low).mean(axis=(1, 2))
    return values


def _quads_mesh(quads, to_world_points):
    """Vertices and faces of planar quads given as (x0, x1, y0, y1) in plane coordinates."""
    vertices, faces = [], []
    for x0, x1, y0, y1 in quads:
        base = len(vertices)
        vertices += [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return to_world_points(np.array(vertices, float)), np.array(faces, int)


def _polygon_mesh(polygon, to_world_points):
    vertices = to_world_points(np.array(polygon, float))
    faces = [(0, i, i + 1) for i in range(1, len(polygon) - 1)]
    return vertices, np.array(faces, int)


def _clip_rectangle(half_w, half_h, a, keep_positive):
    """The rectangle clipped by the half-plane x cos(a) - y sin(a) >= 0 (or < 0)."""
    corners = [(-half_w, -half_h), (half_w, -half_h), (half_w, half_h), (-half_w, half_h)]
    sign = 1.0 if keep_positive else -1.0

    def side(p):
        return sign * (p[0] * math.cos(a) - p[1] * math.sin(a))

    out = []
    for i in range(4):
        p, q = corners[i], corners[(i + 1) % 4]
        sp, sq = side(p), side(q)
        if sp >= 0:
            out.append(p)
        if (sp >= 0) != (sq >= 0):
            t = sp / (sp - sq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def colorchecker_patches(spec: ObjectSpec) -> list[dict]:
    """The 24 patches of a ``colorchecker`` object in the standard order: ``name``, ``row``, ``column``,
    ``center`` (m, world), ``xy`` (m, the chart's plane coordinates: x right, y up, origin at its centre) and
    ``side`` (m)."""
    right, up, _ = plane_frame(spec.normal, spec.up)
    pitch = min(spec.size[0] / 6, spec.size[1] / 4)
    out = []
    for index, name in enumerate(spectra.patch_names()):
        row, column = divmod(index, 6)
        x, y = (column - 2.5) * pitch, (1.5 - row) * pitch
        out.append({"name": name, "row": row, "column": column, "xy": (x, y), "side": PATCH_FILL * pitch,
                    "center": tuple(float(c) for c in np.asarray(spec.center) + x * right + y * up)})
    return out


def _colorchecker_entries(mi, key, spec: ObjectSpec, colour: Colour):
    right, up, normal = plane_frame(spec.normal, spec.up)
    center = np.asarray(spec.center)
    patches = colorchecker_patches(spec)
    half = patches[0]["side"] / 2
    entries = {}
    for k, patch in enumerate(patches):
        x, y = patch["xy"]
        surface = replace(spec, type="plane", reflectance=0.0, reflectance_spectrum={"colorchecker": patch["name"]})
        entries[f"{key}_patch{k:02d}"] = {
            "type": "rectangle", "to_world": _to_world(mi, center + x * right + y * up, right, up, normal,
                                                       (half, half, 1)),
            "bsdf": {"type": "diffuse", "reflectance": colour.reflectance(surface)}}
    # the ground: the chart's rectangle cut along every patch edge, less the patch cells (exact geometry)
    xs = sorted({-spec.size[0] / 2, spec.size[0] / 2} | {p["xy"][0] + s * half for p in patches for s in (-1, 1)})
    ys = sorted({-spec.size[1] / 2, spec.size[1] / 2} | {p["xy"][1] + s * half for p in patches for s in (-1, 1)})
    cells = {(round(p["xy"][0] - half, 12), round(p["xy"][1] - half, 12)) for p in patches}
    quads = [(x0, x1, y0, y1) for x0, x1 in zip(xs[:-1], xs[1:], strict=True) for y0, y1 in zip(ys[:-1], ys[1:],
                                                                                                strict=True)
             if x1 > x0 and y1 > y0 and (round(x0, 12), round(y0, 12)) not in cells]

    def to_world_points(xy):
        return center + xy[:, :1] * right + xy[:, 1:2] * up

    v, f = _quads_mesh(quads, to_world_points)
    entries[f"{key}_ground"] = triangle_mesh(mi, f"{key}_ground", v, f, {"bsdf": BLACK})
    return entries


def _plane_entries(mi, key, spec: ObjectSpec, colour: Colour | None = None):
    right, up, normal = plane_frame(spec.normal, spec.up)
    center = np.asarray(spec.center)
    half_w, half_h = spec.size[0] / 2, spec.size[1] / 2

    def to_world_points(xy):
        return center + xy[:, :1] * right + xy[:, 1:2] * up

    pattern = spec.pattern
    if pattern is None:
        return {key: {"type": "rectangle", "to_world": _to_world(mi, center, right, up, normal, (half_w, half_h, 1)),
                      **_surface(spec, colour=colour)}}
    if pattern["type"] == "checker":
        p = pattern["period"]
        squares = {True: [], False: []}
        for i in range(math.floor(-half_w / p), math.ceil(half_w / p)):
            for j in range(math.floor(-half_h / p), math.ceil(half_h / p)):
                x0, x1 = max(i * p, -half_w), min((i + 1) * p, half_w)
                y0, y1 = max(j * p, -half_h), min((j + 1) * p, half_h)
                if x1 > x0 and y1 > y0:
                    squares[(i + j) % 2 == 0].append((x0, x1, y0, y1))
        entries = {}
        for parity, quads in squares.items():
            if quads:
                value = pattern["high"] if parity else pattern["low"]
                v, f = _quads_mesh(quads, to_world_points)
                name = f"{key}_{'high' if parity else 'low'}"
                entries[name] = triangle_mesh(mi, name, v, f, _surface(spec, value, colour))
        return entries
    if pattern["type"] == "slanted_edge":
        entries = {}
        for positive, value, tag in ((True, pattern["high"], "high"), (False, pattern["low"], "low")):
            polygon = _clip_rectangle(half_w, half_h, pattern["angle"], positive)
            if len(polygon) >= 3:
                v, f = _polygon_mesh(polygon, to_world_points)
                entries[f"{key}_{tag}"] = triangle_mesh(mi, f"{key}_{tag}", v, f, _surface(spec, value, colour))
        return entries
    texels = _texture_array(pattern, spec.size[0], spec.size[1]).astype(np.float32)
    # Mitsuba's rectangle maps uv (0,0) to local (-1,-1); bitmap row 0 is v = 0, so flip rows (ours are top first)
    bitmap = mi.Bitmap(np.ascontiguousarray(texels[::-1, :, None]))
    texture = {"type": "bitmap", "bitmap": bitmap, "filter_type": pattern.get("filter", "nearest"), "raw": True,
               "wrap_mode": "clamp"}
    if spec.emissive:
        surface = {"bsdf": BLACK, "emitter": {"type": "area", "radiance": (colour or Colour()).emission_texture(
            mi, texture)}}
    else:
        surface = {"bsdf": {"type": "diffuse", "reflectance": texture}}
    return {key: {"type": "rectangle", "to_world": _to_world(mi, center, right, up, normal, (half_w, half_h, 1)),
                  **surface}}


def object_entries(mi, key: str, spec: ObjectSpec, camera_position, colour: Colour | None = None) -> dict:
    """Mitsuba scene-dict entries for one object (``colour``: how its spectra are rendered; default grey)."""
    own_entries = getattr(spec, "mitsuba_entries", None)   # objects that build their own (imageform.simulate)
    if own_entries is not None:
        return own_entries(mi, key)
    colour = colour or Colour()
    if spec.pattern is not None and spec.type not in ("plane", "mesh"):
        raise ValueError(f"{key}: patterns are supported on planes and meshes only (got type {spec.type!r})")
    if spec.type == "colorchecker":
        return _colorchecker_entries(mi, key, spec, colour)
    if spec.type == "plane":
        return _plane_entries(mi, key, spec, colour)
    if spec.type == "mesh":
        return {key: _mesh_entry(mi, spec, colour)}
    center = np.asarray(spec.center)
    if spec.type == "disk":
        right, up, normal = plane_frame(spec.normal, _any_up(spec.normal))
        return {key: {"type": "disk", "to_world": _to_world(mi, center, right, up, normal, (spec.radius,) * 3),
                      **_surface(spec, colour=colour)}}
    if spec.type == "point":
        toward = np.asarray(camera_position) - center
        right, up, normal = plane_frame(toward, _any_up(toward))
        return {key: {"type": "disk", "to_world": _to_world(mi, center, right, up, normal, (spec.radius,) * 3),
                      **_surface(spec, colour=colour)}}
    if spec.type == "sphere":
        return {key: {"type": "sphere", "center": [float(c) for c in center], "radius": float(spec.radius),
                      **_surface(spec, colour=colour)}}
    if spec.type == "box":
        right, up, normal = plane_frame(spec.normal, spec.up)
        half = [s / 2 for s in spec.size]
        return {key: {"type": "cube", "to_world": _to_world(mi, center, right, up, normal, half),
                      **_surface(spec, colour=colour)}}
    raise ValueError(f"object type {spec.type!r} is unknown")


def _mesh_entry(mi, spec: ObjectSpec, colour: Colour | None = None):
    """A mesh file (:mod:`imageform.scene.mesh`) with its surface; an image pattern is looked up at the mesh's
    texture coordinates in the files' convention: (0, 0) the picture's bottom left, v up. Mitsuba's obj loader
    turns v over itself (bitmap row 0, the picture's top, at the file's v = 1); its ply loader keeps the file's
    v, so the rows are turned over here."""
    if spec.pattern is None:
        surface = _surface(spec, colour=colour)
    else:
        texels = _texture_array(spec.pattern, 1.0, 1.0).astype(np.float32)
        if spec.mesh.format == "ply":
            texels = texels[::-1]
        texture = {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(texels[:, :, None])),
                   "filter_type": spec.pattern.get("filter", "nearest"), "raw": True, "wrap_mode": "clamp"}
        surface = ({"bsdf": BLACK, "emitter": {"type": "area", "radiance": (colour or Colour()).emission_texture(
            mi, texture)}} if spec.emissive else {"bsdf": {"type": "diffuse", "reflectance": texture}})
    return mesh_shape(mi, spec.mesh, spec.center, surface)


def _any_up(normal):
    n = np.asarray(normal, float)
    return (0.0, 1.0, 0.0) if abs(n[1]) < 0.9 * np.linalg.norm(n) else (1.0, 0.0, 0.0)


def light_entries(mi, key: str, spec: LightSpec, colour: Colour | None = None) -> dict:
    """Mitsuba emitter entry for one light (``colour``: how its spectrum is rendered; default grey)."""
    colour = colour or Colour()
    shape = getattr(spec, "spectrum", None)
    if spec.type == "uniform":
        return {key: {"type": "constant", "radiance": colour.emission(spec.illuminance / math.pi, shape)}}
    if spec.type == "directional":
        return {key: {"type": "directional", "direction": list(spec.direction),
                      "irradiance": colour.emission(spec.illuminance, shape)}}
    if spec.type == "point":
        return {key: {"type": "point", "position": list(spec.position),
                      "intensity": colour.emission(spec.intensity, shape)}}
    raise ValueError(f"light type {spec.type!r} is unknown")


def spectral_shortcuts(scene: Scene, kind: str) -> str | None:
    """The one warning of a render whose spectral inputs a mono or rgb variant approximates (None: exact)."""
    spectral_objects = [i for i, o in enumerate(scene.objects) if o.type == "colorchecker"
                        or o.reflectance_spectrum is not None or o.luminance_spectrum is not None]
    shaped_lights = [i for i, light in enumerate(scene.lights) if getattr(light, "spectrum", "E") != scene.render.white]
    if kind == "spectral" or not (spectral_objects or shaped_lights):
        return None
    what = ", ".join([f"objects[{i}]" for i in spectral_objects] + [f"lights[{i}]" for i in shaped_lights])
    if kind == "rgb":
        return (f"{what}: spectral inputs in an rgb variant are rendered as their linear sRGB colours under "
                f"render.white = {scene.render.white!r} (Bradford-adapted to D65; reflectances clipped to [0, 1], "
                "lights' negative components to 0); a product of colours is not a product of spectra: use a "
                "spectral variant for exact colour")
    return (f"{what}: spectral inputs in a mono variant are rendered as their luminance factors Y under "
            f"render.white = {scene.render.white!r} (lights by their photometric value): use a spectral variant "
            "for exact colour")


def scene_entries(mi, scene: Scene) -> dict:
    """All objects and lights of a scene as Mitsuba dict entries (no sensor, no integrator)."""
    colour = Colour(channel_kind(mi.variant()), scene.render.white, scene.render.quantity)
    entries = {}
    for i, spec in enumerate(scene.objects):
        entries |= object_entries(mi, f"object_{i}", spec, scene.camera.position, colour)
    for i, spec in enumerate(scene.lights):
        entries |= light_entries(mi, f"light_{i}", spec, colour)
    if scene.mitsuba is not None:              # the [mitsuba] file's shapes and emitters (scene/mitsuba_file.py)

        entries |= mitsuba_entries(mi, scene.mitsuba, mi.variant())
    return entries
