"""
Zemax files: the shipped ``.zmx`` lenses against optiland's reading of the same files
=====================================================================================

imageform reads a ``.zmx`` file with :func:`imageform.optics.lens.read_zemax`; optiland reads the same file
with its own parser (``optiland.fileio.load_zemax_file``). Two kinds of rows:

- ``zemax_first_order_*``: the first-order data of both readings (focal length, both focal distances, both
  principal planes, both pupils' positions and diameters) must agree to 1e-9 relative: both are exact paraxial
  traces in double precision (a few 1e-16 relative each), so the row tests that the two programs read the same
  paraxial lens from the file (curvatures, thicknesses, the stop, the aperture, the unit, and of the even-asphere
  terms only ``PARM 1``, the r^2 term: the conic and ``PARM 2..8`` do not enter first order).
- ``zemax_fan_*``: for the aspheric file, the real-ray intercepts of a meridional fan (41 rays over the entrance
  pupil, on axis) at the paraxial focus, traced by optiland through its own reading and by imageform through
  its own, within the bound :func:`~imageform.validate.experiments.aspheres.intercept_bound` derives from both
  programs' convergence criteria (optiland's set to
  :data:`~imageform.validate.experiments.aspheres.OPTILAND_TOLERANCE_MM`). Real rays see the conic and every
  ``PARM``; the row also reports how far the fan moves when the file's last non-zero term (``PARM 4``, r^8) is
  dropped from our reading, in units of the bound: what a misread coefficient would do.

Glass: optiland matches a glass name fuzzily against its own catalogue data, imageform through opticalglass; the
two catalogues' indices differ in the last digits. So that the row tests the reading of the file and not the
catalogues, every glass of optiland's reading is replaced by an ``IdealMaterial`` of the d-line index imageform
reads for it (in file order: the media behind the non-air surfaces), and both compute at the d line. The image
surface of optiland's reading is moved onto the last lens surface, where its ``F2``, ``P2``, ``XPL`` are measured
from (:func:`imageform.validate.outside.optic_first_order`).

A finding: optiland 0.6 reads a ``FLOA`` (float by stop size) aperture as a stop of diameter ``DIAM``, but
``DIAM`` is the stop's semi-diameter (Zemax's definition, and optiland's own writer's): its entrance pupil of the
double Gauss (``dgauss.50mm.zmx``, the "F/2" of its name) is 12.40 mm, f/4.06, where the file's stop of 17.1 mm
gives 24.81 mm, f/2.03. The row gives optiland the stop's diameter (twice its reading) and says so.

References
----------
:cite:`optiland` K. van Dyke *et al.*, optiland (2024-), https://github.com/HarrisonKramer/optiland.
:cite:`Zemax2019` Zemax LLC, *OpticStudio 19.4 User Manual* (2019): the ``.zmx`` file.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ... import resources
from ...optics import lens as real_lens
from ..claims import Outcome, claim
from ..harness import Settings
from ..outside import optic_first_order
from ..registry import experiment
from .aspheres import intercept_bound, optiland_tolerance, set_optiland_tolerance
from .common import MM
from .real_lens import first_order_deviation

__all__ = ["ZEMAX_FILES", "ASPHERIC_FILES", "FAN_RAYS", "FIRST_ORDER_TOLERANCE", "optiland_reading", "fan_deviation",
           "zemax_first_order"]

ZEMAX_FILES = {"dgauss50": "dgauss.50mm.zmx", "achromat100": "achromat100.zmx", "al50100": "al50100.zmx"}
"""The shipped ``.zmx`` files of the row: spherical (model glasses, FLOA; catalogue glasses, a dummy stop, ENPD)
and aspheric (an even asphere carrying the stop, ENPD)."""

ASPHERIC_FILES = ("al50100",)
"""The keys of :data:`ZEMAX_FILES` whose real-ray fan is compared (``zemax_fan_*``)."""

FAN_RAYS = 41
"""Rays of the meridional fan, evenly spaced over the entrance pupil's diameter (rims included)."""

FIRST_ORDER_TOLERANCE = 1e-9
"""Relative agreement of two double-precision paraxial traces of the same lens (each exact to a few 1e-16)."""


def optiland_reading(path, prescription: real_lens.Prescription):
    """optiland's ``Optic`` of a ``.zmx`` file, with every glass the ideal d-line index of ``prescription`` (the
    same file read by imageform) and the image surface at the last lens surface."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from optiland.fileio import load_zemax_file
        from optiland.materials import IdealMaterial

        op = load_zemax_file(str(path))
        surfaces = op.surface_group.surfaces
        ours = [s.medium.n_d for s in prescription.surfaces if not s.medium.is_air]
        glass = [i for i in range(1, len(surfaces) - 1) if _index(surfaces[i]) != 1.0]
        if len(glass) != len(ours):
            raise ValueError(f"{path}: optiland reads {len(glass)} glasses, imageform {len(ours)}")
        for i, n in zip(glass, ours, strict=True):
            op.set_material(IdealMaterial(n=n), i)
        op.set_thickness(0.0, len(surfaces) - 2)
        if op.aperture.ap_type == "float_by_stop_size":
            # optiland 0.6 passes the stop's DIAM (a semi-diameter in Zemax, and in optiland's own writer) as the
            # stop's diameter: the FLOA aperture it reads is half the file's; given here as the diameter
            op.set_aperture(aperture_type="float_by_stop_size", value=2.0 * float(op.aperture.value))
    return op


def _index(surface) -> float:
    return float(np.asarray(surface.material_post.n(0.5875618)).ravel()[0])


def fan_deviation(path, prescription: real_lens.Prescription, rays: int = FAN_RAYS):
    """The meridional fan on axis at ``prescription``'s paraxial focus (d line), traced by optiland through its
    reading of the file ``path`` (:func:`optiland_reading`, image plane at the paraxial focus) and by imageform
    through ``prescription``. Returns ``(difference, bound, ratio_if_dropped)`` (m, m, per ray): ``|y_ours -
    y_optiland|``, the bound of :func:`~imageform.validate.experiments.aspheres.intercept_bound` (optiland's
    criterion on its Newton-solved surfaces, 0 on its closed-form ones), and the difference over the bound when
    the last non-zero aspheric term of every surface is dropped from ``prescription``."""
    p = prescription
    fo = real_lens.first_order(p)
    z_img = p.last_vertex + fo.back_focal_distance
    op = set_optiland_tolerance(optiland_reading(path, p))
    py = np.linspace(-1.0, 1.0, rays)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        group = op.surface_group
        op.set_thickness(fo.back_focal_distance / MM, len(group.surfaces) - 2)     # its image at our focus
        op.trace_generic(Hx=0.0, Hy=0.0, Px=np.zeros_like(py), Py=py, wavelength=0.5875618)
        ys, zs = np.asarray(group.y) * MM, np.asarray(group.z) * MM
        d = np.stack([np.asarray(group.L)[0], np.asarray(group.M)[0], np.asarray(group.N)[0]], axis=-1)
        lens_surfaces = group.surfaces[1:-1]
        newton = [hasattr(x.geometry, "tol") for x in lens_surfaces]
    # optiland's rays, started 1 mm in front of our front surface along its own object-space directions
    on_first = np.stack([np.zeros_like(py), ys[1], zs[1]], axis=-1)
    z0 = min(0.0, p.surfaces[0].sag_extent[0]) - 1e-3
    start = on_first - ((on_first[:, 2] - z0) / d[:, 2])[:, None] * d
    refracting = [k for k, x in enumerate(p.surfaces) if not x.stop]
    if len(refracting) != len(lens_surfaces):
        raise ValueError(f"{path}: optiland reads {len(lens_surfaces)} lens surfaces, imageform {len(refracting)}")
    criterion = optiland_tolerance(zs)
    other = [0.0] * len(p.surfaces)
    for k, solved in zip(refracting, newton, strict=True):
        other[k] = criterion if solved else 0.0

    def fan(q):
        pts, dd, _ = real_lens.trace(q, start, d)
        return real_lens.to_plane(pts, dd, z_img)[:, 1]

    difference = np.abs(fan(p) - ys[-1])
    bound = intercept_bound(p, start, d, z_img, other)
    dropped = dataclasses.replace(p, surfaces=tuple(
        dataclasses.replace(x, aspheric=tuple(x.aspheric[:max(i for i, a in enumerate(x.aspheric) if a)]))
        if any(x.aspheric) else x for x in p.surfaces))
    return difference, bound, np.abs(fan(dropped) - ys[-1]) / bound


@experiment(claims=("zemax_first_order_dgauss50", "zemax_first_order_achromat100", "zemax_first_order_al50100",
                    "zemax_fan_al50100"))
def zemax_first_order(s: Settings):
    """First order of the shipped .zmx files against optiland's reading of the same files (an outside program)."""
    rows = []
    for key, name in ZEMAX_FILES.items():
        path = resources.lens_path(name)
        lens = real_lens.read_zemax(path)
        p = lens.prescription
        if lens.unit != "MM" or lens.front_offset != 0:      # optiland reads mm and measures from SURF 1
            raise ValueError(f"{name}: the row compares files in mm without dummy surfaces in front of the lens")
        ours = real_lens.first_order(p)
        op = optiland_reading(path, p)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = optic_first_order(op, p.last_vertex)
        worst, which = first_order_deviation(ours, theirs)
        kind = "aspheric" if any(x.aspheric_sag for x in p.surfaces) else "spherical"
        rows.append(claim(f"zemax_first_order_{key}", f"{name} ({kind}, f = {ours.focal_length / MM:.4f} mm, "
                          f"aperture {lens.aperture}): nine first-order quantities of imageform's reading agree "
                          f"with optiland's reading of the same file to {FIRST_ORDER_TOLERANCE:g}", measured=worst,
                          stderr=0.0, predicted=0.0, unit="relative", model_error=FIRST_ORDER_TOLERANCE,
                          evidence="outside",
                          evidence_note=f"largest relative difference ({which}) of EFL, BFD, FFD, both principal "
                                        "planes, both pupils' positions and diameters; optiland 0.6 "
                                        "load_zemax_file, its glasses replaced by IdealMaterial of imageform's "
                                        "d-line indices, image surface moved to the last lens surface"
                                        + ("; its FLOA stop given as 2 DIAM (optiland reads DIAM as the "
                                           "diameter)" if lens.aperture == "stop DIAM" else "")))
        if key in ASPHERIC_FILES:
            difference, bound, dropped = fan_deviation(path, p)
            worst = int(np.argmax(difference / bound))
            rows.append(claim(f"zemax_fan_{key}", f"{name}: the real-ray intercepts of a {FAN_RAYS}-ray meridional "
                              "fan (on axis) at the paraxial focus, imageform's reading against optiland's reading "
                              "of the same file, each traced by its own program", measured=float(difference[worst])
                              / MM, stderr=0.0, predicted=0.0, unit="mm", model_error=float(bound[worst]) / MM,
                              evidence="outside",
                              evidence_note=f"the ray nearest its bound; the bound (aspheres.intercept_bound) sums "
                                            "both programs' sag-residual criteria times the intercept's sensitivity "
                                            "to an axial shift of each surface (optiland's tolerance set to 1e-10 mm; "
                                            "its glasses IdealMaterial of our d-line indices); dropping the file's "
                                            f"last aspheric term (r^8) from our reading moves the fan by up to "
                                            f"{float(np.max(dropped)):.3g} bounds",
                              dropped_term_bounds=float(np.max(dropped))))
    return Outcome(rows, {})
