"""
Real lenses: prescriptions, first-order data and real-ray analysis
==================================================================

A lens is a sequence of refracting surfaces (spheres, planes where the radius is 0, and even aspheres: a conic
and polynomial terms on the vertex sphere), front (scene side) first, with exactly one aperture stop. The package
has one module per job:

- :mod:`~imageform.optics.lens.prescription`: :class:`Surface`, :class:`Prescription` (a plain value;
  :meth:`Prescription.validated` checks it), the TOML and pbrt-v4 ``.dat`` readers, the stop's fit against the
  rims, and the TOML writer (:func:`prescription_to_toml`, :func:`write_prescription`);
- :mod:`~imageform.optics.lens.surfaces`: the surface geometry (:class:`~.surfaces.Plane`,
  :class:`~.surfaces.Sphere`, :class:`~.surfaces.EvenAsphere`), Snell's law, the rim and stop tests and the
  ray-surface kernel (:func:`~.surfaces.trace`, one :class:`~.surfaces.Trace` out), in plain Dr.Jit (the ``lens``
  camera renders with it);
- :mod:`~imageform.optics.lens.kernel`: the facade around the kernel: media to ``n / n'`` per wavelength
  (:func:`surface_eta_ratios`), surfaces rebuilt with new parameters (:func:`parametrised_surfaces`), numpy rays
  in and out (:func:`trace_lens`);
- :mod:`~imageform.optics.lens.zemax`: the Zemax ``.zmx`` reader (:func:`read_zemax`);
- :mod:`~imageform.optics.lens.paraxial`: first-order optics on the one paraxial engine
  (:mod:`imageform.optics.ray_transfer`): conjugates, working f-number, the marginal and chief rays, the Lagrange
  invariant;
- :mod:`~imageform.optics.lens.aberrations`: the Seidel spherical-aberration sum, with the aspheric terms;
- :mod:`~imageform.optics.lens.rays`: real rays on the kernel (trace, chief-ray aiming, spots, distortion, field
  curves, longitudinal colour);
- :mod:`~imageform.optics.lens.pupils`: the real pupils, exit-pupil bounds and the film-irradiance quadrature;
- :mod:`~imageform.optics.lens.psf`: the wave-optics PSF from the exit-pupil wavefront of real rays (Strehl ratio,
  MTF, encircled energy);
- :mod:`~imageform.optics.lens.optimize`: lens optimisation by Dr.Jit gradients of the kernel's real rays.

It never imports mitsuba (Dr.Jit only): the ``lens`` camera (:mod:`imageform.cameras.lens_sensor`) calls the same
kernel inside Mitsuba and asks this package for every prediction.

Conventions
-----------
- SI units (m); prescriptions are read in mm. ``z`` is the optical axis, **positive towards the film**, ``z =
  0`` at the front surface's vertex; ``x``, ``y`` are the camera's right and up (the stop polygon has a vertex on
  ``+y``).
- ``radius`` is signed: ``> 0`` when the centre of curvature lies behind the vertex (towards the film); 0 is a
  plane. ``thickness`` runs from a vertex to the next. ``medium`` is what lies behind a surface; object and image
  space are air (``n = 1``).
- Positions "from the front vertex" (principal planes, pupils) are ``z`` values; ``back_focal_distance`` runs
  from the last vertex to the rear focal point (positive behind it) and ``front_focal_distance`` from the front
  vertex to the front focal point (positive in front of it), so both are positive for a converging lens. Object
  distances are measured in front of the front vertex.
- A ray outside any clear aperture, off the vertex hemisphere, meeting a surface from behind, or totally
  reflected, is dead.

References
----------
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 2-4, 10.
:cite:`Kolb1995` C. Kolb, D. Mitchell, P. Hanrahan, *A realistic camera model for computer graphics*,
SIGGRAPH 1995.
:cite:`Pharr2023` M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 4th ed., sec. 5.3.
"""

from ..glass import C_LINE, D_LINE, F_LINE
from .aberrations import seidel_spherical, spherical_aberration_sum
from .files import load_prescription
from .kernel import LensTrace, parametrised_surfaces, surface_eta_ratios, trace_lens
from .optimize import optimization, optimize
from .paraxial import (
    FirstOrder,
    chief_ray,
    entrance_pupil,
    first_order,
    focus_image_distance,
    image_distance,
    lagrange_invariant,
    magnification,
    marginal_ray,
    source_image_diameter,
    system_power,
    working_f_number,
)
from .prescription import (
    MAX_SURFACES,
    STOP_RIM_TOLERANCE,
    Prescription,
    Surface,
    check_stop_fits,
    largest_stop_diameter,
    prescription_from_dat,
    prescription_from_table,
    prescription_to_toml,
    stop_diameter_for_f_number,
    write_prescription,
)
from .psf import encircled_energy, mtf, psf, psf_peak, strehl, wavefront
from .pupils import entrance_pupil_solid_angle, exit_pupil_bounds, film_irradiance, pupil_region, relative_illumination
from .rays import (
    RayAimingError,
    aim_chief_ray,
    chief_ray_height,
    disk_diameter_from_rms,
    distortion,
    field_curves,
    front_cap_z,
    longitudinal_colour,
    object_field,
    object_rays,
    pupil_rays,
    rear_plane_z,
    spot_diagram,
    spot_rms_radius,
    to_plane,
    trace,
)
from .surfaces import RAY_TOLERANCE
from .zemax import ZemaxLens, ZemaxWarning, read_zemax

__all__ = ["Surface", "Prescription", "FirstOrder", "load_prescription", "prescription_from_table",
           "prescription_from_dat", "first_order", "image_distance", "magnification", "working_f_number",
           "stop_diameter_for_f_number", "trace", "aim_chief_ray", "pupil_rays", "spot_rms_radius",
           "spot_diagram", "chief_ray_height", "distortion", "field_curves", "longitudinal_colour",
           "film_irradiance", "relative_illumination", "exit_pupil_bounds", "rear_plane_z", "front_cap_z",
           # also public
           "MAX_SURFACES", "STOP_RIM_TOLERANCE", "RAY_TOLERANCE", "RayAimingError", "check_stop_fits",
           "largest_stop_diameter",
           "focus_image_distance", "system_power", "entrance_pupil", "marginal_ray",
           "chief_ray", "lagrange_invariant", "entrance_pupil_solid_angle", "pupil_region", "object_field",
           "object_rays", "to_plane", "disk_diameter_from_rms", "source_image_diameter", "C_LINE", "D_LINE", "F_LINE",
           "read_zemax", "ZemaxLens", "ZemaxWarning",
           "psf", "strehl", "mtf", "wavefront", "psf_peak", "encircled_energy"]
__all__ += ["optimize", "optimization", "prescription_to_toml", "write_prescription", "surface_eta_ratios",
            "parametrised_surfaces", "trace_lens", "LensTrace", "seidel_spherical", "spherical_aberration_sum"]
