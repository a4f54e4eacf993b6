"""
``imageform_si_lens``: the real lens camera, refracting surfaces in Dr.Jit
=========================================================================

==========================  ===========  ========  ==========================================================
parameter                   type         default   meaning
==========================  ===========  ========  ==========================================================
``prescription``            string       required  the lens as JSON (:meth:`~imageform.optics.lens.Prescription.
                                                   to_json`: surfaces front first, media, ``stop_blades``,
                                                   ``fresnel``)
``image_distance``          float (m)    required  film behind the last vertex (traversed)
``stop_diameter``           float (m)              the stop's diameter (traversed: it scales the paraxial exit
                                                   pupil the rear-plane sample is held on; its rim is a mask)
``surfaces.K.curvature``    float (1/m)            curved surface K's vertex curvature, front first (traversed)
``surfaces.K.thickness``    float (m)              surface K's distance to the next vertex (traversed)
``film_width`` ...          as every imageform camera (:mod:`~imageform.cameras.plugins.thin_lens`): the film's
                            size, shift and tilt (traversed), ``readout``, ``diffraction``, ``wavelength``,
                            ``to_world``, ``film``, ``sampler``
==========================  ===========  ========  ==========================================================

``parameters_changed`` checks the traversed values as a prescription's are (one number each; every surface
valid under its clear aperture, the stop within the rims: otherwise one line naming the parameter, and the lens
is kept), then rebuilds the prescription from them and with it the kernel's surface
data, the exit-pupil sampling region and the index tables; a differentiable surface parameter attaches the kernel
surfaces' curvatures and vertices, the rear sampling plane and the paraxial exit pupil to it. The plain Mitsuba
plugin ``imageform_lens`` (mm, ``unit``, a prescription file) is this class with :mod:`imageform.mitsuba`'s
reader.

Examples
--------
>>> import mitsuba as mi
>>> import imageform.mitsuba as plain
>>> from imageform.resources import scenes_folder
>>> from imageform.variants import select_variant
>>> mi.set_variant(select_variant("mono"))
>>> _ = plain.register()
>>> sensor = mi.load_dict({"type": "imageform_lens", "unit": 1000.0,
...                        "prescription": str(scenes_folder() / "lenses" / "achromat100.toml"),
...                        "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0,
...                        "film": {"type": "hdrfilm", "width": 16, "height": 16, "pixel_format": "luminance",
...                                 "rfilter": {"type": "box"}}})
>>> params = mi.traverse(sensor)
>>> sorted(k for k in params.keys() if k.startswith("surfaces."))[:3]    # surface 0, the stop, is flat
['surfaces.0.thickness', 'surfaces.1.curvature', 'surfaces.1.thickness']
>>> before = sensor.model.prescription.vertices[-1]
>>> params["surfaces.1.thickness"] = params["surfaces.1.thickness"] + 0.5     # mm
>>> _ = params.update()
>>> round(float(sensor.model.prescription.vertices[-1] - before) * 1e3, 4)   # m -> mm
0.5
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

from ...optics.glass import TABLE_WAVELENGTHS_NM
from ...optics.lens.kernel import eta_ratios, parametrised_surfaces, surface_eta_ratios
from ...optics.lens.surfaces import EvenAsphere, trace
from ..lens_sensor import camera_region, rear_point, trace_camera_rays
from ..sensors import kernel_parameters
from .film import FilmSensor

VARIANT = mi.variant()
"""The Mitsuba variant this module's class was built for."""

__all__ = ["LensCamera"]

# the camera's index table: glass.Medium.index (the catalogue table's cubic spline, the analysis's index)
# sampled every 0.1 nm, so linear interpolation on it adds under 1e-8 (a hundredth of the 1 nm table's)
_LAM0 = float(TABLE_WAVELENGTHS_NM[0])
_STEP_NM = 0.1
_GRID_NM = _LAM0 + _STEP_NM * np.arange(int(round((float(TABLE_WAVELENGTHS_NM[-1]) - _LAM0) / _STEP_NM)) + 1)
_TABLE_SIZE = len(_GRID_NM)
_GRID_M = np.clip(_GRID_NM, _LAM0 + 1e-9, float(TABLE_WAVELENGTHS_NM[-1]) - 1e-9) * 1e-9   # inside the table


class LensCamera(FilmSensor):
    """``imageform_si_lens``: a real lens in front of the film (see the module docstring)."""

    KIND = "lens"

    def update(self):
        model = self.model
        p = model.prescription
        centre, e_a, e_b, normal = self._update_film()
        # the same frame in the lens frame (the kernels' mirror z -> -z)
        mirror = np.array([1.0, 1.0, -1.0])
        self._centre_l = mi.ScalarPoint3f(*(centre * mirror))
        self._e_a_l = mi.ScalarVector3f(*(e_a * mirror))
        self._e_b_l = mi.ScalarVector3f(*(e_b * mirror))
        self._normal_l = mi.ScalarVector3f(*(normal * mirror))
        self._lens = p
        self._normal_tuple = tuple(float(c) for c in normal * mirror)
        self._fresnel = bool(p.fresnel)
        before, after = p.media()
        media = []
        index_of = {}
        for m in list(before) + list(after):
            if m.name not in index_of:
                index_of[m.name] = len(media)
                media.append(m)
        self._media = [dict(m_before=index_of[before[k].name], m_after=index_of[s.medium.name],
                            air_before=before[k].is_air, air_after=s.medium.is_air, stop=bool(s.stop))
                       for k, s in enumerate(p.surfaces)]
        self._etas_d = {True: surface_eta_ratios(p, reverse=True), False: surface_eta_ratios(p)}
        self._spectral_lens = bool(mi.is_spectral and p.dispersive)
        if self._spectral_lens:
            self._index_table = mi.Float(np.concatenate([np.asarray(m.index(_GRID_M), np.float32)
                                                         for m in media]))
        # camera-ray sampling region on the rear plane
        self._region = camera_region(model, mi.Float)
        # light-tracing sampling on the front cap
        s0 = p.surfaces[0]
        c0 = float(s0.curvature)
        self._c0 = c0
        self._aspheric_cap = isinstance(p.kernel_surfaces[0].shape, EvenAsphere)
        self._cap_shape = p.kernel_surfaces[0].shape
        self._disk_area = math.pi * s0.semi_diameter ** 2
        if c0 == 0 or self._aspheric_cap:
            # an asphere is sampled on its projected disk (_cap_area); its rim may lie beyond its vertex
            # sphere (semi_diameter |c| > 1 is allowed for k <= -1), so the sphere cap is not computed
            self._cap_area_const = math.pi * s0.semi_diameter ** 2
            self._one_minus_cos_alpha = 0.0
        else:
            sin_a = s0.semi_diameter * abs(c0)
            self._one_minus_cos_alpha = sin_a * sin_a / (1.0 + math.sqrt(1.0 - sin_a * sin_a))
            self._cap_area_const = 2 * math.pi / (c0 * c0) * self._one_minus_cos_alpha
        self._semi0 = float(s0.semi_diameter)
        self._pupil_z = None          # set while differentiated (_attach)
        self._surfaces = None         # the kernel surfaces attached to the AD graph (_attach)
        self._rear_z = None           # the rear sampling plane attached to the AD graph (_attach)
        self._pupil_scale = None      # the exit pupil's diameter over its value (_attach)
        self._diffraction = bool(model.diffraction)
        if self._diffraction:
            self._set_diffraction(p.stop_index, float(p.stop_diameter))

    def _attach(self, names):
        """As every film sensor, and the surfaces, the rear plane and the paraxial exit pupil attached too; the
        rear-plane sample is then held on the paraxial exit pupil (:func:`~imageform.cameras.lens_sensor.
        trace_camera_rays`' ``pupil_z`` and ``pupil_scale``), so neither the film's motion nor a surface's change
        moves the stop's rim (paraxially)."""
        FilmSensor._attach(self, names)
        base = kernel_parameters(self.model)
        self._pupil_z, self._rear_z, diameter = (self._attached(names, base, "planes", j) for j in (0, 1, 2))
        self._pupil_scale = diameter / float(base["planes"][2])
        if any(np.any(self.kernel_tangent(name)["surfaces"] != 0) for name in names):
            kernel = self._lens.kernel_surfaces
            attached = [[self._attached(names, base, "surfaces", (k, j)) for j in (0, 1)] for k in range(len(kernel))]
            self._surfaces = parametrised_surfaces(
                kernel, curvatures=[c if hasattr(ks.shape, "curvature") else None
                                    for (c, _), ks in zip(attached, kernel, strict=True)],
                vertices=[z for _, z in attached])

    def film_ray_points(self, position_sample, aperture_sample):
        """As every film sensor: the film point and the rear-plane point ``sample_ray`` joins (camera
        frame)."""
        x_cam = self._film_point(position_sample)
        y, _, _ = rear_point(self._region, (x_cam.x, x_cam.y, -x_cam.z), (aperture_sample.x, aperture_sample.y))
        return x_cam, mi.Point3f(y[0], y[1], -y[2])

    # ---------------------------------------------------------------- the surfaces
    def _index(self, medium, lam_nm):
        f = dr.clip((lam_nm - _LAM0) * (1.0 / _STEP_NM), 0.0, _TABLE_SIZE - 1.000001)
        i = mi.UInt32(dr.floor(f))
        t = f - mi.Float(i)
        base_i = medium * _TABLE_SIZE
        return dr.lerp(dr.gather(mi.Float, self._index_table, base_i + i),
                       dr.gather(mi.Float, self._index_table, base_i + i + 1), t)

    def _etas(self, reverse, lam_nm):
        """``n_from / n_to`` at every surface in the direction of the trace (floats, or per ray in spectral
        variants with a dispersive lens)."""
        if not self._spectral_lens:
            return self._etas_d[reverse]
        return eta_ratios([1.0 if m["air_before"] else self._index(m["m_before"], lam_nm) for m in self._media],
                          [1.0 if m["air_after"] else self._index(m["m_after"], lam_nm) for m in self._media],
                          [m["stop"] for m in self._media], reverse=reverse)

    def _stop_deflector(self, deflect):
        """``direction -> direction`` at the stop: the diffraction deflection (slope change), or None."""
        if deflect is None:
            return None

        def at_stop(d):
            delta = deflect()
            az = dr.abs(d[2])
            n = dr.normalize(mi.Vector3f(d[0] + delta.x * az, d[1] + delta.y * az, d[2]))
            return (n.x, n.y, n.z)
        return at_stop

    def _spectral_setup(self, wavelengths):
        """Hero-wavelength weights and the hero wavelength (nm) in spectral variants."""
        if mi.is_spectral and (self._spectral_lens or self._diffraction):
            n = dr.size_v(mi.UnpolarizedSpectrum)
            weights = mi.UnpolarizedSpectrum(0.0)
            weights[0] = float(n)
            return mi.Spectrum(weights), wavelengths[0]
        return mi.Spectrum(1.0), None

    def _deflector(self, seed_a, seed_b, wavelengths):
        if not self._diffraction:
            return None
        return lambda: self._deflection(seed_a, seed_b, wavelengths)[0]

    # ---------------------------------------------------------------- camera tracing
    def sample_ray(self, time, sample1, sample2, sample3, active=True):
        wavelengths, wav_weight = self.sample_wavelengths(dr.zeros(mi.SurfaceInteraction3f), sample1, active)
        spectral, lam_nm = self._spectral_setup(wavelengths)
        x_cam = self._film_point(sample2)
        x = (x_cam.x, x_cam.y, -x_cam.z)
        deflect = self._stop_deflector(self._deflector(sample3, sample2.x, wavelengths))
        out = trace_camera_rays(self._lens, self._region, x, self._normal_tuple, (sample3.x, sample3.y),
                                self._etas(True, lam_nm), fresnel=self._fresnel, at_stop=deflect,
                                valid=mi.Bool(active), pupil_z=self._pupil_z, surfaces=self._surfaces,
                                rear_z=self._rear_z, pupil_scale=self._pupil_scale)
        p, d, valid, weight = mi.Point3f(*out.position), mi.Vector3f(*out.direction), out.valid, out.throughput
        # a ray the lens stopped carries nothing: it leaves from the front vertex along the axis with no
        # length (maxt = 0), so the integrator's scene intersection rejects it at once instead of tracing it
        origin = dr.select(valid, mi.Point3f(p.x, p.y, -p.z), mi.Point3f(0.0, 0.0, 0.0))
        direction = dr.select(valid, mi.Vector3f(d.x, d.y, -d.z), mi.Vector3f(0.0, 0.0, 1.0))
        world = self._world_from_camera
        ray = mi.Ray3f(world @ origin, world @ direction, dr.select(valid, dr.largest(mi.Float), 0.0), time,
                       wavelengths)
        if self._setup.mirrored or self._setup.metres_per_unit != 1.0:
            ray.d = dr.normalize(ray.d)
        weight = dr.select(valid, weight, 0.0)
        return ray, wav_weight * spectral * mi.Spectrum(weight)

    # ---------------------------------------------------------------- light tracing
    def _cap_area(self, normal_z):
        """``1 / pdf`` (m^2) of the front-cap sampling at a point whose unit normal has axial component
        ``normal_z``: the cap's area for a sphere or a plane (uniform by area); ``pi R^2 / |n_z|`` for an
        asphere, sampled uniformly on its projection onto the vertex plane (``dA = dA_proj / |n_z|``)."""
        if self._aspheric_cap:
            return self._disk_area / dr.maximum(dr.abs(normal_z), 1e-30)
        return self._cap_area_const

    def _cap_point(self, sample):
        """A point on the front cap (uniform by area; an asphere's uniform on its projected disk) and its unit
        normal (towards the scene: the kernel's, :meth:`imageform.optics.lens.surfaces.Sphere.normal` ...)."""
        c0 = self._c0
        shape = self._cap_shape
        if self._aspheric_cap or c0 == 0.0:
            r = self._semi0 * mi.warp.square_to_uniform_disk_concentric(sample)
            sag = shape.sag(dr.sqrt(dr.fma(r.x, r.x, r.y * r.y))) if self._aspheric_cap else 0.0
            q = mi.Point3f(r.x, r.y, sag)
        else:
            radius = 1.0 / c0
            one_minus_cos = sample.x * self._one_minus_cos_alpha
            sin_g = dr.safe_sqrt(one_minus_cos * (2.0 - one_minus_cos))
            phi = 2.0 * math.pi * sample.y
            q = mi.Point3f(abs(radius) * sin_g * dr.cos(phi), abs(radius) * sin_g * dr.sin(phi),
                           radius * one_minus_cos)
        return q, mi.Vector3f(*shape.normal((q.x, q.y, q.z)))

    def _trace_from_cap(self, p_l, y0, normal0, active, wavelengths, seed):
        """Trace the ray ``p -> y0`` (lens frame) to the film: ``(uv, weight, pdf, valid, spectral)``."""
        spectral, lam_nm = self._spectral_setup(wavelengths)
        seg = y0 - p_l
        dist2 = dr.squared_norm(seg)
        dist = dr.sqrt(dist2)
        d = seg / dist
        cos0 = -dr.dot(d, normal0)
        valid = mi.Bool(active) & (cos0 > 0) & (p_l.z < y0.z)
        cap_area = self._cap_area(normal0.z)
        weight = cos0 / dist2 * (cap_area / self._film_area)
        pdf = dist2 / (dr.maximum(cos0, 1e-30) * cap_area)
        deflect = self._stop_deflector(self._deflector(seed, p_l.z, wavelengths))
        out = trace(self._lens.kernel_surfaces, (y0.x, y0.y, y0.z), (d.x, d.y, d.z), self._etas(False, lam_nm),
                    valid=valid, start_on_first=True, throughput=weight, fresnel=self._fresnel, at_stop=deflect)
        p, d, valid, weight = mi.Point3f(*out.position), mi.Vector3f(*out.direction), out.valid, out.throughput
        nrm, c = mi.Vector3f(self._normal_l), mi.Point3f(self._centre_l)
        denom = dr.dot(nrm, d)
        t = dr.dot(nrm, c - p) / denom
        valid &= (t > 0) & (denom != 0)
        uv, valid = self._pixel_of(p + t * d - c, mi.Vector3f(self._e_a_l), mi.Vector3f(self._e_b_l), valid)
        return uv, weight, pdf, valid, spectral

    def sample_direction(self, it, sample, active=True):
        world = self._world_from_camera
        p_cam = self._camera_from_world() @ it.p
        p_l = mi.Point3f(p_cam.x, p_cam.y, -p_cam.z)
        y0, normal0 = self._cap_point(sample)
        uv, weight, pdf, valid, spectral = self._trace_from_cap(p_l, y0, normal0, active, it.wavelengths, sample)
        ds = dr.zeros(mi.DirectionSample3f)
        ds.p = world @ mi.Point3f(y0.x, y0.y, -y0.z)
        ds.n = dr.normalize(world @ mi.Vector3f(normal0.x, normal0.y, -normal0.z))
        ds.uv = uv
        ds.time = it.time
        dvec = ds.p - it.p
        ds.dist = dr.norm(dvec)
        ds.d = dvec / ds.dist
        ds.delta = mi.Bool(False)
        ds.pdf = dr.select(valid, pdf, 0.0)
        return self._scaled_direction(ds, spectral * mi.Spectrum(dr.select(valid, weight, 0.0)))

    def pdf_direction(self, it, ds, active=True):
        cos0 = dr.abs(dr.dot(ds.d, ds.n))
        cap_area = self._cap_area((self._camera_from_world() @ ds.n).z)
        return self._area_scaled(dr.select(active & (cos0 > 0), ds.dist * ds.dist / (cos0 * cap_area), 0.0))

    def eval_direction(self, it, ds, active=True):
        camera_from_world = self._camera_from_world()
        p_cam = camera_from_world @ it.p
        y_cam = camera_from_world @ ds.p
        n_cam = camera_from_world @ ds.n
        p_l = mi.Point3f(p_cam.x, p_cam.y, -p_cam.z)
        y0 = mi.Point3f(y_cam.x, y_cam.y, -y_cam.z)
        normal0 = dr.normalize(mi.Vector3f(n_cam.x, n_cam.y, -n_cam.z))
        _, weight, pdf, valid, spectral = self._trace_from_cap(p_l, y0, normal0, active, it.wavelengths,
                                                               mi.Point2f(0.5, 0.5))
        return self._area_scaled(spectral * mi.Spectrum(dr.select(valid, weight / pdf, 0.0)))

    def sample_position(self, time, sample, active=True):
        y0, normal0 = self._cap_point(sample)
        world = self._world_from_camera
        ps = dr.zeros(mi.PositionSample3f)
        ps.p = world @ mi.Point3f(y0.x, y0.y, -y0.z)
        ps.n = dr.normalize(world @ mi.Vector3f(normal0.x, normal0.y, -normal0.z))
        ps.time = time
        ps.delta = mi.Bool(False)
        ps.pdf = self._area_scaled(1.0 / self._cap_area(normal0.z))
        return ps, mi.Float(1.0)

    def pdf_position(self, ps, active=True):
        return self._area_scaled(mi.Float(1.0 / self._cap_area((self._camera_from_world() @ ps.n).z)))


# the class bound now: a later import for another variant rebinds the module name, not this plugin
mi.register_sensor("imageform_si_lens", lambda props, cls=LensCamera: cls(props))
