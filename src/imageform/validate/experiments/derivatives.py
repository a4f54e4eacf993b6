"""
Derivatives of renders against finite differences
=================================================

:func:`imageform.gradient` differentiates a render by automatic differentiation through the camera and the
scene, plus the edge term of moving polygon edges. Each row compares the derivative of a region's mean film
value with the central finite difference of renders at ``x +- h`` with **common random numbers** (the same seed,
passes and samples: the difference of two renders is nearly free of Monte Carlo noise):

- ``measured``: the derivative's mean over ``B`` batches (seeds); ``predicted``: the finite difference's mean;
- ``stderr``: the standard error of the per-batch difference ``derivative - FD(h)`` (common random numbers make
  it small), combined with that of the truncation estimate;
- ``model_error``: the central difference's truncation ``h^2 f'''/6``, estimated from two steps as
  ``(FD(2h) - FD(h)) / 3`` (``FD(h) = f' + h^2 f'''/6 + O(h^4)``), plus the float32 film's rounding divided by
  ``h``.

The ``lens`` and ``compound`` cameras' film keys are differentiated by the flux of landing points across the
pixels' borders (:func:`imageform.scene.gradient.film_flux_term`: exact for any scene and any vignetting), the
other estimates by automatic differentiation plus the edge term.

Scenes: a **smooth** one (a diffuse disk lit by two point sources, whose radiance varies smoothly over the
film: plain automatic differentiation is exact) for the image distance, the f-number and the object distance
through the thin lens, and the image distance of every other camera type; a **hard-edged** one (a slanted-edge
chart, whose edge moves with the key), where the edge term is needed: the plain estimator's bias (finite
difference minus plain AD) and the edge term are reported beside the row as extra data (not a claim of their
own: their difference is the row's AD minus finite difference).

References
----------
.. [1] T.-M. Li, M. Aittala, F. Durand, J. Lehtinen, "Differentiable Monte Carlo Ray Tracing through Edge
   Sampling", ACM TOG 37(6) (2018) (the boundary term).
.. [2] central differences and Richardson's estimate of their truncation: e.g. Press et al., *Numerical
   Recipes*, 3rd ed., sec. 5.7.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from ...keys import get_key, set_key
from ...optics.lens import rear_plane_z
from ...optics.lens.kernel import surface_eta_ratios
from ...optics.lens.surfaces import trace
from ...resources import scenes_folder
from ...scene.gradient import GradientSetup, forward_films, primal
from ...scene.schema import camera_from_table, load_scene
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment

__all__ = ["derivatives", "fd_comparison", "FDComparison", "smooth_scene", "edge_scene", "lens_rim_residual",
           "LENS_FILE"]

LENS_FILE = "lenses/dgauss.50mm.dat"
FILM = {"width": 4.0, "height": 4.0, "pixels": [8, 8]}


def smooth_scene(camera: dict, distance: float = 1000.0) -> dict:
    """A diffuse disk (reflectance 0.5, 3 m across, its rim far outside the view) at ``distance`` mm lit by two
    point sources: smooth radiance."""
    return {"render": {"max_depth": 2}, "camera": {**camera, "film": dict(FILM)},
            "objects": [{"type": "disk", "center": [0.0, 0.0, distance], "radius": 3000.0, "normal": [0.0, 0.0, -1.0],
                         "reflectance": 0.5}],
            "lights": [{"type": "point", "position": [-300.0, 200.0, 0.0], "intensity": 2e5},
                       {"type": "point", "position": [250.0, -100.0, 300.0], "intensity": 1e5}]}


def edge_scene(camera: dict, distance: float = 1000.0) -> dict:
    """A self-luminous slanted-edge chart (10 and 100 cd/m^2, 5 degrees) through the film's centre."""
    return {"render": {"max_depth": 1}, "camera": {**camera, "film": dict(FILM)},
            "objects": [{"type": "plane", "center": [0.0, 0.0, distance], "size": [800.0, 800.0], "emissive": True,
                         "pattern": {"type": "slanted_edge", "angle": 5.0, "low": 10.0, "high": 100.0}}]}


@dataclass
class FDComparison:
    """Per-batch region means: the derivative (``ad``; ``plain`` without the edge term, when asked), the central
    differences ``fd`` (step h) and ``fd2`` (2h), and the film level ``level`` (for the rounding term)."""

    ad: np.ndarray
    fd: np.ndarray
    fd2: np.ndarray
    level: float
    step: float
    spp: int
    plain: np.ndarray | None = None

    @staticmethod
    def _se(x):
        return float(np.std(x, ddof=1) / np.sqrt(len(x)))

    @property
    def truncation(self) -> float:
        """``h^2 f'''/6`` estimated as ``(FD(2h) - FD(h)) / 3``."""
        return float(np.mean(self.fd2 - self.fd) / 3)

    @property
    def stderr(self) -> float:
        """SE of ``derivative - FD(h)`` over the batches, combined with the truncation estimate's."""
        return float(np.hypot(self._se(self.ad - self.fd), self._se((self.fd2 - self.fd) / 3)))

    residual: float = 0.0
    """A derived bias of the estimator beside the finite difference's errors (the ``lens`` camera's pupil rim)."""

    @property
    def model_error(self) -> float:
        return abs(self.truncation) + bounds.float32_film_error(self.level, self.spp) / self.step + self.residual

    def row(self, id, title, unit, note, **extra):
        return claim(id, title, measured=float(np.mean(self.ad)), stderr=self.stderr,
                     predicted=float(np.mean(self.fd)), unit=unit, model_error=self.model_error,
                     as_printed="d(region mean)/d(key) = central finite difference (common random numbers)",
                     evidence_note=note, extra={"step": self.step, "truncation": self.truncation, **extra})


def fd_comparison(raw: dict, key: str, step: float, *, spp: int, batches: int, seed: int,
                  region=None) -> FDComparison:
    """The derivative of a region's mean (``region``: an H x W mask, default the whole film) with respect to
    ``key`` (file units) against central differences of step ``step`` and ``2 step``, over ``batches`` seeds
    (``seed``, ``seed + 1``, ...), every render of one batch on the same seed (common random numbers). The
    plain estimator (without the edge term) comes with it (``plain``)."""
    x0 = float(get_key(raw, key))

    def moved(m):
        out = copy.deepcopy(raw)
        set_key(out, key, x0 + m * step)
        return GradientSetup(load_scene(out), [], spp, seed)

    setup = GradientSetup(load_scene(raw), [key], spp, seed)
    others = {m: moved(m) for m in (-2, -1, 1, 2)}
    mask = np.ones(setup.pixels[::-1], bool) if region is None else np.asarray(region, bool)
    ad, fd, fd2, flat, levels = [], [], [], [], []
    for b in range(batches):
        for s in (setup, *others.values()):
            s.seed = seed + b
        film, _, edges = forward_films(setup, [key], True)[key]
        ad.append(float(film[mask].mean()))
        flat.append(float((film - edges)[mask].mean()))
        means = {m: float(primal(None, setup=s)[mask].mean()) for m, s in others.items()}
        fd.append((means[1] - means[-1]) / (2 * step))
        fd2.append((means[2] - means[-2]) / (4 * step))
        levels.append(abs(means[1]))
    return FDComparison(np.array(ad), np.array(fd), np.array(fd2), float(np.mean(levels)), step, spp,
                        np.array(flat))


def lens_rim_residual(camera: dict, step_mm: float, rays: int = 200_001) -> float:
    """Relative error of the ``lens`` camera's d(on-axis irradiance)/d(image distance) that the paraxial exit pupil
    leaves: the derivative holds the sample fixed on the paraxial exit pupil's plane, on which the real stop's rim
    (pupil aberration) still moves as the film moves. On the axis the passing set there is a disk of radius
    ``r_e``; found for the film at ``S_I +- step`` by tracing ``rays`` radii through the camera's own kernel
    (:func:`imageform.optics.lens.surfaces.trace`), its motion misses ``2 (dr_e/dS_I) / r_e`` of the
    irradiance per mm (a rim of uniform weight). Returns that, relative to the irradiance."""
    from drjit.llvm.ad import Bool, Float

    model = camera_from_table({**camera, "film": dict(FILM)}).model
    p = model.prescription
    z_e = float(model.first_order().exit_pupil_position)
    z_r = float(rear_plane_z(p))
    reach = 1.5 * float(model.first_order().exit_pupil_diameter) / 2

    def rim(delta_mm):
        x_z = float(-model.film_z) + delta_mm * 1e-3          # the film point on the axis, lens frame
        radii = np.linspace(0.0, reach, rays)
        k = (z_r - x_z) / (z_e - x_z)
        y = (Float((radii * k).astype(np.float32)), Float(np.zeros(rays, np.float32)), Float(np.full(rays, z_r,
                                                                                                     np.float32)))
        seg = np.stack([radii * k, np.zeros(rays), np.full(rays, z_r - x_z)])
        seg /= np.linalg.norm(seg, axis=0)
        d = tuple(Float(c.astype(np.float32)) for c in seg)
        out = trace(p.kernel_surfaces, y, d, surface_eta_ratios(p, reverse=True), valid=Bool(np.ones(rays, bool)),
                    reverse=True)
        passing = radii[np.asarray(out.valid, bool)]
        return float(passing.max()) if passing.size else 0.0

    r_plus, r_minus, r_0 = rim(step_mm), rim(-step_mm), rim(0.0)
    return 2.0 * (r_plus - r_minus) / (2 * step_mm) / r_0


@experiment(claims=("derivative_thin_image_distance", "derivative_thin_f_number", "derivative_thin_object_distance",
                    "derivative_edge_object_shift", "derivative_edge_image_distance",
                    "derivative_lens_edge_image_distance"),
            full_claims=("derivative_pinhole_image_distance", "derivative_thick_lens_image_distance",
                         "derivative_compound_image_distance", "derivative_lens_image_distance"))
def derivatives(s: Settings):
    """Derivatives of renders (imf.gradient) against central finite differences with common random numbers."""
    spp = 16 * s.spp_scale
    args = {"spp": spp, "batches": s.batches, "seed": s.seed + 2200}
    thin = {"type": "thin_lens", "focal_length": 50.0, "f_number": 2.8, "image_distance": 53.0}
    cameras = {
        "pinhole": ({"type": "pinhole", "aperture_diameter": 1.0, "image_distance": 50.0}, 1.0),
        "thick_lens": ({"type": "thick_lens", "focal_length": 50.0, "f_number": 2.8, "image_distance": 53.0,
                        "principal_plane_separation": 8.0}, 0.5),
        "compound": ({"type": "compound", "image_distance": 45.0,
                      "elements": [{"focal_length": 100.0, "behind": 0.0, "diameter": 40.0},
                                   {"focal_length": 100.0, "behind": 10.0, "diameter": 10.0}]}, 0.5),
        "lens": ({"type": "lens", "prescription": str(scenes_folder() / LENS_FILE), "f_number": 4.0,
                  "image_distance": 40.0}, 0.3),
    }
    rows = []
    smooth_note = "a diffuse disk at 1 m lit by two point sources (smooth radiance: plain AD is exact); {}"
    for key, step, unit, what in (("camera.image_distance", 0.5, "lux/mm", "image distance"),
                                  ("camera.f_number", 0.1, "lux", "f-number"),
                                  ("objects.0.center.2", 20.0, "lux/mm", "object distance")):
        r = fd_comparison(smooth_scene(thin), key, step, **args)
        rows.append(r.row(f"derivative_thin_{key.split('.')[-1] if key.startswith('camera') else 'object_distance'}",
                          f"d(film mean)/d({what}), thin lens f/2.8, smooth scene: AD = finite difference", unit,
                          smooth_note.format(f"thin lens f = 50 mm f/2.8 at S_I = 53 mm, 8 x 8 px, {spp} spp")))
    for kind, (camera, step) in cameras.items() if not s.quick else ():   # the full run: every camera type
        region = None
        note = smooth_note.format(f"{kind} camera, 8 x 8 px, {spp} spp")
        if kind in ("lens", "compound"):
            note += "; the flux of landing points across the pixels' borders (the film moves, the rays do not)"
        r = fd_comparison(smooth_scene(camera), "camera.image_distance", step, region=region, **args)
        rows.append(r.row(f"derivative_{kind}_image_distance",
                          f"d(film mean)/d(image distance), {kind} camera, smooth scene: AD = finite difference",
                          "lux/mm", note))
    # hard edge: the chart moves sideways (its edge image moves) and the film moves (the edge's blur changes)
    chart = "slanted-edge chart (10 / 100 cd/m^2) at 1 m, {}, 8 x 8 px, " + f"{spp} spp; "
    edge_note = chart.format("thin lens f/2.8 at S_I = 53 mm") + "AD plus the edge term"
    r = fd_comparison(edge_scene(thin), "objects.0.center.0", 10.0, **args)
    rows.append(r.row("derivative_edge_object_shift", "d(film mean)/d(chart x), hard edge: AD + edge term = "
                      "finite difference", "lux/mm", edge_note, plain_mean=float(np.mean(r.plain))))
    right = np.zeros((8, 8), bool)
    right[:, 4:] = True                    # the bright half, up to the edge
    r = fd_comparison(edge_scene(thin), "camera.image_distance", 0.5, region=right, **args)
    # the plain estimator's bias (FD - plain AD) beside the edge term (AD - plain AD): extra data, not a claim (their
    # difference is this row's own AD - FD, which the row already judges)
    rows.append(r.row("derivative_edge_image_distance", "d(bright half's mean)/d(image distance), hard edge: AD + "
                      "edge term = finite difference", "lux/mm", edge_note + "; the four columns on the bright side; "
                      f"plain AD {np.mean(r.plain):.4g} lux/mm (its bias, finite difference - plain AD, "
                      f"{np.mean(r.fd - r.plain):.4g}, is the edge term's {np.mean(r.ad - r.plain):.4g})",
                      plain_mean=float(np.mean(r.plain)), plain_bias=float(np.mean(r.fd - r.plain)),
                      edge_term=float(np.mean(r.ad - r.plain))))
    lens_camera = cameras["lens"][0]
    lens_edge = fd_comparison(edge_scene(lens_camera), "camera.image_distance", 0.3, region=right, **args)
    rows.append(lens_edge.row("derivative_lens_edge_image_distance", "d(bright half's mean)/d(image distance), hard "
                              "edge through the double Gauss (lens camera): the flux of landing points = finite "
                              "difference", "lux/mm", chart.format("the double Gauss f/4 at S_I = 40 mm")
                              + "the flux of landing points across the pixels' borders; the four columns on the "
                                "bright side"))
    return Outcome(claims=rows)
