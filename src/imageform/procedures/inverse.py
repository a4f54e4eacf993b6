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
from dataclasses import dataclass, field

import numpy as np

from ..scene.schema import Scene, load_scene
from .focus import key_value, scene_with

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
        import drjit as dr  # noqa: PLC0415

        reference = type(image)(target[..., None])
        difference = image - reference
        return dr.mean(difference * difference, axis=None)

    return loss


@dataclass
class FitResult:
    """What :func:`fit` recovered: ``values`` ({key: value in the file's unit}), the loss there, the evaluations,
    whether L-BFGS-B reported convergence, and every ``(values, loss)`` evaluated."""

    values: dict
    loss: float
    evaluations: int
    converged: bool
    message: str = ""
    history: list = field(default_factory=list)


def fit(photo, scene, keys, *, start=None, spp: int | None = None, seed: int | None = None,
        max_evaluations: int = MAX_EVALUATIONS) -> FitResult:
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

    Returns
    -------
    FitResult
    """
    from ..scene.gradient import differentiable_keys, gradient  # noqa: PLC0415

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
    base = _scene_at(scene, keys, x0)
    valid = differentiable_keys(base)
    for name in keys:
        if name not in valid:
            raise ValueError(f"keys: {name!r} is not a differentiable key of this scene; valid: {', '.join(valid)}")
    loss = image_difference(photo)
    history = []
    origin = [x0]

    def evaluate(u):
        x = origin[0] * np.exp(u)
        value, grads = gradient(_scene_at(scene, keys, x), keys, spp=spp, seed=seed, loss=loss)
        history.append((dict(zip(keys, x.tolist(), strict=True)), float(value)))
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
    return FitResult(values=values, loss=value, evaluations=len(history), converged=converged, message=message,
                     history=history)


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
