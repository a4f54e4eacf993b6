"""
Inverse rendering: the camera set-up that reproduces a photo
============================================================

:func:`fit` recovers scalar scene keys (for a chart photo: ``camera.image_distance``,
``camera.f_number`` and the chart's distance ``objects.0.center.2``) from a film
``photo`` by minimising the image difference

    L(x) = < (I(x) - photo)^2 >            (mean over the pixels)

with its gradient from reverse-mode automatic differentiation of the render
(:func:`imageform.gradient` with ``L`` as the loss). The descent (:func:`descend`) is
quasi-Newton (BFGS) on the keys' logarithms ``u = ln(x / x_start)`` (the three keys
differ by orders of magnitude in their units), with a backtracking line search on
``L`` alone. Every evaluation uses the same seed (common random numbers), so ``L`` is
one smooth function; its gradient comes from samples of its own (unbiased, noisy), so it
sets the directions but is not held to the values (scipy's L-BFGS-B, whose line search
demands consistent values and gradients, stalled on this noise); a descent that finds no
decrease before it converges starts again from its best point. The photo's own noise
and the fit's samples make the recovered values scatter: the spread over seeds is their
error.

What a chart photo determines (thin lens of known focal length ``f``, chart of known
luminance): three things of the image,

- its scale, the magnification ``m = S_I / S_O`` (image over chart distance, along the
  chief ray): ``image_distance`` and the chart distance change it together;
- its brightness, ``E ~ pi L / (4 N^2) (f / S_I)^2`` (the working f-number ``N S_I / f``):
  ``f_number`` and ``image_distance`` together;
- its blur, the disk ``C = D |1 - S_I / S_I'|`` (notes eq. 17) with ``D = f / N`` and ``S_I'``
  the chart's image: all three.

Three observables for three unknowns, so the set-up is identifiable when the chart has
scale features across the film (a checkerboard's edges; a Siemens star's spokes are the same
at every scale, only its rim gives one), the luminance is known and
the film is defocused enough for the blur to be measured (at perfect focus the blur's
derivative vanishes and the chart distance is known only through ``m``). The blur is
symmetric about focus: a film behind the chart's image and one as far in front give the
same disk, so the fit must start on the right side of focus (a mirror solution exists).

References
----------
J. Nocedal, S. J. Wright, Numerical Optimization, 2nd ed. (Springer 2006), algorithm 6.1 (BFGS) and 3.1
(backtracking line search).
:cite:`Notes` Optics notes, eqs. (4), (13), (17), (27).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..progress import progress as progress_bar
from ..scene.gradient import gradient
from ..scene.render import _integer
from ..scene.schema import MAX_SPP, Scene, load_scene
from .focus import batch_films, batch_seeds, check_differentiable, key_value, scene_with
from .optimum import (
    DEFAULT_MAX_TIME,
    PRIMAL_SHARE,
    VERIFY_BATCHES,
    Verification,
    check_time,
    duration_text,
    evaluation_seconds,
    verify_optimum,
)

__all__ = ["FitResult", "fit", "descend", "image_difference", "MAX_EVALUATIONS", "FIRST_STEP", "RELATIVE_TOLERANCE"]

MAX_EVALUATIONS = 40
"""Loss-and-gradient evaluations :func:`fit` may spend at most."""

RESTART_GAIN = 1e-6
"""A fresh descent from the best point that lowers the difference by less than this fraction ends the fit."""

FIRST_STEP = 0.01
"""The first step changes every key by this fraction (1 %)."""

RELATIVE_TOLERANCE = 2e-5
"""The descent stops when a step changes no key by more than this fraction."""

ARMIJO, BACKTRACK, LINE_SEARCH_TRIALS = 1e-4, 0.3, 4
"""Sufficient decrease of the line search (Nocedal and Wright's c1), its step reduction and its trials (after
four, the direction is given up: the metric starts again, or the search ends)."""


def image_difference(target):
    """The loss ``mean((I - target)^2)`` of a film ``target`` (H x W), for :func:`imageform.gradient` (a Dr.Jit
    tensor H x W x 1 in, a Dr.Jit scalar out) and for numpy films alike.

    >>> loss = image_difference(np.ones((2, 2)))
    >>> float(loss(np.zeros((2, 2, 1))))
    1.0
    """
    target = np.asarray(target, dtype=np.float32)
    if target.ndim != 2:
        raise ValueError(f"photo has shape {target.shape!r}: must be an H x W film (its Y channel)")

    def loss(image):
        if isinstance(image, np.ndarray):
            return float(np.mean((image[..., 0] - target) ** 2))
        import drjit as dr

        reference = type(image)(target[..., None])
        difference = image - reference
        return dr.mean(difference * difference, axis=None)

    return loss


@dataclass
class FitResult:
    """What :func:`fit` recovered: ``values`` ({key: value in the file's unit}), the loss there, the evaluations,
    ``converged`` (True only where the descent converged and the values were verified to be a minimum,
    :func:`imageform.procedures.optimum.verify_optimum`) and else the ``reason``, the descent's ``message``, every
    ``(values, loss)`` evaluated, the verification's numbers and the estimate of the seconds checked before."""

    values: dict
    loss: float
    evaluations: int
    converged: bool
    message: str = ""
    history: list = field(default_factory=list)
    reason: str = ""
    verification: Verification | None = None
    estimated_seconds: float = math.nan

    def to_json(self) -> dict:
        out = {"values": dict(self.values), "loss": self.loss, "evaluations": self.evaluations,
               "converged": bool(self.converged), "reason": self.reason, "message": self.message}
        if self.verification is not None:
            out["verification"] = self.verification.to_json()
        return out


def fit(photo, scene, keys, *, start=None, spp: int | None = None, seed: int | None = None,
        max_evaluations: int = MAX_EVALUATIONS, max_time: float = DEFAULT_MAX_TIME,
        progress: bool | None = None) -> FitResult:
    """Recover ``keys`` of ``scene`` from the film ``photo`` by gradient descent on the image difference.

    Parameters
    ----------
    photo : numpy.ndarray or Image
        The film to reproduce, H x W (an :class:`~imageform.image.Image`'s Y channel is taken).
    scene : Scene, str or dict
        The set-up, with the same film; its values of ``keys`` are the start unless ``start`` is given.
    keys : list of str
        Differentiable scene keys (:func:`imageform.scene.gradient.differentiable_keys`).
    start : dict, optional
        ``{key: value}`` (file units) to start from.
    spp, seed : int, optional
        Samples per pixel and seed of every evaluation (common random numbers).
    max_evaluations : int
        Loss-and-gradient evaluations at most.
    max_time : float
        Seconds the fit may be estimated to take (tiny evaluations of the scene measure the cost of one,
        :func:`imageform.procedures.optimum.evaluation_seconds`; every evaluation it may spend and the
        verification's renders, each :data:`~imageform.procedures.optimum.PRIMAL_SHARE` of one); more is
        refused before work.
    progress : bool or None
        Show the progress and the estimate on standard error (``None``: when it is a terminal).

    Returns
    -------
    FitResult
        ``converged`` only where the loss at the values is lower than at each key moved by
        :data:`FIRST_STEP` (1 %) either way by more than ``k`` standard errors (:data:`~imageform.procedures.
        optimum.VERIFY_BATCHES` batches, the family-wise rate shared by the ``2 n`` sides).
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if hasattr(photo, "channels"):
        photo = photo.channel("Y")
    photo = np.asarray(photo, dtype=np.float64)
    w, h = scene.camera.model.film.pixels
    if photo.shape != (h, w):
        raise ValueError(f"photo has shape {photo.shape!r}: must be the scene's film, {h} x {w} (H x W)")
    if isinstance(keys, str) or not keys:
        raise ValueError(f"keys = {keys!r} is invalid: must be a non-empty list of scene keys")
    keys = list(keys)
    start = dict(start or {})
    for name in start:
        if name not in keys:
            raise ValueError(f"start names {name!r}, which is not one of keys = {keys!r}")
    values = [key_value(scene, k, f"keys[{i}]") for i, k in enumerate(keys)]   # each key named as given
    x0 = np.array([float(start[k]) if k in start else v for k, v in zip(keys, values, strict=True)])
    if not np.all(x0 != 0):
        raise ValueError(f"start = {dict(zip(keys, x0.tolist(), strict=True))!r} is invalid: the fit moves each "
                         "key relative to its start, which must not be 0")
    for i, name in enumerate(keys):
        check_differentiable(scene, name, f"keys[{i}]")
    max_time = check_time(max_time)
    spp = _integer(scene.render.spp if spp is None else spp, "spp", 1, MAX_SPP)
    seed = _integer(scene.render.seed if seed is None else seed, "seed", 0, 2**31 - 1)
    loss = image_difference(photo)
    # before work: the cost of the evaluations, measured on tiny ones at the start
    per_evaluation = evaluation_seconds(
        lambda n: _timed(lambda: gradient(_scene_at(scene, keys, x0), keys, spp=n, seed=seed, loss=loss)), spp, w * h)
    points = 2 * len(keys) + 1
    estimate = per_evaluation * (max_evaluations + points * VERIFY_BATCHES * PRIMAL_SHARE)
    if estimate > max_time:
        raise ValueError(f"spp = {spp}: the fit is estimated at {duration_text(estimate)} (up to {max_evaluations} "
                         f"evaluations and a verification, {duration_text(per_evaluation)} each on {w} x {h} px, "
                         f"measured on tiny evaluations of this scene), more than max_time = {max_time:g} s: lower "
                         "spp or allow more time")
    with progress_bar(max_evaluations + points, f"fit: estimated {duration_text(estimate)};",
                      counter="{done}/{total} evaluations",
                      quiet=not (sys.stderr.isatty() if progress is None else progress)) as bar:
        return _fit(scene, keys, spp, seed, loss, x0, max_evaluations, estimate, bar)


def _fit(scene, keys, spp, seed, loss, x0, max_evaluations, estimate, bar) -> FitResult:
    """The descent, its restarts and the verification of :func:`fit` (checked input; ``bar`` its progress)."""
    history = []
    origin = [x0]

    def evaluate(u):
        x = origin[0] * np.exp(u)
        value, grads = gradient(_scene_at(scene, keys, x), keys, spp=spp, seed=seed, loss=loss)
        history.append((dict(zip(keys, x.tolist(), strict=True)), float(value)))
        if bar.done < max_evaluations:
            bar.advance()
        return float(value), np.array([grads[k] for k in keys]) * x     # d loss / d u = d loss / d x * x

    # a descent that gives up short of convergence (no decrease along a noisy direction) starts again from the
    # best point so far, with a fresh metric, while evaluations remain
    previous = math.inf
    while True:
        _, converged, message = descend(evaluate, len(keys), max_evaluations=max_evaluations - len(history))
        best, lowest = min(history, key=lambda row: row[1])
        if not lowest < previous * (1 - RESTART_GAIN):
            converged, message = True, "converged: a fresh descent from the best point found no lower difference"
        if converged or len(history) + 2 > max_evaluations:
            break
        previous = lowest
        origin[0] = np.array([best[k] for k in keys])
    best = min(range(len(history)), key=lambda i: history[i][1])
    values, value = history[best]
    if bar.done < max_evaluations:                      # the evaluations the fit did not need
        bar.advance(max_evaluations - bar.done)
    verification, reason = None, ""
    if not converged:
        reason = f"no convergence in {len(history)} evaluations ({message}): the values are not a verified minimum"
    else:
        seeds = batch_seeds(seed)
        x_best = np.array([values[k] for k in keys])

        def batch_losses(x):
            films = batch_films(_scene_at(scene, keys, x), spp, seeds)
            bar.advance()
            return [loss(film[..., None]) for film in films]

        centre = batch_losses(x_best)
        sides = {}
        for i, name in enumerate(keys):
            for sign in (-1.0, 1.0):
                moved = x_best.copy()
                moved[i] *= math.exp(sign * FIRST_STEP)
                sides[f"{name} x exp({sign * FIRST_STEP:+g})"] = batch_losses(moved)
        verification = verify_optimum(centre, sides, step=FIRST_STEP, maximum=False, what="the image difference")
        reason = verification.reason
    return FitResult(values=values, loss=value, evaluations=len(history),
                     converged=converged and verification is not None and verification.converged, message=message,
                     history=history, reason=reason, verification=verification, estimated_seconds=estimate)


def _timed(call) -> float:
    begin = time.perf_counter()
    call()
    return time.perf_counter() - begin


def descend(evaluate, n: int, *, max_evaluations: int = MAX_EVALUATIONS, first_step: float = FIRST_STEP,
            tolerance: float = RELATIVE_TOLERANCE):
    """Minimise ``evaluate(u) -> (value, gradient)`` from ``u = 0`` (``n`` variables) by BFGS with a backtracking
    (Armijo) line search on the values alone.

    The values come from one seed (common random numbers: a smooth function); the gradients from Monte Carlo
    samples of their own, unbiased but noisy, so they set the directions and the curvature updates but are not
    held to the values (no Wolfe curvature test; an update with ``s.y <= 0`` is skipped). The first step moves
    the largest variable by ``first_step``; the search stops when a step moves none by more than ``tolerance``.
    Returns ``(u, converged, message)``.

    >>> u, ok, _ = descend(lambda u: (float((u[0] - 0.3) ** 2 + 10 * (u[1] + u[0]) ** 2),
    ...                               np.array([2 * (u[0] - 0.3) + 20 * (u[1] + u[0]), 20 * (u[1] + u[0])])), 2)
    >>> ok, [round(float(x), 5) for x in u]
    (True, [0.3, -0.3])
    """
    u = np.zeros(n)
    f, g = evaluate(u)
    count = 1

    def metric(g):
        # a diagonal start: the first step moves each variable by first_step (their gradients differ by orders
        # of magnitude: a key that barely changes the image would otherwise not move)
        # (a variable whose gradient is near 0 there gets the step of one with a thousandth of the largest)
        size = np.abs(g)
        return np.diag(first_step / np.maximum(size, 1e-3 * max(float(size.max()), 1e-300)))

    inverse_hessian, fresh = metric(g), True
    while count < max_evaluations:
        direction = -inverse_hessian @ g
        slope = float(g @ direction)
        if slope >= 0:                                   # not a descent direction (noise): restart the metric
            inverse_hessian, fresh = metric(g), True
            direction = -inverse_hessian @ g
            slope = float(g @ direction)
        alpha, accepted = 1.0, False
        for _ in range(LINE_SEARCH_TRIALS):
            if count >= max_evaluations:
                break
            trial = u + alpha * direction
            f_new, g_new = evaluate(trial)
            count += 1
            if f_new <= f + ARMIJO * alpha * slope:
                accepted = True
                break
            alpha *= BACKTRACK
            if np.max(np.abs(alpha * direction)) < tolerance:
                break
        if not accepted:
            if fresh:                                    # even the fresh diagonal metric finds no decrease
                return u, np.max(np.abs(alpha * direction)) < tolerance, "no decrease along the last direction"
            inverse_hessian, fresh = metric(g), True     # the curvature updates took up noise: start again
            continue
        fresh = False
        step, change = trial - u, g_new - g
        u, f, g = trial, f_new, g_new
        if np.max(np.abs(step)) < tolerance:
            return u, True, "converged: the last step moved no key by more than the tolerance"
        curvature = float(step @ change)
        if curvature > 0:
            rho = 1.0 / curvature
            eye = np.eye(n)
            inverse_hessian = ((eye - rho * np.outer(step, change)) @ inverse_hessian
                               @ (eye - rho * np.outer(change, step)) + rho * np.outer(step, step))
    return u, False, f"stopped after {count} evaluations"


def _scene_at(scene, keys, values):
    for name, value in zip(keys, values, strict=True):
        scene = scene_with(scene, name, float(value))
    return scene
