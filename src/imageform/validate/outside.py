"""
Outside references: the same lens in optiland
==============================================

:func:`optiland_lens` builds an :class:`optiland.optic.Optic` from an imageform
prescription (the same radii, thicknesses and d-line indices, each medium as an
``IdealMaterial`` so both programs see identical glass; the object at infinity;
the image plane a given distance behind the last vertex; an even asphere as optiland's
``even_asphere`` with the same conic and coefficients), and
:func:`optiland_first_order` / :func:`optiland_spot_rms` read back its first-order
data and RMS spot radius. optiland is a test dependency (``pip install
'.[test]'``); nothing else in imageform imports it.

optiland's conventions differ from :mod:`imageform.optics.lens`: ``F1`` is the
front focal point's ``z`` from the first surface (negative in front), ``P2`` and
``XPL`` are measured from the last surface (the image surface's predecessor).

References
----------
:cite:`optiland` K. van Dyke *et al.*, optiland (2024-), https://github.com/HarrisonKramer/optiland.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..optics import lens as real_lens

__all__ = ["optiland_lens", "optiland_first_order", "optic_first_order", "optiland_spot_rms"]


def optiland_lens(prescription: real_lens.Prescription, image_distance: float, *, field_angles_deg=(0.0,),
                  wavelength_um: float = 0.5875618):
    """An optiland ``Optic`` of ``prescription`` (SI in, mm inside optiland), EPD from the stop."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from optiland import optic
        from optiland.materials import IdealMaterial

    fo = real_lens.first_order(prescription)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _build(optic, IdealMaterial, prescription, fo, image_distance, field_angles_deg, wavelength_um)


def _build(optic, IdealMaterial, prescription, fo, image_distance, field_angles_deg, wavelength_um):  # noqa: N803
    op = optic.Optic()
    op.add_surface(index=0, thickness=math.inf)
    for i, s in enumerate(prescription.surfaces, 1):
        thickness = s.thickness if i < len(prescription.surfaces) else image_distance
        kwargs = {"index": i, "radius": s.radius * 1e3 if s.radius else math.inf, "thickness": thickness * 1e3,
                  "is_stop": s.stop}
        if not s.medium.is_air:
            kwargs["material"] = IdealMaterial(n=s.medium.n_d)
        if s.aspheric_sag:      # an even asphere: optiland's coefficients of r^(2i) in mm^(1-2i)
            kwargs.update(surface_type="even_asphere", conic=s.conic,
                          coefficients=[a * 1e-3 ** (2 * i - 1) for i, a in enumerate(s.aspheric, 1)] or [0.0])
        op.add_surface(**kwargs)
    op.add_surface(index=len(prescription.surfaces) + 1)
    op.set_aperture(aperture_type="EPD", value=fo.entrance_pupil_diameter * 1e3)
    op.set_field_type("angle")
    for angle in field_angles_deg:
        op.add_field(y=float(angle))
    op.add_wavelength(value=wavelength_um, is_primary=True)
    return op


def optiland_first_order(prescription: real_lens.Prescription) -> dict:
    """optiland's first-order data converted to imageform's conventions (m)."""
    op = optiland_lens(prescription, 0.0)   # image surface at the last vertex: F2, P2, XPL measured from it
    return optic_first_order(op, prescription.last_vertex)


def optic_first_order(op, z_last: float) -> dict:
    """The first-order data of an optiland ``Optic`` in imageform's conventions (m): its image surface must lie at
    its last lens surface (``F2``, ``P2``, ``XPL`` are measured from it), ``z_last`` (m) from the first lens
    surface, where ``P1``, ``EPL`` are measured from."""
    par = op.paraxial

    def mm(value):      # optiland returns a scalar, or a one-element array for a stop-sized (FLOA) aperture
        return float(np.asarray(value, float).ravel()[0]) * 1e-3

    return {"focal_length": mm(par.f2()), "back_focal_distance": mm(par.F2()),
            "front_focal_distance": -mm(par.F1()), "front_principal_plane": mm(par.P1()),
            "rear_principal_plane": z_last + mm(par.P2()),
            "entrance_pupil_position": mm(par.EPL()), "entrance_pupil_diameter": mm(par.EPD()),
            "exit_pupil_position": z_last + mm(par.XPL()), "exit_pupil_diameter": mm(par.XPD())}


def optiland_spot_rms(prescription: real_lens.Prescription, image_distance: float, field_angle_deg: float, *,
                      grid: int = 201) -> float:
    """optiland's RMS spot radius (m) about the centroid, sampled on a uniform square grid over the pupil
    (converged sampling; its default hexapolar rings put a ring on the rim and read high)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from optiland.analysis import SpotDiagram

        op = optiland_lens(prescription, image_distance, field_angles_deg=(field_angle_deg,))
        spot = SpotDiagram(op, num_rings=grid, distribution="uniform", reference="centroid")
        return float(np.asarray(spot.rms_spot_radius()).ravel()[0]) * 1e-3
