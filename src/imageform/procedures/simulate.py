"""
Pictures and RGB-D through the camera (``imageform simulate``)
==============================================================

:func:`simulate` turns a picture into a self-luminous Lambertian plane in front
of a camera of a scene file and renders it through the scene's physical camera,
by the same path as ``imageform render`` (:func:`imageform.scene.render.render`).

- The picture (PNG, JPEG or TIFF, 8 or 16 bit, sRGB-encoded; or EXR, linear)
  is decoded to linear values (:func:`imageform.isp.pipeline.decode_srgb`). A linear value of 1 in a
  channel emits ``luminance`` (cd/m^2 in illuminance scenes, W m^-2 sr^-1 in
  irradiance scenes) in that channel. rgb variants take R, G, B; mono
  variants the Rec. 709 luminance.
- Spectral variants of illuminance scenes (:func:`spectral_picture_texture`):
  each texel is a spectrum whose white, (1, 1, 1), is CIE D65 (the white of
  sRGB) of luminance ``luminance``. A colour texel is Mitsuba's RGB-to-spectrum
  upsampling of its linear Rec. 709 values (the ``bitmap`` texture with
  ``raw = false``: the smooth spectrum ``s(l)`` of Jakob and Hanika's model, a
  reflectance-like curve in [0, 1]) times Mitsuba's D65 (the ``d65`` texture
  around it); values above 1 (EXR) are divided by the picture's largest value
  ``m`` before the upsampling and the spectrum is multiplied by ``m``. A grey
  picture's texel is its value times D65 exactly. Calibration: Mitsuba's D65
  and the upsampled white are evaluated on the 1 nm grid of
  :mod:`imageform.spectra` and scaled so that the white has
  ``int f y_bar / int y_bar = luminance`` (colour-science's ``y_bar``, the
  project's photometry), as a grey picture has in mono variants. Spectral
  variants of irradiance scenes take the Rec. 709 luminance as a constant
  spectrum, as every light there.
- Variant (:func:`simulate_variant`): in a scene whose ``render.variant`` is
  ``"auto"``, a camera whose sensor has ``spectral_sensitivity`` renders every
  picture in a spectral variant (the colour sensor needs wavelengths); else a
  colour picture renders in an rgb variant and a grey one by the scene's own
  choice.
- The plane faces the camera, centred on its optical axis, ``distance`` in
  front of the camera's ``position`` (default: the focus distance), ``width``
  wide (default: the width whose chief-ray image fills the film's width,
  ``film width / |M|`` with ``M = -S_I / S_O``, notes eq. 4), with the
  picture's aspect.
- With a depth map the picture becomes a mesh of one vertex per pixel centre:
  the vertex lies on the line from the camera's ``position`` through that
  pixel's place on the flat plane, at the pixel's depth along the optical axis.
  Every pixel keeps its direction from ``position`` (the framing is kept) and
  its own distance, so defocus follows depth. The mesh spans the pixel
  centres: the outer half pixel of the picture is not part of it.

Bounded memory: the picture is held as float32 once (and by Mitsuba once); its
cost per picture pixel is :data:`PICTURE_BYTES_PER_PIXEL` (flat) or
:data:`MESH_BYTES_PER_PIXEL` (RGB-D mesh), checked before any work against the
memory available, with the render's own film estimate.

References
----------
IEC 61966-2-1:1999, Multimedia systems and equipment - Colour measurement and
management - Part 2-1: Default RGB colour space - sRGB (the decoding function).
ITU-R BT.709-6, the luminance of linear R, G, B (colour-science's matrix).
W. Jakob and J. Hanika, "A Low-Dimensional Function Space for Efficient
Spectral Upsampling", Computer Graphics Forum 38(2), 2019: the RGB-to-spectrum
model of Mitsuba's ``bitmap`` texture (``srgb_model_fetch``/``srgb_model_eval``).
CIE 15:2004, *Colorimetry*: illuminant D65 (Mitsuba's ``d65`` table, 360-830 nm
at 5 nm, linear between).
Reference notes, eq. (4): the chief-ray magnification ``M = -S_I / S_O``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import spectra
from ..isp.pipeline import decode_srgb
from ..optics import pinhole
from ..scene.builders import plane_frame
from ..scene.memory import MEMORY_FRACTION, available_memory
from ..scene.output import render_to_files
from ..scene.render import render
from ..scene.schema import ObjectSpec, Scene, load_scene
from ..spectra import GRID_NM, luminance_from_linear_srgb
from ..units import MAX_RADIANCE, MAX_SCENE_LENGTH, MIN_SCENE_LENGTH, MM
from ..variants import select_variant

__all__ = ["simulate", "simulate_scene", "simulate_variant", "simulate_to_files", "read_picture",
           "read_depth", "PictureSpec", "PICTURE_SUFFIXES", "DEPTH_SUFFIXES", "PICTURE_BYTES_PER_PIXEL",
           "MESH_BYTES_PER_PIXEL", "spectral_picture_texture", "picture_white_scale"]

PICTURE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr")
"""Picture formats: PNG, JPEG, TIFF (8 or 16 bit, sRGB-encoded) and OpenEXR (linear)."""

DEPTH_SUFFIXES = (".exr", ".png")
"""Depth maps: OpenEXR (mm) or a 16-bit PNG (times ``depth_scale`` mm)."""

PICTURE_BYTES_PER_PIXEL = 80
"""Peak bytes per picture pixel of a flat picture: the decoded float32 picture, the texture Mitsuba copies
from it, and the decoding's temporaries (measured: ``benchmarks/results.md``, section simulate)."""

MESH_BYTES_PER_PIXEL = 480
"""Peak bytes per picture pixel of an RGB-D mesh: vertices, texture coordinates, two triangles and their
acceleration structure per pixel, beside the texture (measured: ``benchmarks/results.md``, section simulate)."""



def _suffix(path: Path, name: str, suffixes) -> str:
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise ValueError(f"{name} = {str(path)!r} is invalid: unknown format {suffix or '(no suffix)'!r}; must end "
                         f"in {', '.join(suffixes)}")
    if not path.is_file():
        raise ValueError(f"{name} = {str(path)!r} is invalid: not a file")
    return suffix


def _read_exr_planes(path: Path, name: str) -> dict:
    import OpenEXR

    try:
        with open(path, "rb") as handle:
            if handle.read(4) != b"\x76\x2f\x31\x01":
                raise ValueError("no EXR magic number")
        exr = OpenEXR.File(str(path), separate_channels=True)
        return {key: np.asarray(channel.pixels, dtype=np.float32) for key, channel in exr.channels().items()}
    except Exception as error:  # noqa: BLE001 - any decoder error is the user's file
        raise ValueError(f"{name} = {str(path)!r} is invalid: not an OpenEXR file that can be read "
                         f"({str(error).splitlines()[0] if str(error) else type(error).__name__})") from None


def _read_coded(path: Path, name: str) -> np.ndarray:
    import cv2

    try:
        data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        data = None
    if data is None:
        raise ValueError(f"{name} = {str(path)!r} is invalid: not a {path.suffix[1:].upper()} picture that can be "
                         "read")
    if data.ndim == 3:
        data = data[..., 2::-1] if data.shape[2] >= 3 else data[..., :1]   # OpenCV's BGR(A) -> RGB
    return data


def read_picture(path) -> tuple[np.ndarray, bool]:
    """The linear picture of a file: ``(values, colour)``, values H x W x 3 float32 (rows top first).

    PNG, JPEG and TIFF of 8 or 16 bits are sRGB-decoded
    (:func:`imageform.isp.pipeline.decode_srgb`); an EXR is linear (R, G, B, or Y).
    ``colour`` is False when all three channels are equal. Alpha is ignored.

    Raises
    ------
    ValueError
        One line naming the picture: unknown format, unreadable file, a bit depth other than 8 or 16, an EXR
        without R, G, B or Y, or non-finite or negative EXR values.
    """
    path = Path(path)
    suffix = _suffix(path, "picture", PICTURE_SUFFIXES)
    if suffix == ".exr":
        planes = _read_exr_planes(path, "picture")
        if all(c in planes for c in "RGB"):
            values = np.stack([planes[c] for c in "RGB"], axis=-1)
        elif "Y" in planes:
            values = np.repeat(planes["Y"][..., None], 3, axis=-1)
        else:
            raise ValueError(f"picture = {str(path)!r} is invalid: the EXR has channels {sorted(planes)}; it needs "
                             "R, G and B, or Y")
        bad = ~np.isfinite(values) | (values < 0)
        if bad.any():
            row, col = (int(i[0]) for i in np.nonzero(bad.any(axis=-1)))
            raise ValueError(f"picture = {str(path)!r} is invalid: pixel (row {row}, column {col}) is "
                             f"{values[row, col].tolist()}; values must be finite and >= 0")
    else:
        data = _read_coded(path, "picture")
        if data.dtype not in (np.uint8, np.uint16):
            raise ValueError(f"picture = {str(path)!r} is invalid: {data.dtype} samples; a {suffix[1:].upper()} "
                             "picture must have 8 or 16 bits per sample (an EXR holds linear floats)")
        full = float(np.iinfo(data.dtype).max)
        if data.ndim == 2:
            data = data[..., None]
        encoded = data.astype(np.float32) / np.float32(full)
        values = decode_srgb(encoded)
        if values.shape[2] == 1:
            values = np.repeat(values, 3, axis=-1)
    colour = not (np.array_equal(values[..., 0], values[..., 1]) and np.array_equal(values[..., 1], values[..., 2]))
    return np.ascontiguousarray(values, dtype=np.float32), colour


def read_depth(path, shape, depth_scale=None) -> np.ndarray:
    """Depths (m) along the optical axis of a depth map (EXR in mm, or a 16-bit PNG times ``depth_scale`` mm).

    Raises
    ------
    ValueError
        One line: unknown format, unreadable file, a PNG that is not 16-bit or has no ``depth_scale``, a size
        other than the picture's ``shape`` (H, W), or a depth that is not finite and > 0.
    """
    path = Path(path)
    suffix = _suffix(path, "depth", DEPTH_SUFFIXES)
    if suffix == ".exr":
        if depth_scale is not None:
            raise ValueError(f"depth_scale = {depth_scale!r} is invalid: an EXR depth map is in mm already (the "
                             "scale is for 16-bit PNG depth maps)")
        planes = _read_exr_planes(path, "depth")
        key = next((k for k in ("Z", "Y", "R", "depth", "Z.Z") if k in planes), None)
        if key is None:
            if len(planes) != 1:
                raise ValueError(f"depth = {str(path)!r} is invalid: the EXR has channels {sorted(planes)}; it needs "
                                 "one channel, or Z or Y")
            key = next(iter(planes))
        depth_mm = planes[key].astype(np.float64)
    else:
        data = _read_coded(path, "depth")
        if data.dtype != np.uint16 or data.ndim != 2:
            raise ValueError(f"depth = {str(path)!r} is invalid: a PNG depth map must be one 16-bit channel (got "
                             f"{data.dtype}, {1 if data.ndim == 2 else data.shape[2]} channels)")
        if depth_scale is None:
            raise ValueError(f"depth_scale is missing: the 16-bit PNG depth = {str(path)!r} needs it (mm per count, "
                             "> 0)")
        depth_mm = data.astype(np.float64) * float(depth_scale)
    if depth_mm.shape != tuple(shape):
        raise ValueError(f"depth = {str(path)!r} is invalid: {depth_mm.shape[1]} x {depth_mm.shape[0]} pixels; "
                         f"must match the picture's {shape[1]} x {shape[0]}")
    bad = ~(np.isfinite(depth_mm) & (depth_mm > 0))
    if bad.any():
        row, col = (int(i[0]) for i in np.nonzero(bad))
        raise ValueError(f"depth = {str(path)!r} is invalid: pixel (row {row}, column {col}) has depth "
                         f"{float(depth_mm[row, col])!r} mm; depths must be finite and > 0 ({int(bad.sum())} pixels "
                         "so)")
    return depth_mm * MM


def _positive(value, name, unit):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r} is invalid: must be a number > 0 ({unit})")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} is out of range: must be finite and > 0 ({unit})")
    return float(value)


def _bitmap_texture(mi, texels, raw: bool) -> dict:
    # Mitsuba's bitmap row 0 is v = 0 (the bottom of the picture): rows flipped
    bitmap = mi.Bitmap(np.ascontiguousarray(texels[::-1], dtype=np.float32))
    return {"type": "bitmap", "bitmap": bitmap, "filter_type": "nearest", "raw": raw, "wrap_mode": "clamp"}


def _mitsuba_spectrum_on_grid(mi, texture: dict) -> np.ndarray:
    """A uniform Mitsuba spectrum texture evaluated at the nodes of :data:`~imageform.spectra.GRID_NM`."""
    import drjit as dr

    tex = mi.load_dict(texture)
    if mi.variant().startswith("scalar"):
        si = dr.zeros(mi.SurfaceInteraction3f)
        out = []
        for nm in GRID_NM:
            si.wavelengths = mi.UnpolarizedSpectrum(float(nm))
            out.append(float(tex.eval(si)[0]))
        return np.array(out)
    si = dr.zeros(mi.SurfaceInteraction3f, len(GRID_NM))
    si.wavelengths = mi.UnpolarizedSpectrum(mi.Float(GRID_NM))     # every lane: the whole grid
    return np.asarray(tex.eval(si)[0], dtype=np.float64)


def picture_white_scale(mi, colour: bool) -> float:
    """The ``d65`` scale that gives a picture's white (1, 1, 1) a luminance of 1 (spectral variant set).

    The white is Mitsuba's D65 (``d65``, its table times ``MI_CIE_D65_NORMALIZATION``) times, for a colour
    picture, Mitsuba's upsampled spectrum of (1, 1, 1) (1 within 4e-9); both are evaluated at the 1 nm grid,
    where they are linear between the nodes (D65's 5 nm nodes are grid nodes), so ``int f y_bar`` is exact
    (:func:`~imageform.spectra.integral`). Returns ``int y_bar / int f y_bar``.

    Examples
    --------
    Mitsuba's D65 has a luminance of 0.99891 by colour-science's ``y_bar`` (its own CIE constant is 0.1 % off):

    >>> import mitsuba as mi
    >>> mi.set_variant("scalar_spectral")
    >>> round(picture_white_scale(mi, colour=False), 5), round(picture_white_scale(mi, colour=True), 5)
    (1.00109, 1.00109)
    """
    white = {"type": "d65"}
    if colour:
        white = {"type": "d65", "nested": _bitmap_texture(mi, np.ones((2, 2, 3), np.float32), raw=False)}
    f = _mitsuba_spectrum_on_grid(mi, white)
    return spectra.integral(spectra.y_bar()) / spectra.integral(f, spectra.y_bar())


def spectral_picture_texture(mi, values: np.ndarray, luminance: float) -> dict:
    """The emitter texture of a linear picture (H x W x 3) in a spectral variant (module docstring).

    A grey picture (all channels equal): one channel, ``raw``, times D65. A colour picture: the linear values
    over ``m = max(1, largest value)``, upsampled by Mitsuba (``raw = false``), times D65 and ``m``. The
    ``d65`` scale is ``luminance`` times :func:`picture_white_scale`: a linear (1, 1, 1) has ``luminance``.

    Examples
    --------
    >>> import mitsuba as mi
    >>> mi.set_variant("scalar_spectral")
    >>> texture = spectral_picture_texture(mi, np.full((2, 2, 3), [2.0, 1.0, 0.5], np.float32), 100.0)
    >>> texture["type"], texture["nested"]["raw"], round(texture["scale"], 3)     # 100 x 2 x 1.00109
    ('d65', False, 200.218)
    """
    colour = not (np.array_equal(values[..., 0], values[..., 1]) and np.array_equal(values[..., 1], values[..., 2]))
    if colour:
        # the upsampling model takes values in [0, 1] (a reflectance's range)
        most = max(1.0, float(np.max(values)) if values.size else 1.0)
        nested = _bitmap_texture(mi, values / np.float32(most) if most > 1 else values, raw=False)
    else:
        most = 1.0
        nested = _bitmap_texture(mi, values[..., :1], raw=True)
    scale = float(luminance) * most * picture_white_scale(mi, colour)
    return {"type": "d65", "nested": nested, "scale": scale}


@dataclass(frozen=True)
class PictureSpec(ObjectSpec):
    """The picture plane (or RGB-D mesh) as a scene object: a ``plane`` to predictions and the sidecar, with its
    own Mitsuba entries (:meth:`mitsuba_entries`). Lengths in m."""

    picture: str = ""
    depth: str | None = None
    picture_luminance: float = 100.0

    def attach(self, values, depth, camera_position, quantity="illuminance"):
        """Hold the decoded picture, depths and the scene's ``render.quantity`` (not fields: they stay out of the
        sidecar)."""
        object.__setattr__(self, "_quantity", quantity)
        object.__setattr__(self, "_values", values)
        object.__setattr__(self, "_depth", depth)
        object.__setattr__(self, "_camera_position", np.asarray(camera_position, float))
        return self

    @property
    def values(self) -> np.ndarray:
        """The linear picture, H x W x 3 float32 (rows top first)."""
        return self._values

    @property
    def depths(self) -> np.ndarray | None:
        """Each pixel's depth along the axis (m), H x W; None for a flat picture."""
        return self._depth

    def mitsuba_entries(self, mi, key: str) -> dict:
        """The Mitsuba shape of the picture: a mesh with texture coordinates and an area emitter whose radiance is
        the picture times ``picture_luminance`` (rgb variants: R, G, B; mono: the Rec. 709 luminance; spectral:
        :func:`spectral_picture_texture` in illuminance scenes, the luminance as a constant spectrum in irradiance
        scenes)."""
        values = self._values
        if "spectral" in mi.variant() and getattr(self, "_quantity", "illuminance") == "illuminance":
            texture = spectral_picture_texture(mi, values, self.picture_luminance)
        else:
            if "rgb" in mi.variant():
                texels = values * np.float32(self.picture_luminance)
            else:       # mono, and spectral irradiance scenes (a constant spectrum, as every light there)
                texels = (luminance_from_linear_srgb(values) * self.picture_luminance).astype(np.float32)[..., None]
            texture = _bitmap_texture(mi, texels, raw=True)
            del texels
        right, up, normal = plane_frame(self.normal, self.up)
        centre = np.asarray(self.center, float)
        height_px, width_px = values.shape[:2]
        half_w, half_h = self.size[0] / 2, self.size[1] / 2
        if self._depth is None:
            x = np.array([-half_w, half_w])
            y = np.array([half_h, -half_h])
            u, v = np.array([0.0, 1.0]), np.array([1.0, 0.0])
        else:   # pixel centres
            x = ((np.arange(width_px) + 0.5) / width_px - 0.5) * 2 * half_w
            y = (0.5 - (np.arange(height_px) + 0.5) / height_px) * 2 * half_h
            u, v = (np.arange(width_px) + 0.5) / width_px, 1 - (np.arange(height_px) + 0.5) / height_px
        nx, ny = len(x), len(y)
        points = centre + x[None, :, None] * right + y[:, None, None] * up          # ny x nx x 3, on the plane
        if self._depth is not None:
            origin = self._camera_position
            axis = -normal
            plane_depth = float(np.dot(centre - origin, axis))
            points = origin + (points - origin) * (self._depth / plane_depth)[..., None]
        uv = np.stack(np.broadcast_arrays(u[None, :], v[:, None]), axis=-1)
        index = np.arange(nx * ny, dtype=np.uint32).reshape(ny, nx)
        a, b, c, d = index[:-1, :-1], index[:-1, 1:], index[1:, :-1], index[1:, 1:]   # top-left, top-right, ...
        # (a, c, b): top-left, bottom-left, top-right; its normal right x up... is chosen to face the camera
        faces = np.stack([np.stack([a, c, b], -1), np.stack([b, c, d], -1)], axis=2).reshape(-1, 3)
        p0, p1, p2 = (points.reshape(-1, 3)[faces[0, k]] for k in range(3))
        if np.dot(np.cross(p1 - p0, p2 - p0), normal) < 0:
            faces = faces[:, ::-1]
        props = mi.Properties()
        props["bsdf"] = mi.load_dict({"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}})
        props["emitter"] = mi.load_dict({"type": "area", "radiance": texture})
        mesh = mi.Mesh(key, nx * ny, len(faces), props=props, has_vertex_normals=False, has_vertex_texcoords=True)
        params = mi.traverse(mesh)
        params["vertex_positions"] = np.ascontiguousarray(points.reshape(-1), dtype=np.float32)
        params["faces"] = np.ascontiguousarray(faces.reshape(-1), dtype=np.uint32)
        params["vertex_texcoords"] = np.ascontiguousarray(uv.reshape(-1), dtype=np.float32)
        params.update()
        return {key: mesh}


def _camera_scene(camera) -> Scene:
    if isinstance(camera, Scene):
        return camera
    if isinstance(camera, dict):
        data = dict(camera)
        if not data.get("objects"):
            data["objects"] = [{"type": "point", "center": [0, 0, -1e9], "radius": 1, "luminance": 0}]
            scene = load_scene(data)
            return dataclasses.replace(scene, objects=())
        return load_scene(data)
    path = Path(camera)
    if not path.is_file():
        return load_scene(path)            # the loader's one-line error (missing, a directory, ...)

    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        return load_scene(path)            # its own one-line error
    if data.get("objects"):
        return load_scene(path)
    # a camera file need not hold objects: a placeholder object satisfies the loader and is removed
    text = path.read_text(encoding="utf-8-sig")
    data["objects"] = [{"type": "point", "center": [0, 0, -1e9], "radius": 1, "luminance": 0}]
    table = data.get("camera")
    if isinstance(table, dict) and isinstance(table.get("prescription"), str) and table["prescription"]:
        # relative to the camera file, as the loader resolves it for a file
        if not Path(table["prescription"]).is_absolute():
            table["prescription"] = str(path.resolve().parent / table["prescription"])
    scene = load_scene(data, name=path.stem)
    return dataclasses.replace(scene, objects=(), source=text, input_files=(path, *scene.input_files))


def simulate_scene(picture, camera, *, distance=None, width=None, luminance=100, depth=None,
                   depth_scale=None) -> tuple[Scene, bool]:
    """The scene of a picture in front of ``camera`` (a scene file path, dict or :class:`Scene`):
    ``(scene, colour)``. Every check runs here, before any render (see :func:`simulate`)."""
    scene = _camera_scene(camera)
    luminance = _positive(luminance, "luminance", "cd/m^2, or W m^-2 sr^-1 in irradiance scenes")
    model = scene.camera.model
    if distance is None:
        focus = model.focus_distance_from_origin()
        if model.kind == "pinhole":
            raise ValueError("distance is missing: a pinhole camera has no focus distance; give the picture's "
                             "distance (mm, > 0)")
        if not (math.isfinite(focus) and focus > 0):
            where = "infinity" if math.isinf(focus) else "no real object"
            raise ValueError(f"distance is missing: the camera focuses at {where}; give the picture's distance "
                             "(mm, > 0)")
        distance_m = focus
    else:
        distance_m = _positive(distance, "distance", "mm") * MM
    if width is not None:
        width_m = _positive(width, "width", "mm") * MM
    if depth_scale is not None:
        _positive(depth_scale, "depth_scale", "mm per count")
        if depth is None:
            raise ValueError(f"depth_scale = {depth_scale!r} is invalid without depth: it scales a 16-bit PNG depth "
                             "map (give --depth, or leave --depth-scale out)")
    values, colour = read_picture(picture)
    brightest = float(np.max(values)) * luminance if values.size else 0.0
    if brightest > MAX_RADIANCE:
        raise ValueError(f"luminance = {luminance!r} is out of range: the picture's brightest value times it is "
                         f"{brightest:.3g}, beyond the {MAX_RADIANCE:.3g} that a float32 film's sum of 2^24 samples "
                         "holds")
    height_px, width_px = values.shape[:2]
    depths = read_depth(depth, (height_px, width_px), depth_scale) if depth is not None else None
    if depths is not None and min(height_px, width_px) < 2:
        raise ValueError(f"depth = {str(depth)!r} is invalid: an RGB-D picture needs at least 2 x 2 pixels")
    if width is None:
        s_o = model.object_distance_from_front_principal_plane(distance_m)
        if not s_o > 0:
            raise ValueError(f"distance = {distance_m / MM!r} is out of range: the picture lies behind the camera's "
                             "front principal plane, so no width fills the film; give width (mm)")
        width_m = model.film.width / abs(float(pinhole.magnification(s_o, model.rear_image_distance())))

    per_pixel = MESH_BYTES_PER_PIXEL if depths is not None else PICTURE_BYTES_PER_PIXEL
    need = per_pixel * width_px * height_px
    have = MEMORY_FRACTION * available_memory()
    if need > have:
        kind = " as an RGB-D mesh" if depths is not None else ""
        raise ValueError(f"picture = {str(picture)!r} is out of range: {width_px} x {height_px} pixels need about "
                         f"{need / 1e9:.3g} GB ({per_pixel} bytes per pixel{kind}), {have / 1e9:.3g} GB can be "
                         "used here")
    for name, length in (("distance", distance_m), ("width", width_m)):
        if not MIN_SCENE_LENGTH <= length <= MAX_SCENE_LENGTH:
            raise ValueError(f"{name} = {length / MM:.6g} mm is out of range: Mitsuba's float32 geometry needs "
                             f"{MIN_SCENE_LENGTH / MM:.3g} to {MAX_SCENE_LENGTH / MM:.3g} mm")
    position = np.asarray(scene.camera.position, float)
    forward = np.asarray(scene.camera.look_at, float) - position
    forward /= np.linalg.norm(forward)
    size = (width_m, width_m * height_px / width_px)
    spec = PictureSpec(type="plane", center=tuple(position + distance_m * forward), size=size,
                       normal=tuple(-forward), up=tuple(float(x) for x in scene.camera.up), picture=str(picture),
                       depth=None if depth is None else str(depth), picture_luminance=luminance)
    spec.attach(values, depths, position, scene.render.quantity)
    inputs = (*scene.input_files, Path(picture), *(() if depth is None else (Path(depth),)))
    return dataclasses.replace(scene, objects=(*scene.objects, spec), input_files=inputs), colour


def simulate_variant(scene: Scene, colour: bool):
    """The variant of a picture's render: in an ``auto`` scene, a spectral one when the sensor has
    ``spectral_sensitivity`` (any picture), else an rgb one for a colour picture; ``None`` (the scene's own
    choice) otherwise."""
    if scene.render.variant != "auto":
        return None

    if scene.sensor is not None and scene.sensor.sensitivity is not None:
        return select_variant("spectral", "auto")
    return select_variant("rgb", "auto") if colour else None


def simulate(picture, camera, *, distance=None, width=None, luminance=100, depth=None, spp=None, seed=None,
             depth_scale=None):
    """Render a picture through a camera: an :class:`~imageform.image.Image` as from :func:`imageform.render`.

    Parameters
    ----------
    picture : path
        PNG, JPEG or TIFF (8 or 16 bit, sRGB-encoded) or EXR (linear).
    camera : path, dict or Scene
        A scene file whose ``[render]``, ``[camera]`` and ``[sensor]`` are used (its objects are rendered too).
    distance : float, optional
        mm from the camera's ``position`` along its axis (default: the focus distance; required for a pinhole).
    width : float, optional
        mm (default: the width whose image fills the film's width).
    luminance : float
        cd/m^2 (W m^-2 sr^-1 in irradiance scenes) of a linear value 1, > 0.
    depth : path, optional
        Depth map (EXR in mm, or 16-bit PNG times ``depth_scale`` mm), the picture's size.
    spp, seed : int, optional
        Override the scene's.
    depth_scale : float, optional
        mm per count of a 16-bit PNG depth map.
    """
    scene, colour = simulate_scene(picture, camera, distance=distance, width=width, luminance=luminance,
                                   depth=depth, depth_scale=depth_scale)
    return render(scene, spp, seed, variant=simulate_variant(scene, colour))


def simulate_to_files(picture, camera, output=None, *, distance=None, width=None, luminance=100, depth=None,
                      depth_scale=None, spp=None, seed=None, force=False, camera_path=None):
    """:func:`simulate` into an EXR and its sidecar as ``imageform render`` writes them
    (:func:`imageform.scene.output.render_to_files`); returns what it returns."""
    scene, colour = simulate_scene(picture, camera, distance=distance, width=width, luminance=luminance,
                                   depth=depth, depth_scale=depth_scale)
    return render_to_files(scene, output, spp=spp, seed=seed, variant=simulate_variant(scene, colour), force=force,
                           scene_path=camera_path)
