"""
The film-plane irradiance sensor: the base of imageform's camera plugins
=======================================================================

:class:`FilmSensor` traces every physical camera of :mod:`imageform.cameras.model` made of ideal elements
(pinhole, thin lens, thick lens, compound lens) in both directions of transport; the real ``lens`` camera
(:mod:`~imageform.cameras.plugins.lens`) derives from it. It is not registered itself: its subclasses are, one
per file (:mod:`~imageform.cameras.plugins.pinhole` ...), as Mitsuba's Python plugins are.

Mitsuba's protocol
------------------
- the constructor reads the ``Properties`` through a *reader* (:func:`imageform.cameras.sensors.si_properties`
  for the SI plugins, :mod:`imageform.mitsuba`'s for the plain ones in mm) into a camera model;
- ``traverse(callback)`` exposes ``to_world`` (not differentiable) and the camera's parameters
  (:func:`imageform.cameras.sensors.camera_parameters`, in the plugin's units), each a ``mi.Float`` made opaque
  (``dr.make_opaque``: a new value does not recompile the kernels), ``mi.ParamFlags.Differentiable``;
- ``parameters_changed(keys)`` rebuilds the model from the new values (validated: a value out of range fails
  with one line naming it) and the kernel's numbers from it. Where a parameter carries a gradient, the kernel's
  numbers (:func:`~imageform.cameras.sensors.kernel_parameters`) are attached to it by their tangent
  (:func:`~imageform.cameras.sensors.kernel_tangent`): ``value + (p - detach(p)) dvalue/dp``, so that
  ``mi.traverse``, ``dr.forward`` / ``dr.backward`` and ``mi.ad.Adam`` reach the camera. The aperture point stays
  ``radius * (unit-disk sample)``: the disk maps onto the aperture, so a changing radius needs no rim term;
  element rims other than the sampled one are masks (their motion is not differentiated).

Measurement
-----------
A pixel ``j`` measures the film irradiance averaged over its area::

    I_j = (1/A_pix) int_{pixel j} dA(x) int_{rear element} dA(y)  L(x <- y) cos(th_x) cos(th_y) / |x - y|^2

with ``th_x`` the angle of the ray ``x -> y`` to the film normal and ``th_y`` its angle to the
element's axis. Radiance ``L`` is carried unchanged through ideal lenses.

**Camera tracing** (``sample_ray``): ``x`` uniform in the pixel (the integrator's position
sample), ``y`` uniform on the rear element by area (``pdf = 1/A_rear``), so the
Monte Carlo weight is ``A_rear cos(th_x) cos(th_y) / |x - y|^2``. On an untilted film
``th_x = th_y = th`` and ``|x - y| = S_I / cos(th)``, so a small aperture gives
``A cos^4(th) / S_I^2``: the cos^4 law emerges, it is never applied. The ray is then
traced through the elements to the scene, and rays outside any clear aperture get
weight 0 (vignetting).

**Light tracing** (``sample_direction``, for ``ptracer``): a scene point ``p`` is connected
through a point ``y_0`` sampled uniformly on the *front* element, the ray is traced
through the elements to the film, and its pixel is returned in ``ds.uv``. The same
``I_j`` written over scene points needs the Jacobian between the two ray
parametrisations. Each paraxial transfer and thin lens is a unit-determinant map of
(height, slope) per axis, so ``d^2h_rear d^2t_film = d^2h_front d^2t_scene``; and the
projected solid-angle measure is ``cos(th) dw dA = cos^4(th) d^2t d^2h``. Hence

    cos(th_y) dw_film dA(y_rear) = (cos^4 th_film / cos^4 th_scene) cos(th_s) dw_scene dA(y_0)

and the sensor's importance per unit scene-side throughput is
``J / A_pix`` with ``J = cos^4(th_film)/cos^4(th_scene)`` (1 for the pinhole). The
returned weight is ``J cos(th_s) / |p - y_0|^2 * A_front / A_film`` (``ptracer`` splats
``W x H x spp`` paths with ``sample_scale = 1/spp``, which turns ``1/A_film`` into
``1/A_pix``). The foreshortening at ``p`` is Mitsuba's (BSDF or emitter cosine).

The ideal pinhole (``aperture_diameter = 0``) is the explicit limit: ``y = 0``, no
aperture area factor (pixels hold irradiance per unit hole area), a delta
position in light tracing.

References
----------
:cite:`Veach1997` E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*,
PhD thesis, Stanford (1997), ch. 4 (importance, measurement equation).
:cite:`Pharr2023` M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 4th ed.,
sec. 5.4 (the camera measurement equation, cos^4 weighting).

References
----------
:cite:`Veach1997` E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*,
PhD thesis, Stanford (1997), ch. 4 (importance, measurement equation).
:cite:`Pharr2023` M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 4th ed.,
sec. 5.4 (the camera measurement equation, cos^4 weighting).
:cite:`Jakob2022` W. Jakob et al., *Mitsuba 3 renderer* (2022): the plugin protocol (``traverse``,
``parameters_changed``, ``mi.register_sensor``), as ``src/sensors/thinlens.cpp`` and
``python/ad/integrators`` follow it.
"""

from __future__ import annotations

import functools
import math

import drjit as dr
import mitsuba as mi
import numpy as np

from ...optics.diffraction import fraunhofer_angle_quantiles
from ..sensors import CameraProperties, camera_parameters, kernel_parameters, kernel_tangent, model_with, si_properties

__all__ = ["FilmSensor", "VARIANT", "fraunhofer_table"]

VARIANT = mi.variant()
"""The Mitsuba variant this module's classes were built for (:func:`imageform.cameras.plugins.load` imports the
plugin modules again for another)."""


@functools.lru_cache(maxsize=1)
def fraunhofer_table() -> np.ndarray:
    """The Airy pattern's angle quantiles (float32), computed once per process."""
    table, _ = fraunhofer_angle_quantiles()
    return np.asarray(table, np.float32)


class FilmSensor(mi.Sensor):
    """Film-plane irradiance sensor (see the module docstring for the estimator and the protocol).

    ``reader(kind, props, pixels) -> CameraProperties`` parses the properties (default: the SI plugins')."""

    KIND = ""
    """The camera type (:data:`imageform.cameras.CAMERA_TYPES`); each registered subclass sets it."""

    def __init__(self, props, reader=None):
        mi.Sensor.__init__(self, props)
        self.m_needs_sample_3 = True  # the aperture sample
        size = self.m_film.size()
        setup: CameraProperties = (reader or si_properties)(self.KIND, props, (int(size[0]), int(size[1])))
        self._setup = setup
        self.model = setup.model
        self._parameters = {}
        self._tangents = {}
        self._set_parameters()
        self.update()

    # ---------------------------------------------------------------- parameters
    def _unit(self, dimension: str) -> float:
        """SI per unit of a traversed parameter of ``dimension``."""
        if dimension == "angle":
            return self._setup.angle_unit
        length = self._setup.length_unit
        return length if dimension == "length" else 1.0 / length

    def _set_parameters(self):
        """The traversed parameters from the model: opaque ``mi.Float`` in the plugin's units."""
        self._dimensions = {}
        for name, (value, dimension) in camera_parameters(self.model).items():
            self._dimensions[name] = dimension
            self._parameters[name] = dr.opaque(mi.Float, value / self._unit(dimension))

    def traverse(self, callback):
        mi.Sensor.traverse(self, callback)
        callback.put("to_world", self.m_to_world, mi.ParamFlags.NonDifferentiable)
        for name, value in self._parameters.items():
            fixed = self._ideal and name == "aperture_diameter"      # the ideal pinhole's limit is not varied
            callback.put(name, value, mi.ParamFlags.NonDifferentiable if fixed else mi.ParamFlags.Differentiable)

    def parameters_changed(self, keys):
        mi.Sensor.parameters_changed(self, keys)
        current = camera_parameters(self.model)
        values = {}
        for name, value in self._parameters.items():
            dr.make_opaque(value)
            unit = self._unit(self._dimensions[name])
            width = dr.width(value)
            if width != 1:
                shown = ", ".join(f"{x:.6g}" for x in np.asarray(dr.detach(value)).ravel()[:4])
                self._restore(current)
                raise ValueError(f"{self._plugin_name()}: {name} = [{shown}{', ...' if width > 4 else ''}] holds "
                                 f"{width} values: it must be one number")
            stored = float(dr.detach(value)[0])
            # the traversed value is a float32: the model keeps its own (float64) value until the float32 changes
            if np.float32(stored) != np.float32(current[name][0] / unit if name in current else 0.0):
                values[name] = stored * unit
        if values:
            try:
                self.model = model_with(self.model, values)
            except ValueError as error:
                self._restore(current)
                raise ValueError(self._refusal(values, error)) from None
            self._tangents = {}
        self.update()
        attached = [name for name, value in self._parameters.items() if dr.grad_enabled(value)]
        if attached:
            self._attach(attached)

    def _plugin_name(self) -> str:
        """The plugin's name, as its properties' description starts with it (``imageform_thin_lens``)."""
        return self._setup.description.split("[", 1)[0]

    def _restore(self, current):
        """The traversed values set back to the model's (``current``: :func:`camera_parameters` of it): a refused
        update leaves the camera, and what ``mi.traverse`` reads of it, as it was."""
        for name, value in self._parameters.items():
            if name in current:
                mi.set_property(value, dr.opaque(mi.Float, current[name][0] / self._unit(self._dimensions[name])))
                dr.make_opaque(value)

    def _refusal(self, values, error) -> str:
        """The model's one-line refusal of new parameter values, in the plugin's units and named by its plugin: the
        model checks SI values, ``aperture_diameter = -0.001 is out of range ...`` reads
        ``imageform_thin_lens: aperture_diameter = -1 is out of range ...`` for a plugin in mm."""
        text = str(error)
        for name, si in values.items():
            if text.startswith(f"{name} = "):
                rest = text[len(f"{name} = "):].split(" ", 1)
                text = f"{name} = {si / self._unit(self._dimensions[name]):.6g} {rest[1] if len(rest) > 1 else ''}"
                break
        return f"{self._plugin_name()}: {text.rstrip()}"

    def kernel_tangent(self, name: str) -> dict:
        """d(kernel numbers)/d(parameter ``name``), per unit of the traversed parameter
        (:func:`imageform.cameras.sensors.kernel_tangent`, cached until the model changes)."""
        if name not in self._tangents:
            scale = self._unit(self._dimensions[name])
            self._tangents[name] = {k: v * scale for k, v in kernel_tangent(self.model, name).items()}
        return self._tangents[name]

    def _attached(self, names, base, key, index):
        """``base[key][index]`` attached to the parameters ``names``: ``value + sum (p - detach(p)) dvalue/dp``."""
        # opaque: an optimisation that changes the values each step does not recompile the kernels
        value = dr.opaque(mi.Float, float(base[key][index]))
        for name in names:
            step = float(self.kernel_tangent(name)[key][index])
            if step != 0.0:
                p = self._parameters[name]
                value = value + (p - dr.detach(p)) * dr.opaque(mi.Float, step)
        return value

    def _attach(self, names):
        """The kernel's numbers attached to the differentiable parameters ``names`` (see the module docstring)."""
        base = kernel_parameters(self.model)
        self._centre = mi.Point3f(*(self._attached(names, base, "centre", i) for i in range(3)))
        self._e_a = mi.Vector3f(*(self._attached(names, base, "e_a", i) for i in range(3)))
        self._e_b = mi.Vector3f(*(self._attached(names, base, "e_b", i) for i in range(3)))
        self._normal = mi.Vector3f(*(self._attached(names, base, "normal", i) for i in range(3)))
        self._elements = [tuple(self._attached(names, base, "elements", (k, j)) for j in range(4))
                          for k in range(len(base["elements"]))]

    # ---------------------------------------------------------------- derived data
    def _update_film(self):
        """The film's frame, size and pixels and the pose, as the kernels use them (every camera).

        A ``to_world`` with a scale (``M M^T != I`` beyond 1e-3, Mitsuba's ``Transform::has_scale``) is
        refused, as Mitsuba's ``thinlens`` refuses it: the film area, pixel area and aperture area that
        normalise the estimate are those of the model, in metres, and a scaled pose would stretch rays
        away from them (silently wrong irradiance). The camera frame is mapped to the world by ``to_world``,
        times ``diag(-s, s, s)`` (``s`` scene units per metre) for a mirrored plugin (:mod:`imageform.mitsuba`).
        """
        matrix = np.array(self.m_to_world.matrix, dtype=np.float64).reshape(4, 4)
        if not np.all(np.isfinite(matrix)):
            raise ValueError(f"{self._plugin_name()}: to_world is not finite (NaN or inf in the transform): the "
                             "pose must be a finite rigid transform")
        if dr.any(self.m_to_world.has_scale()):
            scales = ", ".join(f"{x:.6g}" for x in np.linalg.norm(matrix[:3, :3], axis=0))
            raise ValueError(f"{self._plugin_name()}: to_world has scale factors (column lengths {scales}): it "
                             "must be a rigid transform (rotation, translation, reflection); a scaled pose breaks "
                             "the film-area normalisation of the physical cameras")
        model = self.model
        centre, e_a, e_b, normal = model.film_frame()
        self._centre = mi.ScalarPoint3f(*centre)
        self._e_a = mi.ScalarVector3f(*e_a)
        self._e_b = mi.ScalarVector3f(*e_b)
        self._normal = mi.ScalarVector3f(*normal)
        self._readout_sign = model.film.readout_sign
        self._film_size = (float(model.film.width), float(model.film.height))
        self._pixels = model.film.pixels
        self._film_area = model.film.area
        self._ideal = model.ideal
        setup = self._setup
        if setup.mirrored or setup.metres_per_unit != 1.0:
            scale = 1.0 / setup.metres_per_unit               # scene units per metre
            mirror = -scale if setup.mirrored else scale
            self._world_from_camera = type(self.m_to_world)(matrix @ np.diag([mirror, scale, scale, 1.0]))
            self._inverse_area_scale = setup.metres_per_unit ** 2   # m^-2 -> scene unit^-2
        else:
            self._world_from_camera = self.m_to_world
            self._inverse_area_scale = 1.0
        return centre, e_a, e_b, normal

    def update(self):
        """Precompute everything the kernels need from the model (one place)."""
        model = self.model
        self._update_film()
        self._elements = [(float(e.z_front), float(e.z_back), float(e.power), float(e.radius))
                          for e in model.elements]
        # diffraction: a deflection at the aperture stop drawn from its Fraunhofer pattern
        self._diffraction = bool(model.diffraction)
        if self._diffraction:
            self._set_diffraction(model.aperture_stop(), 2.0 * float(model.elements[model.aperture_stop()].radius))

    def _set_diffraction(self, stop: int, diameter: float):
        table = fraunhofer_table()
        self._quantiles = mi.Float(table)
        self._quantile_count = len(table) - 1
        self._stop = stop
        self._stop_diameter = diameter
        self._wavelength_nm = float(self.model.wavelength) * 1e9

    # ---------------------------------------------------------------- geometry helpers
    def _film_point(self, position_sample):
        """Camera-frame film point for a position sample in [0,1]^2 (x: columns, y: rows from the top)."""
        width, height = self._film_size
        s = self._readout_sign
        # readout offsets from the film centre, then upright offsets (a, b)
        a = s * (position_sample.x - 0.5) * width
        b = s * (0.5 - position_sample.y) * height
        return mi.Point3f(self._centre) + self._e_a * a + self._e_b * b

    def _pixel_of(self, q, e_a, e_b, valid):
        """The pixel coordinates ``(col, row)`` of a film point ``q`` (relative to the film centre, in the frame of
        the film axes ``e_a``, ``e_b``), and ``valid`` cleared off the film: the inverse of :meth:`_film_point`."""
        a = dr.dot(q, e_a)
        b = dr.dot(q, e_b)
        s = self._readout_sign
        width, height = self._film_size
        col = (s * a / width + 0.5) * self._pixels[0]
        row = (0.5 - s * b / height) * self._pixels[1]
        valid &= (col >= 0) & (col < self._pixels[0]) & (row >= 0) & (row < self._pixels[1])
        return mi.Point2f(col, row), valid

    def _camera_from_world(self):
        return self._world_from_camera.inverse()

    def film_ray_points(self, position_sample, aperture_sample):
        """The two camera-frame points that set a camera ray's film-side segment, as ``sample_ray`` draws them
        from the same samples: the film point ``x`` and the point ``y`` on the last element (the ``lens``
        camera: on its rear sampling plane). Used by :mod:`imageform.scene.gradient` to move a ray's landing
        point with the film."""
        _, z_b, _, radius = self._elements[-1]
        r, _ = self._aperture_point(radius, aperture_sample)
        return self._film_point(position_sample), mi.Point3f(r.x, r.y, z_b)

    def _aperture_point(self, radius, sample):
        """A point uniform by area on an element's disk, and the disk's area (1 for the ideal pinhole,
        whose pixels hold irradiance per unit hole area)."""
        if self._ideal:
            return mi.Point2f(0.0, 0.0), 1.0
        return radius * mi.warp.square_to_uniform_disk_concentric(sample), math.pi * radius**2

    @staticmethod
    def _transfer(h, t, power, film_wards):
        """The thin element's ray transfer (Notes eq. 11): the slope ``t = dr/dz`` changes by ``-h / f`` for a ray
        towards the scene (``+z``), by ``+h / f`` traversed towards the film (the same map inverted)."""
        return t + h * power if film_wards else t - h * power

    # ---------------------------------------------------------------- diffraction
    def _deflection(self, seed_a, seed_b, wavelengths):
        """A slope deflection drawn from the aperture stop's Fraunhofer pattern (Airy): ``|delta| =
        sin(theta) = v lambda / (pi D)``, ``v`` from the inverse of the Airy encircled energy
        (optics.diffraction.fraunhofer_angle_quantiles), azimuth uniform. The two uniforms come from the TEA
        hash (``mi.sample_tea_float32``) of the ray's own sample bits (the sampler has no further dimensions for
        a sensor).

        Returns ``(delta, spectral_weight)``: spectral variants deflect by their first wavelength
        ("hero") and carry the others with weight 0 (the first with weight n), so each wavelength is
        diffracted on its own; mono and rgb variants use ``camera.wavelength``."""
        bits_a = dr.reinterpret_array(mi.UInt32, seed_a.x) ^ (dr.reinterpret_array(mi.UInt32, seed_a.y) * 0x9E3779B9)
        bits_b = dr.reinterpret_array(mi.UInt32, mi.Float(seed_b))
        u1 = mi.sample_tea_float32(bits_a, bits_b)
        u2 = mi.sample_tea_float32(bits_b, bits_a)
        f = u1 * self._quantile_count
        i = dr.minimum(mi.UInt32(dr.floor(f)), self._quantile_count - 1)
        t = f - mi.Float(i)
        v = dr.lerp(dr.gather(mi.Float, self._quantiles, i), dr.gather(mi.Float, self._quantiles, i + 1), t)
        if mi.is_spectral:
            lam = wavelengths[0]
            n = dr.size_v(mi.UnpolarizedSpectrum)
            weights = mi.UnpolarizedSpectrum(0.0)
            weights[0] = float(n)
            spectral = mi.Spectrum(weights)
        else:
            lam = mi.Float(self._wavelength_nm)
            spectral = mi.Spectrum(1.0)
        sin_theta = v * lam * 1e-9 / (math.pi * self._stop_diameter)
        phi = 2.0 * math.pi * u2
        return mi.Vector2f(sin_theta * dr.cos(phi), sin_theta * dr.sin(phi)), spectral

    # ---------------------------------------------------------------- camera tracing
    def sample_ray(self, time, sample1, sample2, sample3, active=True):
        wavelengths, wav_weight = self.sample_wavelengths(dr.zeros(mi.SurfaceInteraction3f), sample1, active)
        x = self._film_point(sample2)
        _, z_b, _, radius = self._elements[-1]
        r, area = self._aperture_point(radius, sample3)
        # film-side segment x -> y (y on the last element's back plane)
        seg = mi.Vector3f(r.x - x.x, r.y - x.y, z_b - x.z)
        dist2 = dr.squared_norm(seg)
        inv_dist = dr.rsqrt(dist2)
        cos_film = dr.abs(dr.dot(seg, self._normal)) * inv_dist
        cos_axis = seg.z * inv_dist
        weight = area * cos_film * cos_axis / dist2
        valid = active & (seg.z > 0)
        # trace through the elements towards the scene: slope t = dr/dz (rays move to +z)
        t = mi.Vector2f(seg.x, seg.y) / seg.z
        h = mi.Vector2f(r.x, r.y)
        spectral = mi.Spectrum(1.0)
        for k in range(len(self._elements) - 1, -1, -1):
            zk_front, _, power_k, _ = self._elements[k]
            t = self._transfer(h, t, power_k, film_wards=False)
            if self._diffraction and k == self._stop:
                delta, spectral = self._deflection(sample3, sample2.x, wavelengths)
                t = t + delta                            # the stop's Fraunhofer spread, scene-wards
            if k > 0:
                _, z_prev_back, _, radius_prev = self._elements[k - 1]
                h = h + t * (z_prev_back - zk_front)      # free flight to the previous element
                valid &= dr.squared_norm(h) <= radius_prev**2
        z0 = self._elements[0][0]
        origin = mi.Point3f(h.x, h.y, z0)
        direction = dr.normalize(mi.Vector3f(t.x, t.y, 1.0))
        world = self._world_from_camera
        ray = mi.Ray3f(world @ origin, world @ direction, time, wavelengths)
        if self._setup.mirrored or self._setup.metres_per_unit != 1.0:
            ray.d = dr.normalize(ray.d)
        weight = dr.select(valid, weight, 0.0)
        return ray, wav_weight * spectral * mi.Spectrum(weight)

    def sample_ray_differential(self, time, sample1, sample2, sample3, active=True):
        ray, weight = self.sample_ray(time, sample1, sample2, sample3, active)
        return mi.RayDifferential3f(ray), weight

    # ---------------------------------------------------------------- light tracing
    def _trace_to_film(self, p_cam, sample, active, wavelengths=None):
        """Connect a camera-frame point through the front element to the film.

        Returns ``(y0, uv, weight, pdf_solid_angle, valid, spectral)``. With diffraction the ray is
        deflected at the stop by a draw from its Fraunhofer pattern: the film then records the geometric
        image convolved with that pattern (the kernel integrates to 1, so the weight is unchanged).
        """
        spectral = mi.Spectrum(1.0)
        z0, _, _, radius0 = self._elements[0]
        r, area = self._aperture_point(radius0, sample)
        y0 = mi.Point3f(r.x, r.y, z0)
        seg = p_cam - y0
        dist2 = dr.squared_norm(seg)
        dist = dr.sqrt(dist2)
        valid = active & (seg.z > 0)
        t_scene = mi.Vector2f(seg.x, seg.y) / seg.z    # slope of the scene-side ray
        cos_scene = seg.z / dist
        t = mi.Vector2f(t_scene)
        h = mi.Vector2f(r.x, r.y)
        n = len(self._elements)
        for k in range(n):
            _, zk_back, power_k, _ = self._elements[k]
            t = self._transfer(h, t, power_k, film_wards=True)
            if self._diffraction and k == self._stop:
                delta, spectral = self._deflection(sample, p_cam.z, wavelengths)
                t = t + delta
            if k < n - 1:
                z_next_front, _, _, radius_next = self._elements[k + 1]
                h = h + t * (z_next_front - zk_back)
                valid &= dr.squared_norm(h) <= radius_next**2
        z_b = self._elements[-1][1]
        # film-side line Q(z) = (h + t (z - z_b), z); intersect the film plane n.(Q - C) = 0
        nrm, c = self._normal, self._centre
        denom = nrm.x * t.x + nrm.y * t.y + nrm.z
        numer = nrm.x * (c.x - h.x) + nrm.y * (c.y - h.y) + nrm.z * (c.z - z_b)
        dz = numer / denom
        valid &= (dz < 0) & (denom != 0)
        q = mi.Vector3f(h.x + t.x * dz - c.x, h.y + t.y * dz - c.y, z_b + dz - c.z)
        uv, valid = self._pixel_of(q, self._e_a, self._e_b, valid)
        cos_film2 = dr.rcp(1.0 + dr.squared_norm(t))
        cos_scene2 = cos_scene * cos_scene
        jacobian = dr.square(cos_film2 / cos_scene2)    # cos^4(th_film) / cos^4(th_scene)
        weight = jacobian * cos_scene / dist2 * (area / self._film_area)
        pdf = dist2 / (cos_scene * area) if not self._ideal else dr.full(mi.Float, 1.0, dr.width(dist2))
        return y0, uv, weight, pdf, valid, spectral

    def sample_direction(self, it, sample, active=True):
        world = self._world_from_camera
        p_cam = self._camera_from_world() @ it.p
        y0, uv, weight, pdf, valid, spectral = self._trace_to_film(p_cam, sample, active, it.wavelengths)
        ds = dr.zeros(mi.DirectionSample3f)
        ds.p = world @ y0
        ds.n = dr.normalize(world @ mi.Vector3f(0.0, 0.0, 1.0))
        ds.uv = uv
        ds.time = it.time
        d = ds.p - it.p
        ds.dist = dr.norm(d)
        ds.d = d / ds.dist
        ds.delta = mi.Bool(self._ideal)
        ds.pdf = dr.select(valid, pdf, 0.0)
        return self._scaled_direction(ds, spectral * mi.Spectrum(dr.select(valid, weight, 0.0)))

    def _scaled_direction(self, ds, weight):
        """A direction sample's weight in scene units (light tracing's importance is per unit area)."""
        if self._inverse_area_scale != 1.0:
            weight = weight * self._inverse_area_scale
        return ds, weight

    def _area_scaled(self, value):
        return value * self._inverse_area_scale if self._inverse_area_scale != 1.0 else value

    def pdf_direction(self, it, ds, active=True):
        if self._ideal:
            return dr.zeros(mi.Float, dr.width(ds.dist))
        area = math.pi * self._elements[0][3] ** 2
        cos_scene = dr.abs(dr.dot(ds.d, ds.n))
        return self._area_scaled(dr.select(active & (cos_scene > 0), ds.dist * ds.dist / (cos_scene * area), 0.0))

    def eval_direction(self, it, ds, active=True):
        # Importance times the geometry term for a given connection (used by no Mitsuba
        # integrator we support); recomputed by tracing the connection again.
        p_cam = self._camera_from_world() @ it.p
        y0_cam = self._camera_from_world() @ ds.p
        radius0 = max(self._elements[0][3], 1e-300)
        sample = mi.warp.uniform_disk_to_square_concentric(mi.Point2f(y0_cam.x, y0_cam.y) / radius0)
        _, _, weight, pdf, valid, spectral = self._trace_to_film(p_cam, sample, active, it.wavelengths)
        return self._area_scaled(spectral * mi.Spectrum(dr.select(valid, weight / pdf, 0.0)))

    def sample_position(self, time, sample, active=True):
        z0, _, _, radius0 = self._elements[0]
        r = radius0 * mi.warp.square_to_uniform_disk_concentric(sample)
        ps = dr.zeros(mi.PositionSample3f)
        ps.p = self._world_from_camera @ mi.Point3f(r.x, r.y, z0)
        ps.n = dr.normalize(self._world_from_camera @ mi.Vector3f(0.0, 0.0, 1.0))
        ps.time = time
        ps.delta = mi.Bool(self._ideal)
        ps.pdf = 1.0 if self._ideal else 1.0 / (math.pi * radius0**2)
        if not self._ideal:                          # a delta position keeps its unit pdf
            ps.pdf = self._area_scaled(ps.pdf)
        return ps, mi.Float(1.0)

    def pdf_position(self, ps, active=True):
        radius0 = self._elements[0][3]
        return self._area_scaled(mi.Float(0.0 if self._ideal else 1.0 / (math.pi * radius0**2)))

    def eval(self, si, active=True):
        return dr.zeros(mi.Spectrum)  # the sensor is not part of the scene geometry

    def bbox(self):
        p = self.m_to_world.translation() if hasattr(self.m_to_world, "translation") else mi.ScalarPoint3f(0)
        return mi.ScalarBoundingBox3f(mi.ScalarPoint3f(p), mi.ScalarPoint3f(p))

    def to_string(self):
        return self._setup.description
