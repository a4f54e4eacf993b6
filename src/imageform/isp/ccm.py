"""
The colour correction matrix: its constrained least-squares fit and its file
============================================================================

A colour correction matrix (CCM) ``M`` takes white-balanced camera RGB to linear sRGB, ``srgb = M cam``.
It is fitted on the 24 ColorChecker patches (:func:`fit_ccm`) by least squares in linear sRGB with each row
summing to one, so that the white-balanced white ``(1, 1, 1)`` stays ``(1, 1, 1)``: white balance and CCM
together keep neutrals neutral.

Derivation (one row ``m`` of ``M``, patches ``a_n`` (camera) and targets ``b_n``, weights ``w_n``)::

    minimise  sum_n w_n (a_n . m - b_n)^2   subject to  1 . m = 1
    G = A^T W A,  h = A^T W b,  m0 = G^-1 h                       (the unconstrained solution)
    Lagrange:  G m - h + lambda 1 = 0,  1 . m = 1
    =>  m = m0 - lambda G^-1 1,   lambda = (1 . m0 - 1) / (1 . G^-1 1)

(``G`` is symmetric positive definite when the patches span the three channels.)

``"auto"`` (:func:`auto_ccm`): the camera's values are its own spectral model of the patches, noise-free
(illuminant x reflectance x per-photon curve, :func:`~imageform.isp.colorchecker.camera_responses`, the sensor's
photo-electron integral),
white-balanced on the perfect white under the same illuminant; the targets are the patches' reference colours
(Bradford-adapted to D65) in linear sRGB. This is also the best a 3 x 3 matrix can do for those curves: the
"floor" of the ColorChecker rows. ``imageform colorchecker`` fits the same matrix on a render instead.

A ``ccm.json`` (:func:`write_ccm`, :func:`read_ccm`) holds ``matrix`` (3 x 3, rows: sRGB R, G, B),
``white_balance`` (the gains ``[r, g, b]`` the matrix was fitted after), ``illuminant`` and ``sensitivity``
(the camera's curves, by name).

References
----------
:cite:`Finlayson2015` G. D. Finlayson, M. Mackiewicz, A. Hurlbert, "Color correction using root-polynomial
regression", IEEE Trans. Image Process. 24 (2015) 1460-1470 (white-preserving least-squares colour correction).
:cite:`Golub2013` G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed. (2013), section 6.2
(least squares with linear equality constraints, the Lagrange / KKT form).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .. import spectra
from ..jsonio import write_json_atomic
from ..outputs import Output, check_outputs
from . import colorchecker

__all__ = ["fit_ccm", "apply_ccm", "auto_ccm", "white_balance_from_illuminant", "write_ccm", "read_ccm",
           "check_matrix", "CCM_KEYS", "is_imageform_ccm", "WRITTEN_BY"]

CCM_KEYS = ("matrix", "white_balance", "illuminant", "sensitivity")
"""The keys of a ccm.json (the contract's)."""


def check_matrix(value, where: str = "isp.ccm") -> np.ndarray:
    """A 3 x 3 list of finite numbers as a float array; else one line naming ``where`` and the value.

    >>> check_matrix([[1, 0, 0], [0, 1, 0], [0, 0, 1]]).shape
    (3, 3)
    """
    ok = isinstance(value, (list, tuple, np.ndarray)) and len(value) == 3 and all(
        isinstance(row, (list, tuple, np.ndarray)) and len(row) == 3 and all(
            not isinstance(x, bool) and isinstance(x, (int, float, np.integer, np.floating)) and math.isfinite(x)
            for x in row) for row in value)
    if not ok:
        raise ValueError(f"{where} = {value!r} is invalid: must be a 3x3 list of finite numbers "
                         "(rows: sRGB R, G, B)")
    matrix = np.asarray(value, float)
    if abs(np.linalg.det(matrix)) < 1e-12:
        raise ValueError(f"{where} = {value!r} is invalid: the matrix is singular (determinant 0)")
    return matrix


def fit_ccm(camera, target, weights=None) -> np.ndarray:
    """The 3 x 3 matrix ``M`` minimising ``sum_n w_n |M a_n - b_n|^2`` with each row summing to one.

    Parameters
    ----------
    camera : array_like, N x 3
        White-balanced camera RGB ``a_n`` (the white is ``(1, 1, 1)``).
    target : array_like, N x 3
        Linear sRGB ``b_n``.
    weights : array_like, N, optional
        Non-negative weights (default 1).

    Examples
    --------
    A matrix whose rows sum to one is found again from exact data:

    >>> rng = np.random.default_rng(1)
    >>> true = np.array([[1.6, -0.4, -0.2], [-0.3, 1.5, -0.2], [0.0, -0.5, 1.5]])
    >>> cam = rng.uniform(0.05, 1, (24, 3))
    >>> bool(np.allclose(fit_ccm(cam, cam @ true.T), true))
    True
    """
    a = np.asarray(camera, float)
    b = np.asarray(target, float)
    if a.ndim != 2 or a.shape[1] != 3 or b.shape != a.shape or a.shape[0] < 3:
        raise ValueError(f"camera {a.shape} and target {b.shape} are invalid: must be N x 3 each, N >= 3")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("camera and target values must be finite to fit a colour correction matrix")
    w = np.ones(len(a)) if weights is None else np.asarray(weights, float)
    if w.shape != (len(a),) or np.any(w < 0) or not np.all(np.isfinite(w)):
        raise ValueError(f"weights of shape {w.shape} are invalid: must be {len(a)} finite numbers >= 0")
    gram = a.T @ (w[:, None] * a)                        # G = A^T W A
    if np.linalg.cond(gram) > 1e12:
        raise ValueError("the patches do not span the three camera channels: the fit is singular")
    rhs = a.T @ (w[:, None] * b)                         # columns h_i = A^T W b_i
    unconstrained = np.linalg.solve(gram, rhs)           # columns m0_i
    g_one = np.linalg.solve(gram, np.ones(3))            # G^-1 1
    lam = (unconstrained.sum(axis=0) - 1.0) / g_one.sum()
    return (unconstrained - np.outer(g_one, lam)).T      # rows m_i = m0_i - lambda_i G^-1 1


def apply_ccm(rgb, matrix) -> np.ndarray:
    """``M rgb`` for every pixel of an ``... x 3`` array (float32 in, float32 out for big frames)."""
    rgb = np.asarray(rgb)
    matrix = np.asarray(matrix, rgb.dtype if rgb.dtype in (np.float32, np.float64) else float)
    return rgb @ matrix.T


def white_balance_from_illuminant(sensitivity, illuminant: str) -> np.ndarray:
    """Gains ``[r, g, b]`` that make a perfect white under ``illuminant`` neutral through these curves: the
    green filter's response over each filter's (green gain 1).

    >>> from imageform.sensor.spectral import SpectralSensitivity
    >>> flat = SpectralSensitivity("flat", np.linspace(400e-9, 700e-9, 61), np.ones((61, 3)) * [1, 2, 4])
    >>> white_balance_from_illuminant(flat, "E").round(6).tolist()
    [2.0, 1.0, 0.5]
    """
    white = colorchecker.white_response(sensitivity, illuminant)
    if not np.all(white > 0):
        raise ValueError(f"white_balance = {illuminant!r} is invalid for these curves: a filter sees no light of "
                         f"the illuminant (responses {white.tolist()})")
    return white[1] / white


def auto_ccm(sensitivity, illuminant: str) -> tuple[np.ndarray, np.ndarray]:
    """The ``"auto"`` matrix and its white balance: ``(matrix, gains)``, fitted on the camera's noise-free
    spectral model of the 24 patches under ``illuminant`` (module docstring)."""
    gains = white_balance_from_illuminant(sensitivity, illuminant)
    white = colorchecker.white_response(sensitivity, illuminant)
    camera = colorchecker.camera_responses(sensitivity, illuminant) * gains / white[1]   # white -> (1, 1, 1)
    target = spectra.linear_srgb_from_xyz(colorchecker.reference_xyz(illuminant))
    return fit_ccm(camera, target), gains


def is_imageform_ccm(path) -> bool:
    """Whether ``path`` is a ccm.json imageform wrote (its ``written_by`` starts with ``imageform``)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(data, dict) and str(data.get("written_by", "")).startswith(WRITTEN_BY)


WRITTEN_BY = "imageform"
"""The ``written_by`` of a ccm.json :func:`write_ccm` writes (unless ``extra`` names a more precise one)."""


def write_ccm(path, matrix, white_balance, illuminant: str, sensitivity: str, *, force: bool = False,
              **extra) -> Path:
    """Write a ccm.json atomically (the contract's keys, ``written_by``, then ``extra``); returns the path.

    The path goes through the one output check first (:func:`imageform.outputs.check_outputs`): a file imageform
    did not write is replaced only with ``force``.

    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / "ccm.json").write_text("{}")
    >>> try:
    ...     write_ccm(folder / "ccm.json", np.eye(3), [1, 1, 1], "D65", "Nikon 5100 (NPL)")
    ... except ValueError as error:
    ...     print(str(error).split("' ", 1)[1])
    exists and was not written by imageform: not replaced (use --force to replace it)
    >>> read_ccm(write_ccm(folder / "ccm.json", np.eye(3), [1, 1, 1], "D65", "x", force=True))["written_by"]
    'imageform'
    """
    (path,) = check_outputs([Output(Path(path), "ccm.json", is_imageform_ccm)], force=force)
    data = {"matrix": np.asarray(matrix, float).tolist(), "white_balance": np.asarray(white_balance, float).tolist(),
            "illuminant": illuminant, "sensitivity": sensitivity, "written_by": WRITTEN_BY, **extra}
    return Path(write_json_atomic(path, data))


def read_ccm(path, where: str = "isp.ccm") -> dict:
    """A ccm.json's contents, ``matrix`` checked (3 x 3, finite, not singular); a bad file in one line."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{where} = {str(path)!r} is invalid: the file does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{where} = {str(path)!r} is invalid: not a readable JSON file "
                         f"({str(error).splitlines()[0]})") from None
    if not isinstance(data, dict) or "matrix" not in data:
        raise ValueError(f"{where} = {str(path)!r} is invalid: a ccm.json must be an object with a \"matrix\" "
                         "(3x3)")
    if data.get("valid") is False:           # a calibration that says it is invalid is not applied
        raise ValueError(f"{where} = {str(path)!r} is invalid: the file says valid = false "
                         f"({data.get('reason') or 'no reason given'})")
    data["matrix"] = check_matrix(data["matrix"], f"{where} ({path.name}).matrix")
    return data
