"""
Mitsuba variant selection
=========================

``render.variant = "auto"`` picks the fastest Mitsuba variant that works on
this machine: CUDA, then LLVM, then scalar. The environment variable
``IMAGEFORM_VARIANT`` overrides the choice.

A variant is *probed* in a subprocess before it is used, because drjit's LLVM
backend aborts the whole process (it cannot be caught) when the system's
libLLVM is too old (14 or 15: "LLVM ERROR: Cannot select ... fminimum"), and a
CUDA variant fails without a GPU. The probe renders a tiny scene, which makes
the JIT compile real kernels. Results are cached per mitsuba and drjit
version and per set of libLLVM files found, in
``$XDG_CACHE_HOME/imageform/variants.json`` (default ``~/.cache``).

The PyPI wheels of mitsuba ship no ``scalar_mono``; where it is missing the
mono fallback is ``scalar_rgb``, and one-channel output is the luminance of
the rgb result (see :func:`channel_kind`).
"""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys
from pathlib import Path

from .jsonio import write_json_atomic

__all__ = [
    "CANDIDATES",
    "ENV_VARIABLE",
    "available_variants",
    "check_variant_name",
    "channel_kind",
    "probe",
    "select_variant",
    "probe_report",
    "failure_reason",
]

ENV_VARIABLE = "IMAGEFORM_VARIANT"

CANDIDATES = {
    "mono": ("cuda_ad_mono", "llvm_ad_mono", "scalar_mono", "scalar_rgb"),
    "rgb": ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb"),
    "spectral": ("cuda_ad_spectral", "llvm_ad_spectral", "scalar_spectral"),
}

_PROBE = r"""
import sys
import mitsuba as mi
mi.set_variant(sys.argv[1])
scene = mi.load_dict({
    "type": "scene",
    "integrator": {"type": "path", "max_depth": 2},
    "sensor": {"type": "perspective", "fov": 40,
               "film": {"type": "hdrfilm", "width": 8, "height": 8, "pixel_format": "luminance",
                        "component_format": "float32", "rfilter": {"type": "box"}}},
    "wall": {"type": "rectangle",
             "to_world": mi.ScalarTransform4f().translate([0, 0, 3]).rotate([0, 1, 0], 180).scale(10),
             "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 1.0}}},
})
import numpy as np
image = np.array(mi.render(scene, spp=4))
assert abs(float(image.mean()) - 1.0) < 1e-3, float(image.mean())
print("IMAGEFORM-PROBE-OK")
"""


def available_variants() -> list[str]:
    """Variants compiled into the installed mitsuba (without setting one)."""
    import mitsuba as mi

    return list(mi.variants())


def check_variant_name(requested: str, key: str = "render.variant") -> str:
    """``requested``, refused in one line naming ``key`` unless it is ``"auto"`` or a variant compiled into
    the installed mitsuba (listed in the message; whether it works here is probed later)."""
    if requested == "auto":
        return requested
    names = available_variants()
    if requested not in names:
        raise ValueError(f"{key} = {requested!r} is not available: must be \"auto\" or a variant of the installed "
                         f"mitsuba: {', '.join(names)} ('imageform variants' says which work here)")
    return requested


def channel_kind(variant: str) -> str:
    """``"mono"``, ``"rgb"`` or ``"spectral"``: the colour representation of a variant."""
    for kind in ("mono", "rgb", "spectral"):
        if variant.endswith(kind) or f"_{kind}_" in variant:
            return kind
    raise ValueError(f"variant = {variant!r} has no known colour representation (mono, rgb, spectral)")


def _cache_path() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "imageform" / "variants.json"


def _fingerprint() -> str:
    import drjit
    import mitsuba

    llvm = sorted(set(glob.glob("/usr/lib/*/libLLVM*") + glob.glob("/usr/lib/llvm-*/lib/libLLVM*")))
    parts = [f"mitsuba={mitsuba.__version__}", f"drjit={drjit.__version__}",
             f"DRJIT_LIBLLVM_PATH={os.environ.get('DRJIT_LIBLLVM_PATH', '')}",
             f"CUDA_VISIBLE_DEVICES={os.environ.get('CUDA_VISIBLE_DEVICES', '')}",
             "llvm=" + ",".join(os.path.basename(p) for p in llvm)]
    return ";".join(parts)


def _load_cache() -> dict:
    try:
        cache = json.loads(_cache_path().read_text())
    except (OSError, ValueError):
        return {}
    return cache if cache.get("fingerprint") == _fingerprint() else {}


def _store_cache(results: dict) -> None:
    path = _cache_path()
    try:
        write_json_atomic(path, {"fingerprint": _fingerprint(), "results": results}, indent=1)
    except OSError:
        pass  # a read-only home only costs a re-probe next time


def probe(variant: str, timeout: float = 180.0) -> tuple[bool, str]:
    """Try ``variant`` in a subprocess; ``(works, reason)``.

    The subprocess renders an 8x8 image of an emitting wall; anything but a
    clean exit with the expected mean (an LLVM abort, a missing GPU, a
    mismatch) counts as not working.
    """
    if variant not in available_variants():
        return False, "not compiled into the installed mitsuba"
    try:
        done = subprocess.run([sys.executable, "-c", _PROBE, variant], capture_output=True, text=True,
                              timeout=timeout, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    except subprocess.TimeoutExpired:
        return False, f"probe timed out after {timeout:.0f} s"
    if done.returncode == 0 and "IMAGEFORM-PROBE-OK" in done.stdout:
        return True, "ok"
    tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or [f"exit status {done.returncode}"]
    return False, failure_reason(variant, f"exit status {done.returncode}: {tail[0][:200]}")


_NO_CUDA = ("CUDA backend hasn't been initialized", "cuInit", "libcuda", "CUDA_ERROR_NO_DEVICE",
            "no CUDA-capable device", "CUDA driver")
"""Words of drjit's (and the driver's) messages when a CUDA variant finds no GPU or no driver."""


def failure_reason(variant: str, reason: str) -> str:
    """The probe's failure said in a user's terms: a CUDA variant that failed for want of a GPU or driver is
    "no CUDA device" (drjit says ``ImportError: jit_init_thread_state(): the CUDA backend hasn't been
    initialized``); any other reason is returned as it is.

    >>> failure_reason("cuda_ad_mono", "exit status 1: ImportError: jit_init_thread_state(): the CUDA backend "
    ...                "hasn't been initialized. Make sure to call jit_init() to properly initialize this backend.")
    'no CUDA device (or no CUDA driver): the cuda_* variants need an NVIDIA GPU'
    >>> failure_reason("llvm_ad_mono", "exit status 134: LLVM ERROR: Cannot select")
    'exit status 134: LLVM ERROR: Cannot select'
    """
    if variant.startswith("cuda_") and any(word.lower() in reason.lower() for word in _NO_CUDA):
        return "no CUDA device (or no CUDA driver): the cuda_* variants need an NVIDIA GPU"
    return reason


def probe_report(kind: str = "mono", *, refresh: bool = False) -> dict[str, tuple[bool, str]]:
    """Probe (or read from the cache) every candidate of ``kind``, fastest first."""
    if kind not in CANDIDATES:
        raise ValueError(f"kind = {kind!r} is invalid: must be one of {sorted(CANDIDATES)}")
    cache = {} if refresh else _load_cache().get("results", {})
    report = {}
    for variant in CANDIDATES[kind]:
        if variant in cache:           # a cache written before the reasons were worded still reads well
            ok, reason = cache[variant]
            report[variant] = (ok, reason if ok else failure_reason(variant, reason))
        else:
            report[variant] = probe(variant)
            cache[variant] = list(report[variant])
            _store_cache(cache)
    return report


def select_variant(kind: str = "mono", requested: str = "auto") -> str:
    """The variant to render with.

    Parameters
    ----------
    kind : {"mono", "rgb", "spectral"}
        Colour representation the scene needs.
    requested : str
        ``"auto"`` or a Mitsuba variant name. ``IMAGEFORM_VARIANT``, when set,
        replaces ``"auto"``.

    Returns
    -------
    str
        For ``"auto"``, the first working candidate of ``kind``: CUDA, LLVM,
        scalar. A named variant is returned if it is compiled in (it is not
        probed: the caller asked for it).
    """
    if requested == "auto":
        requested = os.environ.get(ENV_VARIABLE, "auto") or "auto"
    if requested != "auto":
        check_variant_name(requested, ENV_VARIABLE if os.environ.get(ENV_VARIABLE) == requested else
                           "render.variant")
        report = probe_report(channel_kind(requested))
        if requested in report and not report[requested][0]:
            working = list(dict.fromkeys(v for kind in ("mono", "rgb", "spectral")
                                         for v, (ok, _) in probe_report(kind).items() if ok))
            raise ValueError(f"variant = {requested!r} does not work here ({report[requested][1]}); working "
                             f"variants: {', '.join(working) or 'none'}")
        return requested
    report = probe_report(kind)
    for variant, (works, _) in report.items():
        if works:
            if variant.startswith("scalar"):
                failed = '; '.join(f'{v}: {r}' for v, (w, r) in report.items() if not w)
                print(f"imageform: warning: no JIT variant works here ({failed}); "
                      f"using {variant} (slow). For the LLVM variants install libllvm19 (make llvm).",
                      file=sys.stderr)
            return variant
    raise RuntimeError("no Mitsuba variant works on this machine: "
                       + "; ".join(f"{v}: {reason}" for v, (_, reason) in report.items()))
