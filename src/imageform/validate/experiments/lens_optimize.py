"""
Lens optimisation by gradients of the real-ray trace, against third-order theory and optiland
=============================================================================================

:func:`imageform.optics.lens.optimize` (Dr.Jit gradients of the ``lens`` camera's ray-surface kernel, L-BFGS-B)
solves two textbook problems, each at f/10 with the focal length (100 mm) held by its paraxial solve:

- **the bending of a singlet** (N-BK7, 2 mm thick, stop at the lens, object at infinity) for the least RMS spot:
  the shape factor ``q = (c_1 + c_2) / (c_1 - c_2)`` against Welford's thin-lens third-order optimum ``q_min = -2
  (n^2 - 1) p / (n + 2)`` (``p = -1``);
- **a cemented achromat** (N-BK7 / N-F2, 2.5 mm and 1.5 mm thick) with its first two radii free and the F and C
  lines equally weighted: the crown's power ``phi_1 = (n_1 - 1)(c_1 - c_2)`` (times ``f``) against the thin-lens
  condition ``phi_1 / V_1 + phi_2 / V_2 = 0``, ``phi_1 f = V_1 / (V_1 - V_2)``.

Two shifts separate the f/10 optimum from thin-lens third-order theory, and each is estimated independently:

- **the thickness shift**, by third-order theory of the thick lens: the optimum of its Seidel sum ``S_I``
  (singlet), or of ``sum (S_I / u')^2`` over F and C among the thick paraxial achromats (F and C back foci equal;
  the achromat's limit merit: its colour is corrected first, the residual third-order transverse spherical
  aberrations at best focus then weigh ``(S_I / (2 n' u'))^2``), computed on the paraxial marginal ray;
- **the higher-order shift**, by the trend with aperture: the optimum moves as ``1/N^2`` (the fifth-order terms
  relative to the third), so optima at f/10, f/20 and f/40 extrapolate (Richardson) to ``N -> inf``; the
  difference between the two extrapolations (10, 20) and (20, 40) bounds the neglected ``1/N^4`` term.

Rows: the f/10 optimum against the thin-lens formula, within the two stated shifts; the zero-aperture
extrapolation against the thick lens's third-order optimum (the sharp check, no thin-lens approximation); and, in
:func:`lens_optimize_optiland`, optiland's own optimiser (L-BFGS-B on its RMS-spot operand, the same curvature
solve, its hexapolar sampling) on the same two problems (evidence: an outside program). Every number is
deterministic (no Monte Carlo: ``stderr = 0``); the optimiser's remaining distance to the exact optimum (one
Newton step with the Hessian from the gradients) enters each bound.

References
----------
:cite:`Welford1986` W. T. Welford, *Aberrations of Optical Systems* (1986), ch. 7-8.
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 5 (the thin achromat).
:cite:`optiland` K. van Dyke *et al.*, optiland (2024-), https://github.com/HarrisonKramer/optiland.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ...optics import lens as real_lens
from ...optics.glass import C_LINE, D_LINE, F_LINE
from ...optics.lens.optimize import (
    SpotMerit,
    achromat_powers,
    minimise,
    minimum_spherical_shape,
    optimization,
    paraxial_back_focus,
    seidel_spherical,
    shape_factor,
    solve_last_curvature,
)
from ...optics.lens.paraxial import paraxial_ray
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment
from .common import MM

__all__ = ["lens_optimize", "lens_optimize_optiland", "singlet", "achromat", "singlet_third_order",
           "achromat_third_order", "optiland_optimum", "APERTURES", "FOCAL_LENGTH", "F_NUMBER", "SINGLET_VARIABLES",
           "ACHROMAT_VARIABLES", "ACHROMAT_WAVELENGTHS", "OPTILAND_RINGS"]

FOCAL_LENGTH = 100.0 * MM
"""Focal length held in both problems (m)."""

F_NUMBER = 10.0
"""The aperture of both problems."""

APERTURES = (10.0, 20.0, 40.0)
"""f-numbers of the aperture trend (the optimum moves as 1/N^2)."""

SINGLET_VARIABLES = ("surfaces.1.radius",)
ACHROMAT_VARIABLES = ("surfaces.1.radius", "surfaces.2.radius")
ACHROMAT_WAVELENGTHS = (F_LINE, C_LINE)


def singlet():
    """The singlet's starting lens: stop at the front vertex, N-BK7, 2 mm thick, R = 60 / -300 mm."""
    return real_lens.prescription_from_table({"name": "singlet", "surfaces": [
        {"stop": True, "diameter": 10.0},
        {"radius": 60.0, "thickness": 2.0, "material": "N-BK7", "diameter": 12.0},
        {"radius": -300.0, "diameter": 12.0}]})


def achromat():
    """The cemented achromat's starting lens: stop at the front vertex, N-BK7 2.5 mm, N-F2 1.5 mm."""
    return real_lens.prescription_from_table({"name": "achromat", "surfaces": [
        {"stop": True, "diameter": 10.0},
        {"radius": 60.0, "thickness": 2.5, "material": "N-BK7", "diameter": 12.0},
        {"radius": -45.0, "thickness": 1.5, "material": "N-F2", "diameter": 12.0},
        {"radius": -130.0, "diameter": 12.0}]})


# ------------------------------------------------------------------------------------------- quantities
def _shape(values):
    c1, c2 = 1.0 / values["surfaces.1.radius"], 1.0 / values["surfaces.2.radius"]
    return shape_factor(c1, c2)


def _crown_power(p, values):
    """``phi_1 f``: the crown's thin-element power at the d line times the focal length."""
    c1, c2 = 1.0 / values["surfaces.1.radius"], 1.0 / values["surfaces.2.radius"]
    return (p.surfaces[1].medium.n_d - 1.0) * (c1 - c2) * FOCAL_LENGTH


def _uncertainty(quantity, p, values, remaining):
    """How far ``quantity`` may move with the optimiser's remaining Newton step (each radius moved alone)."""
    base = quantity(p, values)
    total = 0.0
    for key, delta in remaining.items():
        moved = dict(values)
        moved[key] = values[key] + delta
        total += abs(quantity(p, moved) - base)
    return total


def _trend(p, variables, quantity, wavelengths=None):
    """The optimum's ``quantity`` at each of :data:`APERTURES` (one merit, its kernels compiled once), with the
    optimiser's remaining uncertainty, evaluations and seconds."""
    m = SpotMerit(p, variables, focal_length=FOCAL_LENGTH, f_number=APERTURES[0], wavelengths=wavelengths)
    rows = []
    for n in APERTURES:
        m.set_f_number(n)
        result = minimise(m)
        if not result.converged:
            raise RuntimeError(f"{p.name}: the optimisation at f/{n:g} did not converge ({result.message})")
        rows.append({"f_number": n, "value": quantity(p, result.values),
                     "precision": _uncertainty(quantity, p, result.values, result.remaining),
                     "evaluations": result.evaluations, "seconds": result.seconds, "merit_um": result.merit / 1e-6,
                     "radii_mm": {k: v / MM for k, v in result.values.items()}})
    return rows


def _richardson(q_a, q_b, n_a, n_b):
    """``N -> inf`` limit of ``q = q_0 + k / N^2`` through ``(n_a, q_a)`` and ``(n_b, q_b)``."""
    return q_b - (q_a - q_b) / ((n_b / n_a) ** 2 - 1.0)


def _shifts(rows):
    """Zero-aperture extrapolation, its error, and the higher-order shift at f/10 (module docstring)."""
    q = [r["value"] for r in rows]
    n = [r["f_number"] for r in rows]
    coarse = _richardson(q[0], q[1], n[0], n[1])
    fine = _richardson(q[1], q[2], n[1], n[2])
    return fine, abs(fine - coarse), q[0] - fine


# ------------------------------------------------------------------------------------------- third order
def _indices(p, wavelength):
    return tuple([float(v) for v in a] for a in p.indices(wavelength))


def _lists(p):
    return [s.curvature for s in p.surfaces], [s.thickness for s in p.surfaces]


def singlet_third_order(p) -> float:
    """Shape factor of least ``|S_I|`` of the thick singlet ``p`` (f held by the last curvature's solve)."""
    from scipy.optimize import minimize_scalar

    nb, na = _indices(p, D_LINE)
    curv, thick = _lists(p)
    last = len(curv) - 1

    def lens(c1):
        c = list(curv)
        c[1] = c1
        c[last] = solve_last_curvature(c, thick, nb, na, last, 1.0 / FOCAL_LENGTH)
        return c

    res = minimize_scalar(lambda c1: seidel_spherical(lens(c1), thick, nb, na) ** 2,
                          bracket=(0.5 / FOCAL_LENGTH, 2.0 / FOCAL_LENGTH), tol=1e-12)
    c = lens(res.x)
    return shape_factor(c[1], c[2])


def achromat_third_order(p, c1_guess: float, c2_guess: float) -> float:
    """``phi_1 f`` of the thick achromat whose paraxial F and C back foci coincide (``c_2`` solved) and whose
    ``sum (S_I / u')^2`` over F and C is least (``c_1``), f held at the d line by the last curvature."""
    from scipy.optimize import brentq, minimize_scalar

    nd = _indices(p, D_LINE)
    lines = [_indices(p, lam) for lam in (F_LINE, C_LINE)]
    curv, thick = _lists(p)
    last = len(curv) - 1

    def lens(c1, c2):
        c = list(curv)
        c[1], c[2] = c1, c2
        c[last] = solve_last_curvature(c, thick, *nd, last, 1.0 / FOCAL_LENGTH)
        return c

    def colour(c1, c2):
        c = lens(c1, c2)
        return (paraxial_back_focus(c, thick, *lines[0]) - paraxial_back_focus(c, thick, *lines[1]))

    def c2_of(c1):
        lo, hi = sorted((0.7 * c2_guess, 1.3 * c2_guess))
        return brentq(lambda c2: colour(c1, c2), lo, hi, xtol=1e-14, rtol=1e-15)

    def spherical(c1):
        c = lens(c1, c2_of(c1))
        total = 0.0
        for nb, na in lines:
            u_out = paraxial_ray(c, thick, nb, na, 1.0, 0.0)[1][-1]       # image-space slope (n' = 1)
            total += (seidel_spherical(c, thick, nb, na) / u_out) ** 2
        return total

    res = minimize_scalar(spherical, bracket=(0.95 * c1_guess, 1.05 * c1_guess), tol=1e-12)
    c1 = float(res.x)
    c2 = c2_of(c1)
    return (p.surfaces[1].medium.n_d - 1.0) * (c1 - c2) * FOCAL_LENGTH


# ------------------------------------------------------------------------------------------- the experiment
@experiment(claims=("lens_optimize_singlet_bending", "lens_optimize_singlet_third_order",
                    "lens_optimize_achromat_powers", "lens_optimize_achromat_third_order"))
def lens_optimize(s: Settings):
    """Lens optimisation by Dr.Jit gradients of the real-ray kernel: a singlet's bending and a cemented achromat's
    curvatures at f/10 against third-order theory, with the thickness and higher-order shifts stated."""
    rows = []
    # ---- (a) the singlet's bending
    p = singlet()
    n = p.surfaces[1].medium.n_d
    trend = _trend(p, SINGLET_VARIABLES, lambda _p, v: _shape(v))
    q10 = trend[0]
    q0, extrapolation_error, higher = _shifts(trend)
    q_thin = minimum_spherical_shape(n)
    q_thick = singlet_third_order(p)
    thickness = q_thick - q_thin
    precision = max(r["precision"] for r in trend)
    timing = {f"f/{r['f_number']:g}": {"evaluations": r["evaluations"], "seconds": round(r["seconds"], 3)}
              for r in trend}
    rows.append(claim(
        "lens_optimize_singlet_bending", "singlet at f/10 (N-BK7, 2 mm, f = 100 mm): the optimum bending for least RMS "
        "spot is Welford's third-order q_min = -2(n^2-1)p/(n+2), within the stated thickness and higher-order shifts",
        measured=q10["value"], stderr=0.0, predicted=q_thin, unit="shape factor",
        model_error=abs(thickness) + abs(higher) + extrapolation_error + precision,
        evidence_note=f"real rays through the lens camera's kernel (Float64, Dr.Jit gradients, L-BFGS-B; 8 Gauss rings "
                      f"x 12 azimuths, best focus); thickness shift {thickness:+.6f} (the thick lens's Seidel optimum "
                      f"{q_thick:.6f}), higher-order shift {higher:+.6f} (1/N^2 trend over f/10, f/20, f/40), "
                      f"extrapolation error {extrapolation_error:.1e}, optimiser {precision:.1e}",
        thickness_shift=thickness, higher_order_shift=higher, trend=[{k: r[k] for k in ("f_number", "value")}
                                                                     for r in trend], timing=timing))
    rows.append(claim(
        "lens_optimize_singlet_third_order", "singlet: the real-ray optimum extrapolated to zero aperture is the thick "
        "lens's third-order (Seidel) optimum", measured=q0, stderr=0.0, predicted=q_thick, unit="shape factor",
        model_error=extrapolation_error + precision,
        evidence_note=f"Richardson extrapolation of the f/20 and f/40 optima in 1/N^2; its error is the difference "
                      f"from the (f/10, f/20) extrapolation ({extrapolation_error:.1e}); the prediction minimises "
                      "S_I = -sum A^2 y Delta(u/n) on the paraxial marginal ray with the same focal-length solve"))
    # ---- (b) the cemented achromat
    p = achromat()
    v1, v2 = p.surfaces[1].medium.abbe_number(), p.surfaces[2].medium.abbe_number()
    trend = _trend(p, ACHROMAT_VARIABLES, _crown_power, ACHROMAT_WAVELENGTHS)
    first = trend[0]
    phi0, extrapolation_error, higher = _shifts(trend)
    phi_thin = achromat_powers(1.0 / FOCAL_LENGTH, v1, v2)[0] * FOCAL_LENGTH
    radii = trend[-1]["radii_mm"]
    phi_thick = achromat_third_order(p, 1.0 / (radii["surfaces.1.radius"] * MM),
                                     1.0 / (radii["surfaces.2.radius"] * MM))
    thickness = phi_thick - phi_thin
    precision = max(r["precision"] for r in trend)
    rows.append(claim(
        "lens_optimize_achromat_powers", "cemented achromat at f/10 (N-BK7 / N-F2, f = 100 mm): the optimum curvatures "
        "for least F+C RMS spot give the crown the power of the thin-lens condition phi1/V1 + phi2/V2 = 0, within the "
        "stated thickness and higher-order shifts", measured=first["value"], stderr=0.0, predicted=phi_thin,
        unit="phi_1 f", model_error=abs(thickness) + abs(higher) + extrapolation_error + precision,
        evidence_note=f"real rays (F and C lines, equal weights) through the kernel, first two radii free, the last "
                      f"solved for f; V_1 = {v1:.4f}, V_2 = {v2:.4f}; thickness shift {thickness:+.6f} (the thick "
                      f"third-order achromat {phi_thick:.6f}), higher-order shift {higher:+.6f} (1/N^2 trend), "
                      f"extrapolation error {extrapolation_error:.1e}, optimiser {precision:.1e}",
        thickness_shift=thickness, higher_order_shift=higher, radii_mm=first["radii_mm"],
        trend=[{k: r[k] for k in ("f_number", "value")} for r in trend]))
    rows.append(claim(
        "lens_optimize_achromat_third_order", "cemented achromat: the real-ray optimum extrapolated to zero aperture "
        "is the thick lens's third-order achromat", measured=phi0, stderr=0.0, predicted=phi_thick, unit="phi_1 f",
        model_error=extrapolation_error + precision,
        evidence_note="Richardson extrapolation (f/20, f/40) in 1/N^2, its error from the (f/10, f/20) one; the "
                      "prediction: paraxial F and C back foci equal, sum over F, C of (S_I/u')^2 least"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- optiland
OPTILAND_RINGS = {True: 8, False: 16}
"""optiland's hexapolar rings (quick run, full run); imageform's optimiser takes the same pattern for the
comparison."""

OPTILAND_TOLERANCE = 1e-12
"""``tol`` of optiland's optimiser: scipy's L-BFGS-B stops when an iteration lowers the merit by less than ``tol
max(|f|, 1)``. Its merit (the sum of the squared RMS radii in mm^2, ~1e-8 here) is far below 1, so the stop is
an absolute decrease of 1e-12 mm^2."""

OPTILAND_STALL = 10.0
"""The merit's excess over the optimum when L-BFGS-B stops, in units of its last decrease: a linearly convergent
method with rate ``r`` leaves ``r / (1 - r)`` times the last decrease, 9 for ``r = 0.9`` (a slow rate, for a
bound)."""

OPTILAND_STARTS = (1.0, 1.25, 1.1)
"""optiland runs from the starting lens and from its free radii scaled by 1.25 and 1.1 (starts that lead to the
same optimum: the achromat has a second bending solution), and the spread of the optima measures its optimiser's
precision (finite-difference gradients)."""


def optiland_optimum(p, variables, wavelengths, rings, start_scale=1.0):
    """optiland's optimiser on the problem: its RMS-spot operand(s) on the image plane (hexapolar ``rings``), the
    radii of ``variables`` (starting at ``start_scale`` times the prescription's) and the image distance free, the
    last radius held by its marginal-ray-angle solve (``u' = -D_EP / 2f``). Returns (the optimised radii in m by
    key, seconds)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from optiland import optic
        from optiland.materials import Material
        from optiland.optimization import OptimizationProblem, OptimizerGeneric

        epd = FOCAL_LENGTH / F_NUMBER
        op = optic.Optic()
        op.add_surface(index=0, thickness=math.inf)
        last = len(p.surfaces)
        for i, s in enumerate(p.surfaces, 1):
            thickness = s.thickness if i < last else real_lens.first_order(p).back_focal_distance
            scale = start_scale if f"surfaces.{i - 1}.radius" in variables else 1.0
            kwargs = {"index": i, "radius": scale * s.radius / MM if s.radius else math.inf,
                      "thickness": thickness / MM, "is_stop": s.stop}
            if not s.medium.is_air:
                kwargs["material"] = Material(s.medium.name.split(":", 1)[1], reference="schott")
            op.add_surface(**kwargs)
        op.add_surface(index=last + 1)
        op.set_aperture(aperture_type="EPD", value=epd / MM)
        op.set_field_type("angle")
        op.add_field(y=0.0)
        op.add_wavelength(value=D_LINE * 1e6, is_primary=True)
        for lam in wavelengths:
            if lam != D_LINE:
                op.add_wavelength(value=lam * 1e6)
        op.solves.add("marginal_ray_angle", last, -epd / 2 / FOCAL_LENGTH)
        problem = OptimizationProblem()
        for lam in wavelengths:
            problem.add_operand(operand_type="rms_spot_size", target=0.0, weight=1.0,
                                input_data={"optic": op, "surface_number": -1, "Hx": 0.0, "Hy": 0.0,
                                            "num_rays": rings, "wavelength": lam * 1e6, "distribution": "hexapolar"})
        for key in variables:
            problem.add_variable(op, "radius", surface_number=int(key.split(".")[1]) + 1)
        problem.add_variable(op, "thickness", surface_number=last)
        start = time.perf_counter()
        OptimizerGeneric(problem).optimize(method="L-BFGS-B", tol=OPTILAND_TOLERANCE, disp=False, maxiter=500)
        seconds = time.perf_counter() - start
        radii = {f"surfaces.{k}.radius": float(op.surface_group.surfaces[k + 1].geometry.radius) * MM
                 for k in range(len(p.surfaces)) if not p.surfaces[k].stop}
        return radii, seconds


def _stall_range(m, values, quantity, p, excess):
    """How far ``quantity`` can move among the lenses whose mean-square merit exceeds the optimum at ``values`` by
    ``excess`` (m^2): ``sqrt(2 excess q' H^-1 q')`` with the Hessian ``H`` of the mean square (central differences
    of the Dr.Jit gradient; ``H = 2 rms H_rms`` at the optimum) and ``q'`` the quantity's gradient, both in the
    merit's scaled variables."""
    x = np.array([m.scale / values[v.key] for v in m.variables])
    n, h = len(x), 1e-4

    def grad_ms(y):
        rms, g = m.evaluate(y)
        return 2.0 * rms * g

    hessian = np.zeros((n, n))
    dq = np.zeros(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        hessian[:, j] = (grad_ms(x + e) - grad_ms(x - e)) / (2 * h)
        dq[j] = (quantity(p, m.values(x + e)) - quantity(p, m.values(x - e))) / (2 * h)
    hessian = 0.5 * (hessian + hessian.T)
    return math.sqrt(2.0 * excess * float(dq @ np.linalg.solve(hessian, dq)))


@experiment(claims=("lens_optimize_singlet_optiland", "lens_optimize_achromat_optiland"))
def lens_optimize_optiland(s: Settings):
    """The singlet's bending and the achromat's curvatures at f/10 by optiland's optimiser, against imageform's
    optimum on the same (hexapolar) pupil sampling (evidence: an outside program)."""
    import optiland  # noqa: F401, PLC0415  (a missing optiland skips the experiment)

    rows = []
    rings = OPTILAND_RINGS[bool(s.quick)]
    for name, build, variables, wavelengths, quantity, unit in (
            ("singlet", singlet, SINGLET_VARIABLES, (D_LINE,), lambda _p, v: _shape(v), "shape factor"),
            ("achromat", achromat, ACHROMAT_VARIABLES, ACHROMAT_WAVELENGTHS, _crown_power, "phi_1 f")):
        p = build()
        m = SpotMerit(p, list(variables), focal_length=FOCAL_LENGTH, f_number=F_NUMBER, wavelengths=wavelengths,
                      rings=rings, pupil="hexapolar")
        same = minimise(m)
        # optiland's merit is the sum over wavelengths of each one's squared RMS radius (mm^2): on axis, the number
        # of wavelengths times the mean square of this merit (m^2)
        excess = OPTILAND_STALL * OPTILAND_TOLERANCE * MM**2 / len(wavelengths)
        stall = _stall_range(m, same.values, quantity, p, excess)
        gauss = optimization(p, list(variables), focal_length=FOCAL_LENGTH, f_number=F_NUMBER,
                             wavelengths=wavelengths)
        mine = quantity(p, same.values)
        precision = _uncertainty(quantity, p, same.values, same.remaining)
        runs = [optiland_optimum(p, variables, wavelengths, rings, scale) for scale in OPTILAND_STARTS]
        theirs = [quantity(p, radii) for radii, _ in runs]
        spread = max(theirs) - min(theirs)
        bias = mine - quantity(p, gauss.values)
        rows.append(claim(
            f"lens_optimize_{name}_optiland", f"{name} at f/10: optiland's optimiser finds the optimum imageform's "
            "gradient optimiser finds on the same pupil sampling", measured=sum(theirs) / len(theirs), stderr=0.0,
            predicted=mine, unit=unit, model_error=stall + 2.0 * spread + precision, evidence="outside",
            evidence_note=f"optiland 0.6: L-BFGS-B with finite-difference gradients on its rms_spot_size operand "
                          f"(hexapolar, {rings} rings), the image distance free, its marginal-ray-angle solve on the "
                          f"last radius; mean of {len(theirs)} starts ({', '.join(f'{t:.7f}' for t in theirs)}; "
                          f"{runs[0][1]:.1f} s each); the model error: where its stopping rule (tol = 1e-12 mm^2 of "
                          f"decrease) may leave it ({stall:.1e}), twice the starts' spread, and imageform's "
                          f"remaining step. imageform on the same rays: {same.evaluations} evaluations, "
                          f"{same.seconds:.2f} s; the hexapolar pattern's own bias against the converged Gauss rings "
                          f"is {bias:+.2e}", optiland_seconds=runs[0][1], imageform_seconds=same.seconds,
            hexapolar_bias=bias))
    return Outcome(rows, {})
