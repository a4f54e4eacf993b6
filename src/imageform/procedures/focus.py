"""
Autofocus by gradient: the key value that maximises the image's sharpness
=========================================================================

:func:`focus` finds the value of one scalar scene key (by default
``camera.image_distance``) that maximises the **sharpness** of the rendered
film in a region: the mean squared image gradient (:func:`sharpness`),

    S = < (I[i, j+1] - I[i, j])^2 > + < (I[i+1, j] - I[i, j])^2 >

over the neighbouring pixel pairs of the region (the film's unit squared, per
pixel squared). Defocus spreads every edge over the blur circle and lowers
``S``; the sharpest film has the largest ``S`` (Tenengrad / energy-of-gradient
focus measures, Krotkov 1988; Subbarao et al. 1993).

The search works on ``S'(x) = dS/dx``, which :func:`imageform.gradient` gives
by automatic differentiation through the camera (reverse mode with ``S`` as
the loss; one render's samples give ``S`` and ``S'`` together). Every
evaluation uses the same seed and sample count (common random numbers), so the
Monte Carlo noise is one fixed, smooth function of ``x`` instead of new noise at
every step: the search converges to the optimum of that seed's ``S``, and
the spread over seeds is the estimate's standard error.

:func:`maximise` is the 1-D search, on values and derivatives:

1. **bracket**: step from the start in the direction of ``sign S'``, each
   step twice the last, or the (shorter) step to the maximum of the cubic
   through the last two points, until ``S'`` changes sign (a maximum lies
   between);
2. **refine**: the maximum of the cubic through the bracket's ends (values and
   derivatives), safeguarded: the secant root of ``S'`` where the cubic's
   maximum falls outside the bracket's middle 90 %, the midpoint after two
   steps that did not halve the bracket (in the manner of Moré and Thuente's
   line search); it stops when a step is shorter than ``tolerance``.

Sharpness curves are peaked (small derivatives in the far tails, steep ones
near the optimum), which a secant on ``S'`` alone crosses slowly; the cubic
uses ``S`` as well. From three depths of focus away it takes 5-8 evaluations.

References
----------
E. Krotkov, "Focusing", Int. J. Computer Vision 1 (1988) 223-237 (gradient-energy focus measures).
M. Subbarao, T. Choi, A. Nikzad, "Focusing techniques", Opt. Eng. 32 (1993) 2824-2836.
J. J. Moré, D. J. Thuente, "Line search algorithms with guaranteed sufficient decrease", ACM Trans. Math.
Software 20 (1994) 286-307 (safeguarded cubic steps).
J. Nocedal, S. J. Wright, Numerical Optimization, 2nd ed. (Springer 2006), eq. (3.59) (the cubic's minimum).
:cite:`Notes` Optics notes, "Thin Lens Depth of Field", eq. (17): the blur ``C = D |1 - S_I / S_I'|``.
"""

from __future__ import annotations

import copy
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..keys import set_key
from ..optics.depth_of_field import depth_of_focus
from ..progress import progress as progress_bar
from ..scene.files import absolute_paths
from ..scene.gradient import CAMERA_KEYS_DIFFERENTIABLE, GradientSetup, differentiable_keys, gradient, primal
from ..scene.render import _integer, render
from ..scene.schema import MAX_SPP, Scene, SceneError, load_scene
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

__all__ = ["FocusResult", "Maximum", "DEFAULT_KEY", "MAX_EVALUATIONS", "DEFAULT_TOLERANCE_DOF", "sharpness",
           "region_pixels", "parse_region", "key_value", "scene_with", "default_step",
           "maximise", "cubic_maximum", "focus", "through_focus", "parabola_vertex", "check_differentiable",
           "batch_seeds", "batch_films"]

DEFAULT_KEY = "camera.image_distance"
"""The key :func:`focus` moves unless told otherwise (the film's distance behind the lens, mm)."""

MAX_EVALUATIONS = 12
"""Derivative evaluations :func:`focus` may spend at most (each one reverse-mode gradient)."""

DEFAULT_TOLERANCE_DOF = 0.02
"""Default convergence step of the film distance, in depths of focus of a one-pixel circle (a fifth of the
tenth that the validation asks of the result: the search's own error is small beside the Monte Carlo spread)."""

STEP_DOF = 1.0
"""Default first step of the film distance, in depths of focus of a one-pixel circle."""

STEP_FRACTION = 0.01
"""Default first step of other keys: this fraction of the key's value (or 1 of its unit at 0)."""

# keys that exclude each other in the [camera] table: setting one drops the others (sweeps do the same by hand)
_EXCLUSIVE = ({"image_distance", "focus_distance"}, {"f_number", "stop_diameter", "aperture_diameter"})


# --------------------------------------------------------------------------------------------- the metric
def _plane(image):
    """The 2-D luminance plane of ``image``: an :class:`~imageform.image.Image`, a numpy array (H x W or
    H x W x C, Y last as in the contract's channel order) or a Dr.Jit tensor of the same shapes."""
    data = image.data if hasattr(image, "channels") else image       # an Image; a numpy array's .data is a buffer
    if len(data.shape) == 3:
        data = data[:, :, data.shape[2] - 1]
    if len(data.shape) != 2:
        raise ValueError(f"image has shape {tuple(data.shape)!r}: must be H x W or H x W x C")
    return data


def sharpness(image, rows=slice(None), cols=slice(None)):
    """Mean squared image gradient of the film in ``rows`` x ``cols`` (the film's unit squared per pixel^2).

    ``S = <(I[i, j+1] - I[i, j])^2> + <(I[i+1, j] - I[i, j])^2>``, each mean over the neighbouring pairs
    inside the region. Works on numpy arrays (returns a float) and on Dr.Jit tensors (returns a Dr.Jit
    scalar that can be differentiated: the loss of :func:`imageform.gradient`).

    Parameters
    ----------
    image : Image, numpy.ndarray or drjit tensor
        H x W (or H x W x C, luminance last) film.
    rows, cols : slice
        The region (:func:`region_pixels`); at least 2 x 2 pixels.

    Examples
    --------
    >>> edge = np.zeros((4, 4)); edge[:, 2:] = 1.0
    >>> float(sharpness(edge))             # one step of 1 in each of the 4 rows' 3 pairs; no vertical change
    0.3333333333333333
    """
    plane = _plane(image)[rows, cols]
    if plane.shape[0] < 2 or plane.shape[1] < 2:
        raise ValueError(f"region has {plane.shape[1]} x {plane.shape[0]} pixels: must be at least 2 x 2")
    du = plane[:, 1:] - plane[:, :-1]
    dv = plane[1:, :] - plane[:-1, :]
    if isinstance(plane, np.ndarray):
        return float(np.mean(du * du) + np.mean(dv * dv))
    import drjit as dr

    return dr.mean(du * du, axis=None) + dr.mean(dv * dv, axis=None)


def parse_region(text: str) -> tuple[float, float, float, float]:
    """``"U0,V0,U1,V1"`` (mm on the film) as four floats (the ``--region`` of ``imageform focus``).

    >>> parse_region("-1,-0.5,1,0.5")
    (-1.0, -0.5, 1.0, 0.5)
    """
    parts = str(text).split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4 or not all(math.isfinite(x) for x in values):
        raise ValueError(f"--region = {text!r} is invalid: must be four numbers U0,V0,U1,V1 (mm on the film)")
    return values


def region_pixels(scene: Scene, region=None) -> tuple[slice, slice]:
    """``(rows, cols)`` of the pixels whose centres lie in ``region = (u0, v0, u1, v1)`` (mm on the film,
    ``u`` right, ``v`` up, the readout's image coordinates); ``None``: the whole film.

    Raises a one-line ``ValueError`` for a region that is not ordered, lies outside the film or holds fewer
    than 2 x 2 pixel centres.
    """
    film = scene.camera.model.film
    w, h = film.pixels
    if region is None:
        return slice(0, h), slice(0, w)
    u, v = (np.asarray(x) / 1e-3 for x in film.pixel_centres())
    try:
        u0, v0, u1, v1 = (float(x) for x in region)
    except (TypeError, ValueError):
        raise ValueError(f"region = {region!r} is invalid: must be four numbers (u0, v0, u1, v1) in mm") from None
    if not all(math.isfinite(x) for x in (u0, v0, u1, v1)) or not (u0 < u1 and v0 < v1):
        raise ValueError(f"region = {(u0, v0, u1, v1)!r} is invalid: must be finite with u0 < u1 and v0 < v1 (mm)")
    edges = (u.min() - 0.5 * film.width / w / 1e-3, v.min() - 0.5 * film.height / h / 1e-3,
             u.max() + 0.5 * film.width / w / 1e-3, v.max() + 0.5 * film.height / h / 1e-3)
    if u0 < edges[0] - 1e-9 or v0 < edges[1] - 1e-9 or u1 > edges[2] + 1e-9 or v1 > edges[3] + 1e-9:
        raise ValueError(f"region = {(u0, v0, u1, v1)!r} is out of range: must lie on the film, u in "
                         f"[{edges[0]:.6g}, {edges[2]:.6g}] and v in [{edges[1]:.6g}, {edges[3]:.6g}] mm")
    cols = np.flatnonzero((u >= u0) & (u <= u1))
    rows = np.flatnonzero((v >= v0) & (v <= v1))
    if len(cols) < 2 or len(rows) < 2:
        raise ValueError(f"region = {(u0, v0, u1, v1)!r} is out of range: it holds {len(cols)} x {len(rows)} pixel "
                         "centres, at least 2 x 2 are needed")
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


# --------------------------------------------------------------------------------------------- keys
def _lookup(table, key):
    node = table
    for part in key.split("."):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return None
    return node


def key_value(scene: Scene, key: str, where: str = "--key") -> float:
    """The current value of the scalar scene key ``key`` (dotted, as in sweeps), in the scene file's unit.

    Camera keys are read from the resolved camera table, so ``camera.image_distance`` is known also when the
    file gives ``focus_distance``. A key that is not a number of this scene is a one-line ``ValueError``.

    >>> scene = load_scene({"camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2,
    ...                                "focus_distance": 550, "film": {"width": 1, "height": 1, "pixels": [4, 4]}},
    ...                     "objects": [{"type": "plane", "center": [0, 0, 550], "size": [9, 9], "luminance": 1}]})
    >>> round(key_value(scene, "camera.image_distance"), 9)
    55.0
    """
    if not isinstance(key, str) or not key:
        raise ValueError(f"{where} = {key!r} is invalid: must be a dotted scene key such as {DEFAULT_KEY!r}")
    value = None
    if key.startswith("camera."):
        value = _lookup(scene.camera.table, key[len("camera."):])
    if value is None:
        value = _lookup(scene.raw, key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where} = {key!r} is invalid: it is not a number of this scene (keys are dotted names such "
                         f"as {DEFAULT_KEY!r}, 'camera.f_number' or 'objects.0.center.2')")
    return float(value)


def _base_folder(scene: Scene):
    files = [Path(p) for p in scene.input_files]
    return files[0].resolve().parent if files and files[0].suffix == ".toml" else None


def scene_with(scene: Scene, key: str, value: float) -> Scene:
    """A copy of ``scene`` with the dotted ``key`` set to ``value`` (file unit), re-validated.

    Setting a camera key drops the keys it excludes (``image_distance`` drops ``focus_distance``;
    ``f_number``, ``stop_diameter`` and ``aperture_diameter`` drop each other). Relative paths are made
    absolute against the scene file's folder.
    """
    folder = _base_folder(scene)
    raw = absolute_paths(scene.raw, folder) if folder is not None else copy.deepcopy(scene.raw)
    parts = key.split(".")
    if parts[0] == "camera" and len(parts) == 2 and isinstance(raw.get("camera"), dict):
        for group in _EXCLUSIVE:
            if parts[1] in group:
                for other in group - {parts[1]}:
                    raw["camera"].pop(other, None)
    set_key(raw, key, float(value))
    try:
        return load_scene(raw, name=scene.name)
    except SceneError as error:
        raise ValueError(f"{key} = {value!r} gives no valid scene: {error}") from None


# --------------------------------------------------------------------------------------------- scales
def _pixel_pitch(scene: Scene) -> float:
    film = scene.camera.model.film
    return max(film.width / film.pixels[0], film.height / film.pixels[1])


def default_step(scene: Scene, key: str) -> float:
    """First step of :func:`focus` (the key's file unit): one depth of focus of a one-pixel circle for the film
    distance, :data:`STEP_FRACTION` of the value otherwise."""
    value = key_value(scene, key)
    model = scene.camera.model
    if key == DEFAULT_KEY and model.kind != "pinhole":
        return STEP_DOF * depth_of_focus(value * 1e-3, _aperture(scene), _pixel_pitch(scene)) / 1e-3
    return STEP_FRACTION * abs(value) if value else 1.0


def _aperture(scene: Scene) -> float:
    """Aperture (m) whose cone makes the film-side blur: the lens of a thin-lens camera, the entrance pupil of
    a real lens (there the depth of focus only sets the first step)."""
    return float(scene.camera.model.aperture_diameter)


# --------------------------------------------------------------------------------------------- the search
@dataclass
class Maximum:
    """What :func:`maximise` found: the argument ``x``, the function's value at the evaluated point nearest to
    it, the evaluations spent, and every ``(x, value, derivative)`` evaluated in order."""

    x: float
    value: float
    evaluations: int
    history: list = field(default_factory=list)
    converged: bool = True


def cubic_maximum(x0, f0, g0, x1, f1, g1):
    """Argument of the maximum of the cubic through values ``f`` and derivatives ``g`` at ``x0`` and ``x1``, or
    ``None`` where that cubic has no maximum (Nocedal and Wright, Numerical Optimization, 2nd ed., eq. 3.59,
    for the minimum of ``-f``).

    >>> round(cubic_maximum(0.0, 0.0, 2.0, 2.0, 0.0, -2.0), 12)    # f = 2x - x^2: the parabola's vertex
    1.0
    """
    # minimum of phi = -f: d1 = phi'0 + phi'1 - 3 (phi0 - phi1) / (x0 - x1), d2 = sign(x1 - x0) sqrt(d1^2 - phi'0 phi'1)
    p0, p1, q0, q1 = -f0, -f1, -g0, -g1
    if x0 == x1:
        return None
    d1 = q0 + q1 - 3.0 * (p0 - p1) / (x0 - x1)
    disc = d1 * d1 - q0 * q1
    if disc < 0:
        return None
    d2 = math.copysign(math.sqrt(disc), x1 - x0)
    denominator = q1 - q0 + 2.0 * d2
    if denominator == 0:
        return None
    x = x1 - (x1 - x0) * (q1 + d2 - d1) / denominator
    return x if math.isfinite(x) else None


def maximise(evaluate, x0: float, step: float, *, tolerance: float, max_evaluations: int = MAX_EVALUATIONS,
             lower: float = -math.inf, upper: float = math.inf) -> Maximum:
    """Maximise a 1-D function from its values and derivatives: bracket by the derivative's sign, then refine.

    Bracketing steps uphill (in the direction of the derivative's sign) by twice the last step, or by the step
    to the maximum of the cubic through the last two points where that is shorter (at least two tolerances),
    until the derivative changes sign. Refining takes the cubic's maximum inside the bracket, the secant root of
    the derivative where the cubic falls outside its middle 90 %, and the bracket's midpoint after two steps
    that did not halve it (a safeguarded search in the manner of Moré and Thuente's line search).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x) -> (value, derivative)``; the same random numbers at every call (common random numbers).
    x0, step : float
        Start and first step (> 0).
    tolerance : float
        Converged when a step, or the bracket, is shorter than this (> 0).
    max_evaluations : int
        At most this many calls (>= 2); a search that runs out returns ``converged = False``.
    lower, upper : float
        Open bounds of ``x`` (a film distance must stay > 0): the bracket stops short of them.

    Examples
    --------
    >>> m = maximise(lambda x: (-(x - 3.0) ** 2, -2 * (x - 3.0)), 0.0, 0.5, tolerance=1e-9)
    >>> round(m.x, 9), m.evaluations <= 5
    (3.0, True)
    >>> m = maximise(lambda x: (1 / (1 + x * x), -2 * x / (1 + x * x) ** 2), 6.0, 0.2, tolerance=1e-6)
    >>> abs(m.x) < 1e-6, m.converged
    (True, True)
    """
    for name, x in (("step", step), ("tolerance", tolerance)):
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
            raise ValueError(f"{name} = {x!r} is out of range: must be a finite number > 0")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or max_evaluations < 2:
        raise ValueError(f"max_evaluations = {max_evaluations!r} is out of range: must be an integer >= 2")
    if not lower < x0 < upper:
        raise ValueError(f"x0 = {x0!r} is out of range: must lie in ({lower!r}, {upper!r})")
    history = []

    def call(x):
        f, g = evaluate(float(x))
        f, g = float(f), float(g)
        if not (math.isfinite(f) and math.isfinite(g)):
            raise ValueError(f"the function at x = {x!r} is {f!r} with derivative {g!r}: must be finite")
        history.append((float(x), f, g))
        return float(x), f, g

    def done(x, converged=True):
        nearest = min(history, key=lambda r: abs(r[0] - x))
        return Maximum(float(x), nearest[1], len(history), history, converged)

    a = call(x0)
    if a[2] == 0.0:
        return done(x0)
    direction = 1.0 if a[2] > 0 else -1.0
    h = float(step)
    # 1. bracket: walk uphill until the derivative changes sign
    while True:
        limit = upper if direction > 0 else lower
        x = a[0] + direction * h
        if not (lower < x < upper):
            x = a[0] + 0.5 * (limit - a[0])                # halfway to the bound: never on or past it
        if len(history) >= max_evaluations:
            return done(a[0], converged=False)
        b = call(x)
        if b[2] == 0.0:
            return done(b[0])
        if (b[2] > 0) != (a[2] > 0):
            break
        if abs(b[0] - a[0]) < tolerance:
            return done(b[0], converged=False)
        h_next = 2.0 * abs(b[0] - a[0])
        guess = cubic_maximum(*a, *b)
        if guess is not None and (guess - b[0]) * direction > 0:
            # 1.2 times the distance to the cubic's maximum, so that the step passes the root
            h_next = min(h_next, max(2.0 * tolerance, 1.2 * abs(guess - b[0])))
        a, h = b, h_next
    # 2. refine inside the bracket [a, b]: the derivatives at its ends have opposite signs
    last, slow = b[0], 0
    while len(history) < max_evaluations:
        lo, hi = min(a[0], b[0]), max(a[0], b[0])
        width = hi - lo
        x = cubic_maximum(*a, *b)
        if x is None or not lo + 0.05 * width <= x <= hi - 0.05 * width:
            x = b[0] - b[2] * (b[0] - a[0]) / (b[2] - a[2])             # secant root of the derivative
        if slow >= 2 or not lo < x < hi:
            x, slow = 0.5 * (lo + hi), 0
        c = call(x)
        if abs(x - last) < tolerance or c[2] == 0.0:
            return done(x)
        last = x
        if (c[2] > 0) == (b[2] > 0):
            b = c
        else:
            a = c
        new_width = abs(b[0] - a[0])
        slow = slow + 1 if new_width > 0.5 * width else 0
        if new_width < tolerance:
            return done(x)
    return done(history[-1][0], converged=False)


def _checked_integer(value, name, low, high):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise ValueError(f"{name} = {value!r} is out of range: must be an integer in [{low}, {high}]")
    return int(value)


def _sharpness_gradient(scene, key, rows, cols, spp, seed):
    """``(S, dS/dkey)`` of the scene as it is, by reverse-mode AD (:func:`imageform.gradient`, S the loss)."""
    value, grads = gradient(scene, [key], spp=spp, seed=seed, loss=lambda image: sharpness(image, rows, cols))
    return float(value), float(grads[key])


def _sharpness_central(scene, key, rows, cols, spp, seed, h):
    """``(S, dS/dkey)`` by central differences of renders with common random numbers (a check of the AD)."""
    x = key_value(scene, key)
    s = [sharpness(render(scene_with(scene, key, x + d), spp=spp, seed=seed, progress=False).channel("Y"), rows,
                   cols) for d in (-h, 0.0, h)]
    return s[1], (s[2] - s[0]) / (2 * h)


@dataclass
class FocusResult:
    """What :func:`focus` found (the JSON of ``imageform focus``): the key, the value (file unit), the sharpness
    at the evaluated point nearest to it, the evaluations, ``converged`` (True only where the value was verified
    to be a maximum, :func:`imageform.procedures.optimum.verify_optimum`) and else the ``reason``, the
    verification's numbers, and the estimate of the seconds the search would take that was checked before it."""

    key: str
    value: float
    sharpness: float
    evaluations: int
    converged: bool
    history: list = field(default_factory=list)
    reason: str = ""
    verification: Verification | None = None
    estimated_seconds: float = math.nan

    def to_json(self) -> dict:
        out = {"key": self.key, "value": self.value, "sharpness": self.sharpness, "evaluations": self.evaluations,
               "converged": bool(self.converged), "reason": self.reason}
        if self.verification is not None:
            out["verification"] = self.verification.to_json()
        return out


def check_differentiable(scene: Scene, key: str, where: str = "--key") -> None:
    """A one-line ``ValueError`` unless :func:`imageform.gradient` differentiates ``key`` for this scene (checked
    before any render): a key that is not a continuous camera or object key (``render.spp``, an object's size)
    is named as such, with the differentiable keys of the scene's camera type. A camera key the file gives as
    another (``image_distance`` where it gives ``focus_distance``) is differentiable once set."""
    kind = scene.camera.model.kind
    valid = differentiable_keys(scene)
    if key in valid:
        return
    settable = [f"camera.{k}" for k in CAMERA_KEYS_DIFFERENTIABLE[kind]]
    if key in settable:
        try:
            if key in differentiable_keys(scene_with(scene, key, key_value(scene, key, where))):
                return
        except ValueError:
            pass
    listing = list(dict.fromkeys(k for k in settable + valid if k != key))
    raise ValueError(f"{where} = {key!r} is not a differentiable key: derivatives are taken of continuous camera "
                     f"and object keys; those of this scene ({kind} camera): {', '.join(listing)}")


def _nothing_to_focus(key, value):
    return ValueError(f"nothing to focus on: the film in the region is uniform at {key} = {value:.6g} (sharpness 0, "
                      "its derivative 0): the scene shows no edge or texture there (a black or uniform scene?)")


def batch_seeds(seed: int, batches: int = VERIFY_BATCHES) -> list[int]:
    """The seeds of a verification's batches (independent of the search's ``seed``; the same at every point)."""
    return [(seed * 1_000_003 + 104_729 * (b + 1)) % (2**31) for b in range(batches)]


def batch_films(scene, spp, seeds, derivative="ad"):
    """The film (H x W) of ``scene`` for each seed of ``seeds`` (``spp`` each): the films a search's values come
    from (:func:`imageform.scene.gradient.primal` for ``"ad"``, the render's Y for ``"central"``)."""
    if derivative == "central":
        return [render(scene, spp=spp, seed=s, progress=False).channel("Y") for s in seeds]
    setup = GradientSetup(scene, [], spp, seeds[0])
    out = []
    for s in seeds:
        setup.seed = s
        out.append(primal(None, setup=setup))
    return out


def focus(scene, key: str = DEFAULT_KEY, *, region=None, spp: int | None = None, seed: int | None = None,
          start: float | None = None, step: float | None = None, tolerance: float | None = None,
          max_evaluations: int = MAX_EVALUATIONS, derivative: str = "ad", max_time: float = DEFAULT_MAX_TIME,
          progress: bool | None = None) -> FocusResult:
    """The value of ``key`` that maximises the sharpness of the film in ``region``, found by gradient.

    Before the search, what the input shows is checked: the key (a differentiable one,
    :func:`check_differentiable`), the region, and the cost: tiny evaluations of the scene
    (:func:`imageform.procedures.optimum.evaluation_seconds`) estimate the seconds of the search (every
    evaluation it may spend, and the verification's renders each costed as
    :data:`~imageform.procedures.optimum.PRIMAL_SHARE` of one: an upper bound), refused
    in one line when the estimate exceeds ``max_time``; a scene whose film is uniform there (black) is refused:
    there is nothing to focus on. The search's progress (:mod:`imageform.progress`) shows the estimate.

    After it, the value is verified (:func:`imageform.procedures.optimum.verify_optimum`): its sharpness must
    exceed that at ``value +- step`` (``step``: the search's first step, one depth of focus of a one-pixel circle
    for the film distance) by more than ``k`` standard errors, from :data:`~imageform.procedures.optimum.
    VERIFY_BATCHES` batches of ``spp`` samples with seeds of their own. ``converged = True`` only then; else
    ``converged = False`` and ``reason`` says why (a search that ran out of evaluations, a value that is not a
    verified maximum: a flat tail far from focus, noise).

    Parameters
    ----------
    scene : Scene, str or dict
        The scene (a file path or dict is loaded).
    key : str
        Dotted scalar scene key, as in sweeps (default ``camera.image_distance``, mm).
    region : (u0, v0, u1, v1) or None
        mm on the film (``u`` right, ``v`` up); ``None``: the whole film.
    spp, seed : int or None
        Samples per pixel and seed of every evaluation (the scene's by default); one seed for all of them.
    start, step, tolerance : float or None
        Start (default: the scene's value), first step (default :func:`default_step`) and convergence step
        (default :data:`DEFAULT_TOLERANCE_DOF` depths of focus for the film distance, step / 50 otherwise),
        in the key's file unit.
    max_evaluations : int
        Derivative evaluations at most.
    derivative : {"ad", "central"}
        ``"ad"``: reverse-mode automatic differentiation (:func:`imageform.gradient`); ``"central"``:
        central differences of three renders with common random numbers, a step of ``tolerance`` (a check).
    max_time : float
        Seconds the search may be estimated to take (default one hour); more is refused before work.
    progress : bool or None
        Show the progress and the estimate on standard error (``None``: when it is a terminal).

    Returns
    -------
    FocusResult
        ``value`` in the key's file unit; ``sharpness`` at the evaluated point nearest to it.
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    x0 = key_value(scene, key)
    rows, cols = region_pixels(scene, region)
    spp = _integer(scene.render.spp if spp is None else spp, "spp", 1, MAX_SPP)
    seed = _integer(scene.render.seed if seed is None else seed, "seed", 0, 2**31 - 1)
    if derivative not in ("ad", "central"):
        raise ValueError(f"derivative = {derivative!r} is invalid: must be 'ad' or 'central'")
    max_time = check_time(max_time)
    x0 = x0 if start is None else float(start)
    step = default_step(scene, key) if step is None else float(step)
    if tolerance is None:
        tolerance = DEFAULT_TOLERANCE_DOF / STEP_DOF * step if key == DEFAULT_KEY else step / 50
    max_evaluations = _checked_integer(max_evaluations, "max_evaluations", 2, 1000)
    lower = 0.0 if key == DEFAULT_KEY else -math.inf
    if not lower < x0:
        raise ValueError(f"start = {x0!r} is out of range: {key} must be > 0")
    if derivative == "ad":
        check_differentiable(scene, key)

    def evaluate_at(x, n):
        moved = scene_with(scene, key, x)
        if derivative == "ad":
            return _sharpness_gradient(moved, key, rows, cols, n, seed)
        return _sharpness_central(moved, key, rows, cols, n, seed, tolerance)

    # before work: the cost, from tiny evaluations at the start (which also show whether there is anything there)
    tiny = []

    def timed(n):
        begin = time.perf_counter()
        tiny.append(evaluate_at(x0, n))
        return time.perf_counter() - begin

    w, h = scene.camera.model.film.pixels
    per_evaluation = evaluation_seconds(timed, spp, w * h)
    if all(f == 0.0 and g == 0.0 for f, g in tiny):
        raise _nothing_to_focus(key, x0)
    steps = max_evaluations + 3
    estimate = per_evaluation * (max_evaluations + 3 * VERIFY_BATCHES * PRIMAL_SHARE)
    if estimate > max_time:
        raise ValueError(f"spp = {spp}: the search is estimated at {duration_text(estimate)} (up to "
                         f"{max_evaluations} evaluations and a verification, {duration_text(per_evaluation)} each "
                         f"on {w} x {h} px, measured on tiny evaluations of this scene), more than max_time = "
                         f"{max_time:g} s (--max-time): lower spp or allow more time")
    with progress_bar(steps, f"focus: estimated {duration_text(estimate)};", counter="{done}/{total} evaluations",
                      quiet=not (sys.stderr.isatty() if progress is None else progress)) as bar:
        def evaluate(x):
            value = evaluate_at(x, spp)
            if bar.done == 0 and value == (0.0, 0.0):
                raise _nothing_to_focus(key, x)
            bar.advance()
            return value

        best = maximise(evaluate, x0, step, tolerance=tolerance, max_evaluations=max_evaluations, lower=lower)
        if bar.done < max_evaluations:                  # the evaluations the search did not need
            bar.advance(max_evaluations - bar.done)
        verification, reason = None, ""
        if not best.converged:
            reason = (f"no convergence in {best.evaluations} evaluations: the value is the last bracket's best "
                      "estimate, not a verified maximum")
        elif not best.x - step > lower:
            reason = f"not a verified maximum: {key} = {best.x:.6g} lies within one step ({step:.3g}) of its bound"
        else:
            seeds = batch_seeds(seed)
            values = {}
            for label, x in (("the value", best.x), (f"the value - {step:.3g}", best.x - step),
                             (f"the value + {step:.3g}", best.x + step)):
                films = batch_films(scene_with(scene, key, x), spp, seeds, derivative)
                values[label] = [sharpness(film, rows, cols) for film in films]
                bar.advance()
            centre = values.pop("the value")
            verification = verify_optimum(centre, values, step=step, what="the sharpness")
            reason = verification.reason
    return FocusResult(key=key, value=best.x, sharpness=best.value, evaluations=best.evaluations,
                       converged=best.converged and verification is not None and verification.converged,
                       history=best.history, reason=reason, verification=verification, estimated_seconds=estimate)


# --------------------------------------------------------------------------------------------- the reference
def through_focus(scene, key: str, values, *, region=None, spp: int | None = None, seed: int | None = None):
    """Sharpness of plain renders at each of ``values`` of ``key`` (file unit): the through-focus scan that
    :func:`focus`'s optimum is checked against. Every render has the same seed (common random numbers)."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    key_value(scene, key)
    rows, cols = region_pixels(scene, region)
    return np.array([sharpness(render(scene_with(scene, key, x), spp=spp, seed=seed, progress=False), rows, cols)
                     for x in values])


def parabola_vertex(values, sharpness_values):
    """Vertex of the least-squares parabola through ``(values, sharpness)``: the through-focus optimum.

    Raises ``ValueError`` when the parabola opens upwards (no maximum in the scan).

    >>> round(parabola_vertex([1, 2, 3, 4], [0.0, 1.75, 1.75, 0.0]), 12)
    2.5
    """
    a2, a1, _ = np.polyfit(np.asarray(values, float), np.asarray(sharpness_values, float), 2)
    if not a2 < 0:
        raise ValueError("the through-focus scan has no maximum (the fitted parabola opens upwards): scan "
                         "closer about the sharpest film")
    return float(-a1 / (2 * a2))
