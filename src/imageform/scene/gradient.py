"""
Derivatives of a render
=======================

:func:`gradient` differentiates a scene's render with respect to scalar scene-file keys, named as sweeps name
them (``"camera.image_distance"``, ``"camera.f_number"``, ``"objects.0.center.2"``), by Dr.Jit's automatic
differentiation through the camera and the scene.

How a key reaches the render
----------------------------
Every key is moved along one scalar ``theta`` (a differentiable ``mi.Float`` of value 0):

- **camera keys**: the camera plugin's traversed parameters (``mi.traverse``: ``image_distance``,
  ``aperture_diameter``, the film's ``shift_u`` ..., :func:`imageform.cameras.sensors.camera_parameters`) become
  ``value + theta * dparameter/dkey`` (:func:`camera_parameter_tangent`: the unit where the key is a parameter;
  through the scene loader where the loader derives parameters from it, ``f_number -> aperture f / N``,
  ``focus_distance -> image distance`` ...), and the plugin's ``parameters_changed`` attaches the numbers its
  kernel reads to them, as any Mitsuba scene parameter is differentiated. The sampling is parameterised so that
  the integrand is smooth in ``theta`` where the camera is: the film point is ``centre + a e_a + b e_b`` (moves
  with the image distance), the aperture point ``radius * (unit-disk sample)`` (the disk maps onto the
  aperture: a changing f-number needs no rim term);
- **object keys** (``objects.N.center.K``): the object's shapes translate by ``theta`` along axis ``K``
  (``vertex_positions`` or ``to_world`` through ``mi.traverse``).

What Mitsuba's automatic differentiation cannot give, this module adds: the edge term of scene edges seen through
the camera (:func:`edge_term`) and the flux of landing points of a moving film (:func:`film_flux_term`).

The render is then the image of the ``imageform_ad_direct`` integrator (:func:`register_integrator`):
emission seen by the camera plus one bounce of direct light, sampled at the emitters (``max_depth = 2``).
Forward mode pushes ``d theta = 1`` through it (one pass per key), reverse mode pulls the loss's image gradient
back to every ``theta`` at once.

Estimators and where they are biased
------------------------------------
Automatic differentiation of a Monte Carlo estimate is the derivative of the integrand: exact (unbiased)
where the integrand is a smooth function of the key, and missing the boundary term where a discontinuity of
the integrand moves with the key:

- the camera's own boundaries: the sampled aperture disk maps with its radius (exact); other element rims
  (``compound``: every element but the rear; ``lens``: every surface's rim) are masks, so their motion is not
  differentiated: vignetting rims are biased (the bias is the rim's share of the derivative; zero where no rim
  cuts the pixel's ray cone). The ``lens`` camera holds its rear-plane sample on the paraxial exit pupil, which
  moves and scales with the film and the surfaces, so the stop's rim stays put up to the pupil's aberration.
  Keys that only move the film of the ``compound`` and ``lens`` cameras (image distance and focus distance;
  the ``compound`` camera's film shift too: the ``lens`` camera's film shift and tilt are not differentiable
  keys, :func:`differentiable_keys`) are differentiated instead by the flux of landing points across the pixels'
  borders (:func:`film_flux_term`), exact whatever the rims and the scene;
- the scene's boundaries (object edges) seen through the moving camera or moving themselves: plain AD misses
  the edge term. :func:`edge_term` adds it for the edges of meshes (planes, patterns, boxes, mesh files) and
  disks' rims, through the one-element cameras (pinhole, thin and thick lens); spheres' silhouettes and edges
  seen through ``compound`` and ``lens`` cameras are not sampled (biased; ``validate`` shows the plain
  estimator's bias beside a finite difference);
- texture patterns (``siemens_star``, ``grid``, ``dots``, ``image``): a nearest-texel lookup is piecewise
  constant, its derivative zero between texels and its jumps at every texel's edge, so a gradient of it sees no
  edge of the pattern at all. While differentiating, every texture is looked up bilinearly
  (:func:`smooth_textures`): a continuous function of the film point, whose derivative automatic
  differentiation gets exactly. The film differentiated (and :func:`primal`'s) is then that of the bilinear
  texture, which differs from the nearest-texel render by less than one texel's blur (a texel is
  1/:data:`~imageform.scene.builders.TEXTURE_TEXELS` of the pattern's longer side).

References
----------
:cite:`Jakob2022` W. Jakob, S. Speierer, N. Roussel, D. Vicini, "Dr.Jit: A Just-In-Time Compiler for
Differentiable Rendering", ACM TOG 41(4) (2022).
:cite:`Li2018` T.-M. Li, M. Aittala, F. Durand, J. Lehtinen, "Differentiable Monte Carlo Ray Tracing through
Edge Sampling", ACM TOG 37(6) (2018) (the boundary term that AD of the integrand misses).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import operator
import time

import numpy as np

from .._signals import sigint_deferred
from ..cameras import sensor_dict
from ..cameras.sensors import camera_parameters, world_from_camera_matrix
from ..image import Image
from ..inputs import input_path
from ..keys import get_key, set_key
from ..units import MM
from ..variants import select_variant
from .builders import scene_entries
from .schema import MAX_SPP, Scene, camera_from_table, load_scene

__all__ = ["gradient", "primal", "forward_films", "reverse", "GradientSetup", "differentiable_keys",
           "camera_tangent", "camera_parameter_tangent", "register_integrator", "edge_term",
           "mesh_edges", "visible_edges", "EDGE_MARGIN",
           "DISK_RIM_SEGMENTS",
           "BOUNDARY_CAMERAS", "BOUNDARY_OFFSET", "EDGE_SAMPLE_RATIO", "REVERSE_BY_FORWARD_KEYS", "film_flux_term",
           "is_film_key", "FLUX_CAMERAS", "FLUX_SAMPLE_RATIO",
           "GRADIENT_SAMPLES_PER_PASS", "INTEGRATOR_PLUGIN", "CAMERA_KEYS_DIFFERENTIABLE", "RICHARDSON_STEP",
           "OBJECT_SHAPE_SUFFIXES", "smooth_textures"]

GRADIENT_SAMPLES_PER_PASS = 1 << 20
"""Samples in one differentiated pass at most: forward and reverse mode keep the pass's wavefront and AD graph in
memory, so passes bound the memory as :data:`imageform.scene.render.MAX_SAMPLES_PER_PASS` does a render's.
Measured on the hard-edged benchmark scene (llvm_ad_mono, peak RSS over the loaded scene): 1 M samples in one
pass +53 MB forward, +62 MB reverse (three keys); 16 M samples in 16 passes +139 MB, the film's arrays included;
4 M samples in one pass took 1.6x the time of four passes of 1 M (the wavefront outgrows the caches)."""

INTEGRATOR_PLUGIN = "imageform_ad_direct"

RICHARDSON_STEP = 1e-4
"""Relative step of the loader's central difference (:func:`camera_parameter_tangent`, keys the loader derives
camera parameters from) (the key's value times this, or this in the file's unit
when the value is 0), halved once for Richardson's extrapolation."""

CAMERA_KEYS_DIFFERENTIABLE = {
    "pinhole": ("image_distance", "aperture_diameter"),
    "thin_lens": ("image_distance", "focus_distance", "f_number", "aperture_diameter", "focal_length"),
    "thick_lens": ("image_distance", "focus_distance", "f_number", "aperture_diameter", "focal_length",
                   "principal_plane_separation"),
    "compound": ("image_distance", "focus_distance"),
    "lens": ("image_distance", "focus_distance"),
}
"""The scalar ``[camera]`` keys each camera type differentiates (film ``shift`` and ``tilt`` too, except for the
``lens`` camera; ``compound`` also its ``elements.N.focal_length``, ``behind`` and ``diameter``; ``lens`` with
inline surfaces their ``surfaces.N.radius`` and ``thickness``). The ``lens`` camera's stop is not: it is a mask
inside the sampling and its rim term is not estimated."""

_FILM_KEYS = ("film.shift.0", "film.shift.1", "film.tilt.0", "film.tilt.1")

_REGISTERED: set = set()


# ---------------------------------------------------------------------------------------------- the integrator
def register_integrator():
    """Register :class:`DirectIntegrator` as ``imageform_ad_direct`` for the current variant (idempotent)."""
    import mitsuba as mi

    if mi.variant() in _REGISTERED:
        return
    cls = _integrator_class(mi)
    mi.register_integrator(INTEGRATOR_PLUGIN, lambda props: cls(props))
    _REGISTERED.add(mi.variant())


def _ad_base(mi):
    """Mitsuba's ``ADIntegrator`` (its Python AD integrators' base class)."""
    from mitsuba.python.ad.integrators.common import ADIntegrator

    return ADIntegrator


def _integrator_class(mi):
    import drjit as dr

    class _Direct(_ad_base(mi)):
        """Differentiable direct illumination: the radiance emitted by the first surface a camera ray meets (or
        the environment) plus, for ``max_depth >= 2``, the light one emitter sample brings to it through its BSDF
        (the shadow ray's visibility is a mask). Everything stays attached to the AD graph: the camera ray's
        derivatives reach the intersection, the texture lookup and the emitter sample, and the sensor weight's
        derivative is kept (Mitsuba's ``prb`` integrators detach the primary ray and leave the weight out)."""

        def __init__(self, props):
            super().__init__(props)

        def sample(self, mode, scene, sampler, ray, depth=None, δL=None, δaovs=None, state_in=None,  # noqa: PLC2401
                   active=True, **kwargs):
            with dr.resume_grad(when=mode != dr.ADMode.Primal):
                ray = mi.Ray3f(ray)
                active = mi.Bool(active)
                si = scene.ray_intersect(ray, ray_flags=mi.RayFlags.All, coherent=True, active=active)
                emitter = si.emitter(scene, active)
                result = dr.select(active, emitter.eval(si, active), 0.0)
                if self.max_depth >= 2:
                    bsdf = si.bsdf(ray)
                    lit = active & si.is_valid() & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
                    ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(lit), True, lit)
                    lit &= ds.pdf != 0
                    value = bsdf.eval(mi.BSDFContext(), si, si.to_local(ds.d), lit)
                    result += dr.select(lit, value * em_weight, 0.0)
            return mi.Spectrum(result), si.is_valid(), [], None

    _Direct.__name__ = "DirectIntegrator"
    return _Direct


# ---------------------------------------------------------------------------------------------- keys
def _count(value, name, low, high) -> int:
    """``value`` as an int in [low, high] (numpy integers accepted, bools and floats refused)."""
    try:
        number = None if isinstance(value, (bool, float)) else operator.index(value)
    except TypeError:
        number = None
    if number is None or not low <= number <= high:
        raise ValueError(f"{name} = {value!r} is out of range: must be an integer in [{low}, {high}]")
    return number


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def differentiable_keys(scene) -> list[str]:
    """The keys :func:`gradient` differentiates for this scene: the camera's scalar keys its file gives (see
    :data:`CAMERA_KEYS_DIFFERENTIABLE`) and ``objects.N.center.K`` of every object with a centre."""

    raw = scene.raw
    camera = raw.get("camera", {})
    kind = scene.camera.model.kind
    ideal = kind == "pinhole" and not scene.camera.model.elements[0].radius > 0     # no aperture to vary
    names = [f"camera.{k}" for k in CAMERA_KEYS_DIFFERENTIABLE[kind] if _is_number(camera.get(k))
             and not (ideal and k == "aperture_diameter")]
    if kind != "lens":
        names += [f"camera.{k}" for k in _FILM_KEYS if _is_number(get_key(camera, k, None))]
    if kind == "lens" and isinstance(camera.get("surfaces"), list):     # inline surfaces (mm)
        for i, surface in enumerate(camera["surfaces"]):
            if isinstance(surface, dict) and not surface.get("stop"):
                names += [f"camera.surfaces.{i}.{k}" for k in ("radius", "thickness")
                          if _is_number(surface.get(k)) and surface.get(k) != 0]
    if kind == "compound":
        for i, element in enumerate(camera.get("elements", [])):
            names += [f"camera.elements.{i}.{k}" for k in ("focal_length", "behind", "diameter")
                      if not (i == 0 and k == "behind") and _is_number(element.get(k))]
    for i, spec in enumerate(scene.objects):
        if getattr(spec, "mitsuba_entries", None) is None:
            names += [f"objects.{i}.center.{k}" for k in range(3)]
    return names


OBJECT_SHAPE_SUFFIXES = ("_high", "_low", "_ground")
"""The Mitsuba shapes of one object ``object_N`` beside itself: a pattern's two parts, a colorchecker's ground
(and its patches ``object_N_patchNN``) (:func:`imageform.scene.builders.object_entries`)."""


def _object_shape(shape_id: str, prefix: str) -> bool:
    """Whether the Mitsuba shape ``shape_id`` is one of the object ``prefix``'s shapes (not ``object_12`` for
    ``object_1``)."""
    rest = shape_id[len(prefix):] if shape_id.startswith(prefix) else None
    return rest is not None and (rest == "" or rest in OBJECT_SHAPE_SUFFIXES
                                 or (rest.startswith("_patch") and rest[len("_patch"):].isdigit()))


def smooth_textures(scene):
    """``scene`` with every texture pattern looked up bilinearly (``filter = "bilinear"``): what
    :class:`GradientSetup` differentiates. A nearest-texel texture has no derivative but at its texels' edges,
    which automatic differentiation does not see; the bilinear one is continuous in the film point. Patterns of
    geometry (``checker``, ``slanted_edge``: meshes whose edges :func:`edge_term` samples) are unchanged."""
    objects = tuple(dataclasses.replace(spec, pattern={**spec.pattern, "filter": "bilinear"})
                    if isinstance(getattr(spec, "pattern", None), dict) and spec.pattern.get("filter") == "nearest"
                    else spec for spec in scene.objects)
    if all(a is b for a, b in zip(objects, scene.objects, strict=True)):
        return scene
    return dataclasses.replace(scene, objects=objects)


def _check_parameters(scene, parameters) -> list[str]:
    if isinstance(parameters, str) or not isinstance(parameters, (list, tuple)) or not parameters:
        raise ValueError(f"parameters = {parameters!r} is invalid: must be a non-empty list of key names such as "
                         "['camera.image_distance']")
    valid = differentiable_keys(scene)
    for name in parameters:
        if name not in valid:
            raise ValueError(f"parameters: {name!r} is not a differentiable key of this scene; valid: "
                             f"{', '.join(valid)}")
    if len(set(parameters)) != len(parameters):
        raise ValueError(f"parameters = {list(parameters)!r} is invalid: a key is named twice")
    return list(parameters)


def _camera_table(scene) -> dict:
    """The scene file's ``[camera]`` table, its prescription path resolved as the loader resolved it (against
    the scene's folder: :func:`imageform.inputs.input_path`), so that it loads from here."""
    table = copy.deepcopy(scene.raw["camera"])
    label = table.get("prescription")
    if isinstance(label, str) and label:
        table["prescription"] = str(input_path(label, scene.folder))
    return table


def _direct_parameter(kind: str, table: dict, sub: str):
    """``(plugin parameter, SI per unit of the key)`` where the key ``camera.<sub>`` is itself a parameter of the
    camera plugin (:func:`imageform.cameras.sensors.camera_parameters`) that no other key derives anything from;
    None where the loader derives parameters from it (``f_number``, ``focus_distance``, a surface's radius, or a
    focal length, an element or a surface that a focus distance or an f-number is solved with)."""
    parts = sub.split(".")
    if sub in ("image_distance", "aperture_diameter"):
        return sub, MM
    if parts[0] == "film" and len(parts) == 3 and parts[1] in ("shift", "tilt"):
        name = f"shift_{'uv'[int(parts[2])]}" if parts[1] == "shift" else f"tilt_{parts[2]}"
        return name, MM if parts[1] == "shift" else math.pi / 180.0
    if "focus_distance" in table or "f_number" in table:
        return None
    if sub in ("focal_length", "principal_plane_separation") and kind in ("thin_lens", "thick_lens"):
        return sub, MM
    if kind == "compound" and parts[0] == "elements" and len(parts) == 3:
        return sub, MM
    if kind == "lens" and parts[0] == "surfaces" and len(parts) == 3 and parts[2] == "thickness":
        return sub, MM
    return None


def camera_parameter_tangent(scene, key: str) -> dict[str, float]:
    """d(camera plugin parameter)/d(key): ``{parameter: SI per unit of the key in the file}`` for a camera key.

    Where the key is a parameter of the camera plugin (``image_distance``, ``aperture_diameter``, the film's
    shift and tilt, ...), that parameter alone, by its unit (mm or degrees to SI). Where the loader derives the
    parameters from it (``f_number -> aperture f / N``, ``focus_distance -> image distance`` by the thin-lens
    equation or the real lens's paraxial solve, a surface's radius to its curvature ...), the central difference
    of that deterministic map (the scene loader's ``[camera]`` table to the plugin's parameters), with
    Richardson's extrapolation over two steps (:data:`RICHARDSON_STEP`; no Monte Carlo in it; error below 1e-9 for
    these smooth maps)."""
    table = _camera_table(scene)
    sub = key[len("camera."):]
    direct = _direct_parameter(scene.camera.model.kind, table, sub)
    if direct is not None:
        return {direct[0]: direct[1]}
    x0 = float(get_key(table, sub))
    h = RICHARDSON_STEP * (abs(x0) if x0 != 0 else 1.0)

    def params_at(x):
        t = copy.deepcopy(table)
        set_key(t, sub, x)
        return {k: v for k, (v, _) in camera_parameters(camera_from_table(t).model).items()}

    def central(step):
        plus, minus = params_at(x0 + step), params_at(x0 - step)
        return {k: (plus[k] - minus[k]) / (2 * step) for k in plus}

    coarse, fine = central(h), central(h / 2)
    return {k: v for k in fine if (v := (4 * fine[k] - coarse[k]) / 3) != 0.0}


def camera_tangent(setup, key: str) -> dict:
    """d(kernel numbers)/d(key) of a loaded :class:`GradientSetup`'s camera key, per unit of the key in the file:
    the chain of :func:`camera_parameter_tangent` and the plugin's own
    :meth:`~imageform.cameras.plugins.film.FilmSensor.kernel_tangent` (the film frame, the elements, the real
    lens's surfaces and planes: :func:`imageform.cameras.sensors.kernel_parameters`)."""
    out = None
    for parameter, step in setup.parameter_tangents[key].items():
        tangent = setup.sensor.kernel_tangent(parameter)
        out = ({k: v * step for k, v in tangent.items()} if out is None
               else {k: out[k] + v * step for k, v in tangent.items()})
    return out


# ---------------------------------------------------------------------------------------------- rendering
class GradientSetup:
    """A scene loaded once for derivatives: the Mitsuba scene with the AD integrator, the sensor, the keys'
    tangents and shape parameters, the passes. ``seed`` may be changed between calls (batches of one scene)."""

    def __init__(self, scene, parameters, spp, seed, integrator=None):
        self.spp = _count(scene.render.spp if spp is None else spp, "spp", 1, MAX_SPP)
        self.seed = _count(scene.render.seed if seed is None else seed, "seed", 0, 2**31 - 1)
        requested = scene.render.variant
        if requested != "auto" and ("_ad_mono" not in requested):
            raise ValueError(f"render.variant = {requested!r} is not supported by imageform.gradient: derivatives "
                             "are of the film's Y, rendered in an AD mono variant (llvm_ad_mono, cuda_ad_mono); use "
                             "'auto'")
        with sigint_deferred():
            import mitsuba as mi

            chosen = select_variant("mono", requested)
            if "_ad_" not in chosen:
                raise ValueError(f"imageform.gradient needs an AD variant (llvm_ad_mono or cuda_ad_mono); the "
                                 f"variant that works here is {chosen}")
            mi.set_variant(chosen)

        self.mi, self.variant = mi, chosen
        register_integrator()
        scene = smooth_textures(scene)
        camera = scene.camera
        self.model = camera.model
        w, h = self.model.film.pixels
        self.pixels = (w, h)
        self.max_depth = min(int(scene.render.max_depth), 2)
        integrator = integrator or {"type": INTEGRATOR_PLUGIN, "max_depth": self.max_depth}
        with sigint_deferred():
            # optimize=False: Mitsuba's loader would merge shapes of equal BSDFs (a mono colorchecker's patches, two
            # planes of one reflectance) into one anonymous mesh, and an object's shapes could not be moved alone
            self.mi_scene = mi.load_dict(parallel=False, optimize=False, dict={
                "type": "scene", "integrator": integrator,
                "sensor": sensor_dict(self.model, camera.position, camera.look_at, camera.up, spp=1, seed=self.seed,
                                      sampler="independent", pixel_format="luminance"),
                **scene_entries(mi, scene)})
        self.integrator = self.mi_scene.integrator()
        self.sensor = self.mi_scene.sensors()[0]
        self.params = mi.traverse(self.mi_scene)
        self.keys = parameters
        self.parameter_tangents = {}      # camera key -> {plugin parameter: d parameter / d key}
        self.tangents = {}                # camera key -> d(kernel numbers)/d key (film flux, is_film_key)
        self.shape_keys = {}
        sensor_prefix = f"{self.sensor.id()}."
        for name in parameters:
            if name.startswith("camera."):
                self.parameter_tangents[name] = camera_parameter_tangent(scene, name)
                self.tangents[name] = camera_tangent(self, name)
            else:
                _, index, _, axis = name.split(".")
                prefix = f"object_{index}"
                found = [k for k in self.params.keys() if (k.startswith(prefix + ".") or k.startswith(prefix + "_"))
                         and (k.endswith(".vertex_positions") or k.endswith(".to_world"))]
                found = [k for k in found if _object_shape(k.split(".")[0], prefix)]
                if not found:
                    raise ValueError(f"parameters: {name!r} cannot be differentiated: object {index} has no "
                                     "vertex positions or to_world in the Mitsuba scene")
                self.shape_keys[name] = (found, int(axis))
        self.base = {k: type(self.params[k])(self.params[k]) for ks, _ in self.shape_keys.values() for k in ks}
        self.camera_keys = {sensor_prefix + p for tangent in self.parameter_tangents.values() for p in tangent}
        self.camera_base = {k: float(np.asarray(self.params[k]).ravel()[0]) for k in self.camera_keys}
        self.edges = visible_edges(mesh_edges(self.mi_scene, self.params), self.model, camera)
        self.boundary_cameras = self.model.kind in BOUNDARY_CAMERAS
        self.passes = _passes(w * h, self.spp)

    def attach(self, thetas=None):
        """Attach every key's scene numbers to its ``theta`` (``thetas``: {key: mi.Float}; ``None``: plain)."""
        import drjit as dr

        mi = self.mi
        thetas = thetas or {}
        changed = self._set_camera(thetas)
        for name, (keys, axis) in self.shape_keys.items():
            for key in keys:
                value = type(self.base[key])(self.base[key])
                if name in thetas:
                    step = thetas[name] * MM          # the key is in mm, the scene in m
                    if key.endswith("vertex_positions"):
                        points = dr.unravel(mi.Point3f, value)
                        points[axis] = points[axis] + step
                        value = dr.ravel(points)
                    else:
                        matrix = mi.Matrix4f(value.matrix)
                        matrix[axis, 3] = matrix[axis, 3] + step
                        value = mi.Transform4f(matrix)
                self.params[key] = value
                changed = True
        if changed:
            self.params.update()

    def _set_camera(self, thetas) -> bool:
        """Set the camera plugin's traversed parameters to ``value + sum_k theta_k dparameter/dkey_k`` (the plain
        values where no theta moves them); whether any was set (``params.update()`` then rebuilds the camera and
        attaches its kernel numbers)."""
        prefix = f"{self.sensor.id()}."
        for key in self.camera_keys:
            value = self.mi.Float(self.camera_base[key])
            for name, theta in thetas.items():
                step = self.parameter_tangents.get(name, {}).get(key[len(prefix):], 0.0)
                if step != 0.0:
                    value = value + theta * step
            self.params[key] = value
        return bool(self.camera_keys)

    def attach_camera(self, thetas=None):
        """Attach the camera's numbers alone to ``thetas`` ({key: mi.Float}; ``None``: plain)."""
        if self._set_camera(thetas or {}):
            self.params.update()

    def thetas(self, names=None):
        import drjit as dr

        out = {name: self.mi.Float(0.0) for name in (names or self.keys)}
        for value in out.values():
            dr.enable_grad(value)
        return out

    def film(self, tensor) -> np.ndarray:
        return np.array(tensor, dtype=np.float64)[..., 0]


DISK_RIM_SEGMENTS = 4096
"""Chords a disk's rim is sampled on (:func:`mesh_edges`): their sagitta, ``1.2e-6`` of the radius, stays below
the radiance jump's offset :data:`BOUNDARY_OFFSET` for disks imaged up to 8000 px across."""


def mesh_edges(mi_scene, params=None):
    """The boundary edges of every mesh of a Mitsuba scene (world frame, m): ``(p0, p1, owner)``, ``p0`` and
    ``p1`` of shape ``(n, 3)`` and ``owner`` the object index of each edge's shape (-1 for shapes that are not an
    imageform object). A boundary edge is used by one triangle of its mesh; an edge two meshes share (the high
    and low parts of a pattern) is kept once. A ``disk``'s rim (``params``: the scene's ``mi.traverse``, for its
    ``to_world``) is :data:`DISK_RIM_SEGMENTS` chords with their ends on the circle. A sphere's silhouette
    depends on the point it is seen from: it is not sampled."""
    import mitsuba as mi

    starts, ends, owners, seen = [], [], [], set()
    for shape in mi_scene.shapes():
        name = shape.id()
        owner = int(name.split("_")[1]) if name.startswith("object_") and name.split("_")[1].isdigit() else -1
        if not shape.is_mesh():
            if params is not None and shape.shape_type() == int(mi.ShapeType.Disk) and f"{name}.to_world" in params:
                matrix = np.asarray(params[f"{name}.to_world"].matrix, np.float64).reshape(4, 4)
                phi = np.linspace(0.0, 2 * np.pi, DISK_RIM_SEGMENTS + 1)
                rim = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi), np.ones_like(phi)])
                world = (matrix @ rim)[:3].T
                starts += list(world[:-1])
                ends += list(world[1:])
                owners += [owner] * DISK_RIM_SEGMENTS
            continue
        vertices = np.asarray(shape.vertex_positions_buffer(), np.float64).reshape(-1, 3)
        faces = np.asarray(shape.faces_buffer(), np.int64).reshape(-1, 3)
        pairs = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
        unique, counts = np.unique(pairs, axis=0, return_counts=True)
        for a, b in unique[counts == 1]:
            pa, pb = vertices[a], vertices[b]
            key = tuple(sorted((tuple(np.round(pa, 9)), tuple(np.round(pb, 9)))))
            if key in seen:
                continue
            seen.add(key)
            starts.append(pa)
            ends.append(pb)
            owners.append(owner)
    return (np.asarray(starts, float).reshape(-1, 3), np.asarray(ends, float).reshape(-1, 3),
            np.asarray(owners, int))


EDGE_MARGIN = 0.25
"""Film half-diagonals of margin, beyond the film plus twice the aperture radius, within which an edge's
pinhole image is kept for edge sampling (:func:`visible_edges`; the blur of a point moves its image by at most
the aperture radius times ``|1 - S_I / S_image|``)."""


def visible_edges(edges, model, camera, points: int = 513):
    """The parts of ``edges`` (:func:`mesh_edges`) whose image can reach the film: each edge cut to the range of
    its points whose image through the lens centre (camera frame) falls on the film widened by twice the aperture
    radius plus :data:`EDGE_MARGIN` half-diagonals (``points`` points per edge, one step of padding); edges
    behind the camera or wholly off the film are dropped. A tilted film keeps every edge."""

    p0, p1, owner = edges
    if not len(p0) or any(model.film.tilt) or model.kind == "lens":
        return edges
    world = world_from_camera_matrix(camera.position, camera.look_at, camera.up)
    to_camera = np.linalg.inv(world)
    film = model.film
    radius = max((e.radius for e in model.elements), default=0.0)
    half = np.array([film.width, film.height]) / 2
    margin = 2 * radius + EDGE_MARGIN * float(np.hypot(*half))
    centre = np.asarray(model.film_frame()[0], float)
    s = np.linspace(0.0, 1.0, points)
    pts = p0[:, None, :] + s[None, :, None] * (p1 - p0)[:, None, :]               # edges x points x 3
    cam = pts @ to_camera[:3, :3].T + to_camera[:3, 3]
    front = cam[..., 2] > 0
    x = cam[..., :2] * (centre[2] / np.where(front, cam[..., 2], 1.0))[..., None]
    inside = front & np.all(np.abs(x - centre[:2]) <= half + margin, axis=-1)
    any_inside = inside.any(axis=1)
    first = np.argmax(inside, axis=1)
    last = points - 1 - np.argmax(inside[:, ::-1], axis=1)
    lo = s[np.maximum(first - 1, 0)][:, None]
    hi = s[np.minimum(last + 1, points - 1)][:, None]
    keep0 = (p0 + lo * (p1 - p0))[any_inside]
    keep1 = (p0 + hi * (p1 - p0))[any_inside]
    return keep0.reshape(-1, 3), keep1.reshape(-1, 3), np.asarray(owner, int)[any_inside]


BOUNDARY_CAMERAS = ("pinhole", "thin_lens", "thick_lens")
"""Cameras whose edge (boundary) term is estimated: one element, whose light-tracing and camera-tracing
aperture samples are the same lens point (the same unit-disk map, front and back heights equal)."""

BOUNDARY_OFFSET = 1e-2
"""Pixels either side of an edge's image at which the radiance jump is evaluated (the film's float32 position
is good to 1e-5 px there)."""


EDGE_SAMPLE_RATIO = 0.25
"""Edge samples per camera sample of a pass (the edge term's rays are few beside the film's: a quarter of them
keeps its cost under the render's while its noise stays below the interior term's on the validation scenes)."""


def edge_term(setup, names, samples: int, seed: int) -> dict:
    """The boundary term of d(pixel)/d(key) (H x W per key in ``names``) that automatic differentiation of the
    integrand misses: for every scene edge whose image moves with a key (Li et al. 2018, eq. 6, here through the
    camera's lens),

        dI_j/dtheta += E_y[ int_{edge image in pixel j} A W(x, y) (f_- - f_+) (v . n) dl ],

    ``x`` the film point of an edge point (light-traced through the aperture point ``y``, the sensor's
    ``sample_direction``), ``v = dx/dtheta`` and the edge's tangent ``dx/ds`` by forward AD of that projection,
    ``n`` the film normal of the edge's image, ``A W f_+-`` the camera-tracing estimate (``sample_ray`` weight
    times radiance) of the rays through ``y`` from ``x +- offset n``. Edges (their visible parts,
    :func:`visible_edges`) are drawn by length, their points and the aperture samples uniformly; the radiance
    jumps are shared by every key. Pixel units throughout (a pixel is the unit area)."""
    import drjit as dr

    mi = setup.mi
    w, h = setup.pixels
    p0, p1, owner = setup.edges
    out = {name: np.zeros((h, w)) for name in names}
    if not len(p0) or not setup.boundary_cameras:
        return out
    moves = {}
    for name in names:
        if name in setup.shape_keys:
            index = int(name.split(".")[1])
            if np.any(owner == index):
                moves[name] = (index, int(name.split(".")[3]))
        else:
            moves[name] = None
    if not moves:
        return out
    lengths = np.linalg.norm(p1 - p0, axis=1)
    total = float(lengths.sum())
    rng = np.random.default_rng(seed)
    k = np.minimum(np.searchsorted(np.cumsum(lengths) / total, rng.random(samples)), len(lengths) - 1)
    s_values = mi.Float(rng.random(samples).astype(np.float32))
    u = mi.Point2f(*(mi.Float(rng.random(samples).astype(np.float32)) for _ in range(2)))
    start = [mi.Float(p0[k, i].astype(np.float32)) for i in range(3)]
    step = [mi.Float((p1 - p0)[k, i].astype(np.float32)) for i in range(3)]

    def project(name=None):
        """Film positions (px) of the edge points and their forward derivative along ``name``'s theta (``None``:
        along the edge parameter s)."""
        theta = mi.Float(0.0)
        s_ad = mi.Float(s_values)
        dr.enable_grad(s_ad if name is None else theta)
        setup.attach_camera({name: theta} if name in setup.tangents else None)
        coords = [start[i] + s_ad * step[i] for i in range(3)]
        if name is not None and moves[name] is not None:
            index, axis = moves[name]
            coords[axis] = coords[axis] + theta * mi.Float(np.where(owner[k] == index, MM, 0.0).astype(np.float32))
        it = dr.zeros(mi.SurfaceInteraction3f, samples)
        it.p = mi.Point3f(*coords)
        ds, weight = setup.sensor.sample_direction(it, u)
        dr.forward(s_ad if name is None else theta)
        result = dr.detach(ds.uv), dr.grad(ds.uv), (mi.Spectrum(weight)[0] > 0) & (ds.pdf > 0)
        dr.eval(result)
        return result

    uv, tangent, valid = project(None)
    velocities = {name: project(name)[1] for name in moves}
    setup.attach_camera(None)
    length = dr.norm(tangent)
    normal = mi.Vector2f(tangent.y, -tangent.x) / dr.maximum(length, 1e-30)
    scale = mi.Vector2f(1.0 / w, 1.0 / h)
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, samples)
    values = []
    with dr.suspend_grad():
        for sign in (-1.0, 1.0):
            position = (uv + sign * BOUNDARY_OFFSET * normal) * scale
            ray, ray_weight = setup.sensor.sample_ray(0.0, mi.Float(0.5), position, u, valid)
            radiance, _, _, _ = setup.integrator.sample(dr.ADMode.Primal, setup.mi_scene, sampler, ray,
                                                        active=valid)
            values.append(mi.Spectrum(radiance * ray_weight)[0])
        density = mi.Float((lengths[k] / total).astype(np.float32))      # per unit s of the drawn edge
        common = (values[0] - values[1]) * length / density / samples
        col = mi.Int32(dr.floor(uv.x))
        row = mi.Int32(dr.floor(uv.y))
        inside = valid & (length > 0) & (col >= 0) & (col < w) & (row >= 0) & (row < h)
        # summed per pixel on the host (np.bincount): the samples crowd on the few pixels an edge crosses, where
        # atomic adds on the device contend (measured 0.4 s for 65536 samples on LLVM); the order is fixed too
        keep = np.asarray(inside, bool)
        index = np.asarray(row * w + col, np.int64)[keep]
        common_h = np.asarray(common, np.float64)[keep]
        for name, velocity in velocities.items():
            speed = np.asarray(dr.dot(velocity, normal), np.float64)[keep]
            out[name] = np.bincount(index, weights=common_h * speed, minlength=w * h).reshape(h, w)
    return out


FLUX_SAMPLE_RATIO = 1
"""Border points per camera sample of a pass for :func:`film_flux_term` (each costs a primal ray through the
lens: one keeps the forward mode near 1.5 renders on the double Gauss; the estimate's noise falls as the square
root of the samples)."""


FLUX_CAMERAS = ("compound", "lens")
"""Cameras whose film keys (a key that only moves the film: image distance, focus distance, and the ``compound``
camera's film shift; :func:`is_film_key`) are differentiated by :func:`film_flux_term` alone: their element rims
are masks that automatic differentiation does not see, and edges seen through them are not sampled by
:func:`edge_term`."""


def is_film_key(setup, name: str) -> bool:
    """Whether the key only translates the film (its tangent touches the film centre and nothing else)."""
    t = setup.tangents.get(name)
    if t is None:
        return False
    others = [v for k, v in t.items() if k != "centre"]
    return bool(np.any(t["centre"] != 0)) and not any(np.any(v != 0) for v in others)


def film_flux_term(setup, name: str, samples: int, seed: int) -> np.ndarray:
    """d(pixel)/d(key) (H x W) of a key that translates the film by ``dc`` per unit, as the flux of landing
    points across the pixels' borders. Every ray from the scene through the lens is fixed when the film moves,
    and so is its étendue ``cos(th) dA dw`` (conserved along it): a pixel ``I_j = (1/A_pix) int_{rays landing in
    j} L dG`` changes only by the rays whose landing point crosses its border,

        dI_j/dtheta = - (1/A_pix) oint_{border of j} E_v . n_out dl,   E_v = int L cos(th) v dw,

    ``v`` the landing point's velocity: for a ray leaving the film point ``x`` towards ``omega`` (the film
    normal ``N`` towards the lens), ``v_a = (omega . e_a)(N . dc)/(N . omega) - dc . e_a`` along each film axis.
    Exact whatever the scene (edges, textures) and whatever masks the lens holds (vignetting rims, the stop):
    none of them moves. Border points are spread evenly over the pixels' sides (uniform on each), the ray through the
    camera's own sampling (``sample_ray``'s weight times the radiance), its film-side direction from
    ``film_ray_points``; pixel units (a pixel is the unit area)."""
    import drjit as dr

    mi = setup.mi
    w, h = setup.pixels
    model = setup.model
    film = model.film
    sign = film.readout_sign
    _, e_a, e_b, normal = ([float(c) for c in v] for v in model.film_frame())
    dc = [float(c) for c in setup.tangents[name]["centre"]]
    rng = np.random.default_rng(seed)
    # stratified: every pixel side (a unit segment of a grid line) gets the same number of points, uniform on it
    n_vertical, n_horizontal = (w + 1) * h, (h + 1) * w                 # unit segments
    per_segment = max(1, samples // (n_vertical + n_horizontal))
    segment = np.repeat(np.arange(n_vertical + n_horizontal), per_segment)
    samples = len(segment)
    total = float(n_vertical + n_horizontal)                           # px of grid line
    vertical = segment < n_vertical
    index = np.where(vertical, segment, segment - n_vertical)
    line_col = np.where(vertical, index // h, index % w)                # vertical: line index 0..w, then row
    line_row = np.where(vertical, index % h, index // w)                # horizontal: line index 0..h, then col
    along = rng.random(samples)
    col = np.where(vertical, line_col, line_col + along)
    row = np.where(vertical, line_row + along, line_row)
    position = mi.Point2f(mi.Float((col / w).astype(np.float32)), mi.Float((row / h).astype(np.float32)))
    u = mi.Point2f(*(mi.Float(rng.random(samples).astype(np.float32)) for _ in range(2)))
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, samples)
    with dr.suspend_grad():
        setup.attach_camera(None)
        ray, weight = setup.sensor.sample_ray(0.0, mi.Float(0.5), position, u, mi.Bool(True))
        radiance, _, _, _ = setup.integrator.sample(dr.ADMode.Primal, setup.mi_scene, sampler, ray,
                                                    active=mi.Bool(True))
        irradiance = mi.Spectrum(radiance * weight)[0]
        x, y = setup.sensor.film_ray_points(position, u)
        omega = dr.normalize(y - x)
        n_dot_omega = dr.dot(omega, mi.Vector3f(*normal))
        shift = float(np.dot(normal, dc))
        v_a = dr.dot(omega, mi.Vector3f(*e_a)) * shift / n_dot_omega - float(np.dot(dc, e_a))
        v_b = dr.dot(omega, mi.Vector3f(*e_b)) * shift / n_dot_omega - float(np.dot(dc, e_b))
        v_col = v_a * (sign * w / film.width)          # px per unit of the key
        v_row = -v_b * (sign * h / film.height)
        flux = irradiance * dr.select(mi.Bool(vertical), v_col, v_row) * (total / samples)
        flux = np.asarray(dr.select(dr.isfinite(flux), flux, 0.0), np.float64)
    out = np.zeros(h * w)
    # a vertical line at column i: the pixel to its left (i - 1) loses what crosses to the right (i) gains; a
    # horizontal line at row j: the pixel above (j - 1) loses what crosses down (j) gains
    gain_col = line_col
    gain_row = line_row
    lose_col = np.where(vertical, line_col - 1, line_col)
    lose_row = np.where(vertical, line_row, line_row - 1)
    for c_idx, r_idx, factor in ((gain_col, gain_row, 1.0), (lose_col, lose_row, -1.0)):
        inside = (c_idx >= 0) & (c_idx < w) & (r_idx >= 0) & (r_idx < h)
        out += np.bincount((r_idx * w + c_idx)[inside], weights=factor * flux[inside], minlength=w * h)
    return out.reshape(h, w)


def _edge_samples(setup, n: int) -> int:
    return max(1, int(EDGE_SAMPLE_RATIO * n * setup.pixels[0] * setup.pixels[1]))


def _passes(pixels: int, spp: int) -> list[int]:
    """Samples per pixel of each differentiated pass (at most :data:`GRADIENT_SAMPLES_PER_PASS` samples)."""
    per_pass = max(1, GRADIENT_SAMPLES_PER_PASS // max(1, pixels))
    full, rest = divmod(spp, per_pass)
    return [per_pass] * full + ([rest] if rest else [])


def _pass_seed(seed: int, index: int, stream: int = 0) -> int:
    return (seed * 1_000_003 + index * 7_919 + stream * 104_729) % (2**32)


def _image(setup, data: np.ndarray, info: dict, metadata: dict) -> Image:
    u, v = setup.model.film.pixel_centres()
    return Image(data=data.astype(np.float32), channels=("Y",), u=u / MM, v=v / MM, metadata=metadata, info=info)


def _load(scene):

    return scene if isinstance(scene, Scene) else load_scene(scene)


def primal(scene, *, spp=None, seed=None, setup=None) -> np.ndarray:
    """The film (H x W, float64) that :func:`gradient` differentiates, rendered with the same passes and seeds:
    the reference its derivatives are checked against by finite differences (common random numbers).
    ``setup``: a loaded :class:`GradientSetup` instead of ``scene`` (its spp and seed)."""
    setup = setup or GradientSetup(_load(scene), [], spp, seed)
    setup.attach(None)
    total = None
    for index, n in enumerate(setup.passes):
        film = setup.film(setup.integrator.render(setup.mi_scene, setup.sensor, _pass_seed(setup.seed, index), n))
        total = film * n if total is None else total + film * n
    return total / setup.spp


def gradient(scene, parameters, *, spp=None, seed=None, loss=None, boundary=True):
    """Derivatives of a render with respect to scene-file keys.

    Parameters
    ----------
    scene : Scene or str or Path
        A scene as :func:`imageform.load_scene` gives it, or a scene file.
    parameters : list of str
        Keys named as sweeps name them (``"camera.image_distance"``, ``"objects.0.center.2"``); the valid ones
        are :func:`differentiable_keys` (refused in one line before any work otherwise).
    spp, seed : int, optional
        Samples per pixel and seed (default: the scene's ``render.spp`` and ``render.seed``).
    loss : callable, optional
        ``loss(image) -> dr scalar`` of the film's Y (a ``mi.TensorXf`` of shape H x W x 1).
    boundary : bool
        Add the edge term of the scene's polygon edges (:func:`edge_term`; pinhole, thin and thick lens cameras).
        ``False`` gives plain automatic differentiation of the integrand, biased where an edge moves.

    Returns
    -------
    dict or tuple
        Without ``loss``: ``{name: Image}`` of d(Y)/d(key) per unit of the key as the file gives it (mm,
        degrees, or none for an f-number), forward mode, one pass per key; ``image.info`` holds the seconds and
        the passes. With ``loss``: ``(value, {name: float})``, reverse mode (the loss of the rendered image and
        its derivative per unit of each key).

    Examples
    --------
    >>> import imageform as imf                                     # doctest: +SKIP
    >>> g = imf.gradient("scenes/example1.toml", ["camera.image_distance"], spp=4)   # doctest: +SKIP
    """

    scene = _load(scene)
    names = _check_parameters(scene, parameters)
    if not isinstance(boundary, bool):
        raise ValueError(f"boundary = {boundary!r} is invalid: must be true or false")
    if loss is not None and not callable(loss):
        raise ValueError(f"loss = {loss!r} is invalid: must be a function image -> Dr.Jit scalar")
    setup = GradientSetup(scene, names, spp, seed)
    base_meta = {"imageform:scene": scene.source, "imageform:variant": setup.variant,
                 "imageform:spp": int(setup.spp), "imageform:seed": int(setup.seed),
                 "imageform:integrator": INTEGRATOR_PLUGIN}
    if loss is None:
        out = {}
        for name, (film, seconds, _) in forward_films(setup, names, boundary).items():
            info = {"seconds": seconds, "passes": len(setup.passes), "key": name}
            out[name] = _image(setup, film, info, {**base_meta, "imageform:gradient": name})
        return out
    return reverse(setup, names, loss, boundary)


def forward_films(setup, names, boundary=True) -> dict:
    """Forward mode on a loaded :class:`GradientSetup`: ``{name: (film H x W, seconds, edge film)}``, the film
    the derivative (with the edge term when ``boundary``), the edge film that term alone (zeros without)."""
    import drjit as dr

    out = {}
    for name in names:
        start = time.perf_counter()
        total = None
        edges = np.zeros(setup.pixels[::-1])
        if setup.model.kind in FLUX_CAMERAS and is_film_key(setup, name):
            for index, n in enumerate(setup.passes):
                film = film_flux_term(setup, name, FLUX_SAMPLE_RATIO * n * setup.pixels[0] * setup.pixels[1],
                                      _pass_seed(setup.seed, index, stream=4))
                total = film * n if total is None else total + film * n
            out[name] = (total / setup.spp, time.perf_counter() - start, edges)
            continue
        for index, n in enumerate(setup.passes):
            thetas = setup.thetas([name])
            setup.attach(thetas)
            dr.set_grad(thetas[name], 1.0)
            # d theta = 1 pushed into the sensor's and the shapes' numbers first (Mitsuba's forward-mode
            # pattern): the render's own traversal then starts from them
            dr.forward(thetas[name], dr.ADFlag.ClearEdges)
            try:
                grad = setup.integrator.render_forward(setup.mi_scene, list(thetas.values()), setup.sensor,
                                                       _pass_seed(setup.seed, index), n)
                film = setup.film(grad)
            except RuntimeError as error:        # the integrand does not depend on the key (only edges move)
                if "does not depend on the input" not in str(error):
                    raise
                film = np.zeros(setup.pixels[::-1])
            if boundary:
                edge = edge_term(setup, [name], _edge_samples(setup, n), _pass_seed(setup.seed, index, stream=2))[name]
                film = film + edge
                edges = edges + edge * (n / setup.spp)
            total = film * n if total is None else total + film * n
        setup.attach(None)
        out[name] = (total / setup.spp, time.perf_counter() - start, edges)
    return out


REVERSE_BY_FORWARD_KEYS = 1
"""Up to this many keys, :func:`reverse` contracts the loss's image gradient with forward-mode derivative films
instead of running Mitsuba's backward pass (the same derivative, cheaper for one key)."""


def reverse(setup, names, loss, boundary=True):
    """Reverse mode on a loaded :class:`GradientSetup`: ``(loss value, {name: dloss/dkey})``. The primal image,
    the loss's image gradient, then one backward pass per sample pass (for up to :data:`REVERSE_BY_FORWARD_KEYS`
    keys: the image gradient times forward-mode films); the gradient passes use their own seeds (for a
    nonlinear loss, dL/dI and dI/dtheta from independent samples: no correlation bias)."""
    import drjit as dr

    mi = setup.mi
    image = primal(None, setup=setup)
    tensor = mi.TensorXf(image[..., None].astype(np.float32))
    dr.enable_grad(tensor)
    value = loss(tensor)
    if not dr.is_array_v(value) or dr.width(value) != 1 or not dr.grad_enabled(value):
        raise ValueError(f"loss returned {type(value).__name__} of width {dr.width(value)}: it must return a "
                         "Dr.Jit scalar computed from the image it is given (e.g. dr.mean(image, axis=None))")
    dr.backward(value)
    grad_image = dr.grad(tensor)
    value = float(np.asarray(dr.detach(value)).ravel()[0])
    # few keys, and film keys of the cameras whose film moves are differentiated by the flux of landing points:
    # the image gradient contracted with forward-mode derivative films (their own seeds), which for one key costs
    # less than Mitsuba's backward pass (measured: 2 renders a key against 5)
    by_film = [n for n in names if len(names) <= REVERSE_BY_FORWARD_KEYS
               or (setup.model.kind in FLUX_CAMERAS and is_film_key(setup, n))]
    sums = dict.fromkeys(names, 0.0)
    if by_film:
        seed = setup.seed
        setup.seed = _pass_seed(seed, 0, stream=1)
        films = forward_films(setup, by_film, boundary)
        setup.seed = seed
        weights = np.asarray(grad_image, np.float64)[..., 0]
        sums.update({name: float(np.sum(weights * films[name][0])) for name in by_film})
    names = [n for n in names if n not in by_film]
    if not names:
        return value, sums
    for index, n in enumerate(setup.passes):
        thetas = setup.thetas(names)
        setup.attach(thetas)
        setup.integrator.render_backward(setup.mi_scene, list(thetas.values()), grad_image * (n / setup.spp),
                                         setup.sensor, _pass_seed(setup.seed, index, stream=1), n)
        for name in names:
            sums[name] += float(np.asarray(dr.grad(thetas[name])).ravel()[0])
        setup.attach(None)
        if boundary:
            weights = np.asarray(grad_image, np.float64)[..., 0] * (n / setup.spp)
            edges = edge_term(setup, names, _edge_samples(setup, n), _pass_seed(setup.seed, index, stream=3))
            for name in names:
                sums[name] += float(np.sum(weights * edges[name]))
    setup.attach(None)
    return value, sums
