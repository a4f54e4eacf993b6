"""
Rendering a scene
=================

:func:`render` renders a resolved :class:`~imageform.scene.schema.Scene`
through its physical camera and returns an :class:`~imageform.image.Image`
with the contract's channels and metadata.

Bounded memory: the LLVM and CUDA backends hold a whole wavefront (pixels x
spp samples) in memory, so the samples are split into passes of at most
:data:`MAX_SAMPLES_PER_PASS`, each rendered with its own seed (derived from the
scene seed and the pass index) and accumulated. The same scene, seed and
variant give a bit-identical result.

``integrator = "auto"``: camera tracing for a colour sensor; else light tracing (``ptracer``) when the scene
has point sources (``point`` objects) and no ``uniform`` light and no emissive texture
(which Mitsuba's light tracer cannot sample); camera tracing (``path``)
otherwise. A camera ray rarely hits a tiny source, while every light path
from it connects to the film.

Sampler: ``render.sampler`` (an extension of the contract), default
``multijitter``: on the falloff benchmark it reached 0.1 % rms error in 56x
less time than ``independent`` (error ~ spp^-0.97 against spp^-0.51;
``benchmarks/results.md``). Independent seeds still give independent
estimates, so standard errors from batches stay valid.

Photometry: values pass through the renderer linearly, so in ``illuminance``
scenes (cd/m^2, lux in) every pixel is in lux and in ``irradiance`` scenes in
W/m^2. Mono variants carry the one quantity directly. RGB variants render
grey (equal R, G, B) and give R, G, B (linear Rec. 709) and a photometric Y
computed with colour-science from R, G, B. Spectral variants render into an
XYZ film the scene's spectra: with ``render.white = "E"`` (the default) every
light is a constant spectrum (CIE illuminant E); otherwise, in ``illuminance``
scenes, lights and self-luminous surfaces without a spectrum of their own have
``render.white``'s shape, scaled so that their photometric value is exact
(:mod:`imageform.scene.builders`; emissive bitmap patterns too, through a texture
plugin). Y is read from Mitsuba's own spectral integration
(divided by :func:`spectral_luminance_scale`, which corrects Mitsuba's CIE
normalisation constant, 0.100 % off its own table), and R, G, B are that XYZ in
linear Rec. 709 (colour-science's matrix, no chromatic adaptation): illuminant E
is not the D65 white of Rec. 709, so a "grey" under E has R > G > B (18.67,
14.67, 13.99 for 15.44 lux), and a grey under D65 is near-neutral. All three
variants give the same lux within 1e-4 (``tests/scene/test_render.py``).

Spectral inputs (lights' ``spectrum``, ``reflectance = { colorchecker }`` or ``{ spectrum }``, ``luminance =
{ value, spectrum }``, the ``colorchecker`` object) are exact spectra in spectral variants and approximated in
mono and rgb ones, with one :class:`SceneWarning` (:func:`~imageform.scene.builders.spectral_shortcuts`). The
photon-count constants (``h c``, ``K_m``) are :mod:`imageform.optics.photometry`'s.

The colour sensor (``sensor.spectral_sensitivity``) needs a spectral variant (``auto`` picks one; mono and rgb
variants are refused): the film is Mitsuba's ``specfilm`` with four bands (:func:`colour_film_bands`), the three
filters' curves per photon times ``lambda`` and the CIE ``y_bar``, each on its own wavelength range. Its channels
are scaled exactly (:func:`colour_channel_scales`) to ``S.R``, ``S.G``, ``S.B`` (mean photo-electrons per second
of a pixel under each filter: ``A int E_e(l) eta_k(l) l / (h c) dl``, ``E_e`` the spectral film irradiance in
W m^-2 nm^-1 of the photometric scene, :func:`~imageform.spectra.watts_per_unit`) and ``Y`` (lux,
colour-science's ``y_bar``). Light tracing is refused: Mitsuba's light tracer samples wavelengths at the
emitters, not from the film's bands.
"""

from __future__ import annotations

import math
import operator
import sys
import time
import warnings

import numpy as np

from .. import sensor as sensor_model
from .. import spectra
from .._signals import sigint_deferred
from .._version import __version__
from ..cameras import sensor_dict
from ..image import Image
from ..jsonio import json_text
from ..optics.photometry import H_C
from ..progress import progress as progress_bar
from ..spectra import linear_srgb_from_xyz, luminance_from_linear_srgb
from ..variants import channel_kind, check_variant_name, select_variant
from . import lighttrace
from .builders import scene_entries, shaped_textures, spectral_shortcuts
from .errors import SceneWarning
from .memory import MEMORY_BASE, MEMORY_FRACTION, MEMORY_PER_PIXEL, available_memory, memory_estimate
from .mesh import check_mesh_memory
from .predict import scene_warnings
from .schema import MAX_SPP, Scene

__all__ = ["render", "resolve_integrator", "monte_carlo_advice", "MAX_SAMPLES_PER_PASS", "pass_plan",
           "spectral_luminance_scale", "KNOWN_INTEGRATORS", "colour_film_bands", "colour_channel_scales",
           "COLOUR_FILM_CHANNELS", "BAND_STEP_NM"]



KNOWN_INTEGRATORS = ("path", "ptracer", "direct", "volpath")
"""Mitsuba integrators the physical cameras work with (camera tracing, or light tracing for ptracer)."""

MAX_SAMPLES_PER_PASS = 1 << 28
"""Samples in one pass at most. In symbolic loops the LLVM backend keeps no wavefront in memory, so memory
does not grow with samples (measured: 1024^2 px, 1 to 128 spp in one pass, 169-173 MB peak); passes only
keep Ctrl-C responsive (a pass of 2^28 samples takes about 10 s at 25 M samples/s: KeyboardInterrupt is
taken between passes) and the film's float32 sums short (``spp`` per pass bounds their rounding)."""


def _integer(value, name, low, high):
    """``value`` as a Python int in [low, high] (numpy integers accepted; bools and floats refused)."""
    if isinstance(value, bool) or isinstance(value, float):
        raise ValueError(f"{name} = {value!r} is invalid: must be an integer in [{low}, {high}]")
    try:
        number = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} = {value!r} is invalid: must be an integer in [{low}, {high}]") from None
    if not low <= number <= high:
        raise ValueError(f"{name} = {number!r} is out of range: must be an integer in [{low}, {high}]")
    return number


def resolve_integrator(scene: Scene, requested: str | None = None) -> str:
    """The integrator ``auto`` stands for (see the module docstring)."""
    name = requested or scene.render.integrator
    if name != "auto":
        return name
    if scene.camera.model.diffraction and "spectral" in (scene.render.variant or ""):
        return "path"          # light tracing cannot diffract each wavelength (see render)
    if scene.sensor is not None and getattr(scene.sensor, "sensitivity", None) is not None:
        return "path"          # a colour sensor's film samples the wavelengths (see render)
    has_points = any(o.type == "point" for o in scene.objects)
    has_uniform = any(light.type == "uniform" for light in scene.lights)
    emissive_texture = any(o.pattern is not None and o.emissive and o.pattern["type"] not in ("checker", "slanted_edge")
                           for o in scene.objects)
    return "ptracer" if has_points and not has_uniform and not emissive_texture else "path"


def _multijitter_exact(n: int) -> bool:
    """Mitsuba's multijitter sampler uses a k x m grid with k = floor(sqrt(n)); other counts are rounded up."""
    k = math.isqrt(n)
    return n % k == 0


def pass_plan(pixels: int, spp: int, max_samples: int = MAX_SAMPLES_PER_PASS,
              sampler: str = "independent") -> list[int]:
    """Samples per pixel of each pass: at most ``max_samples`` samples in a pass.

    For ``multijitter`` every pass count is one the sampler takes exactly (``n`` divisible by
    ``floor(sqrt(n))``), chosen greedily, so that the rendered spp is exactly the requested one
    (Mitsuba would otherwise round a pass up, silently).
    """
    per_pass = max(1, max_samples // max(1, pixels))
    if sampler != "multijitter":
        full, rest = divmod(spp, per_pass)
        return [per_pass] * full + ([rest] if rest else [])
    plan, left = [], spp
    while left:
        n = min(left, per_pass)
        while not _multijitter_exact(n):
            n -= 1
        plan.append(n)
        left -= n
    return plan


def _check_sampler_count(sampler: str, spp: int, pixels: int) -> None:
    """Samplers that round spp (squares, prime squares, powers of two) get an spp they take exactly, in one pass."""
    rules = {"stratified": (lambda n: math.isqrt(n) ** 2 == n, "a perfect square"),
             "orthogonal": (lambda n: math.isqrt(n) ** 2 == n and all(math.isqrt(n) % p for p in
                                                                       range(2, math.isqrt(math.isqrt(n)) + 1))
                            and math.isqrt(n) > 1, "the square of a prime"),
             "ldsampler": (lambda n: n & (n - 1) == 0, "a power of two")}
    ok, text = rules[sampler]
    if not ok(spp):
        raise ValueError(f"spp = {spp!r} is invalid for render.sampler = {sampler!r}: must be {text} "
                         "(Mitsuba would round it)")
    if spp * pixels > MAX_SAMPLES_PER_PASS:
        raise ValueError(f"spp = {spp!r} is out of range for render.sampler = {sampler!r}: at most "
                         f"{MAX_SAMPLES_PER_PASS // pixels} on this film (one pass); use multijitter or independent")


def _pass_seed(seed: int, index: int) -> int:
    return (seed * 1_000_003 + index * 7_919) % (2**32)



def spectral_luminance_scale() -> float:
    """Y that Mitsuba's spectral film gives a constant spectrum of value 1 (to divide spectral films by).

    The film converts spectra to XYZ with its CIE 1931 table times ``MI_CIE_Y_NORMALIZATION``, but
    that constant is ``1/106.7503`` while the same table integrates to 106.8570 over
    ``[MI_CIE_MIN, MI_CIE_MAX]`` (trapezoids on a 0.0047 nm grid of the table's piecewise-linear
    interpolant, which is exact): every spectral render comes out 0.100 % bright. Dividing by this
    scale makes a constant spectrum of luminance L render L, as in the mono and rgb variants.
    Must be called with a spectral variant set.
    """
    import mitsuba as mi

    grid = np.linspace(mi.MI_CIE_MIN, mi.MI_CIE_MAX, 100_001)
    y_bar = np.asarray(mi.cie1931_y(mi.Float(grid)), dtype=np.float64)
    return float(np.trapezoid(y_bar, grid) * mi.MI_CIE_Y_NORMALIZATION)



COLOUR_FILM_CHANNELS = ("S.R", "S.G", "S.B", "Y")
"""The colour sensor's film channels: electrons per second under each filter, and lux."""

BAND_STEP_NM = 0.25
"""Node spacing (nm, at most) of the colour film's filter bands: ``eta_k(l) l`` is quadratic between the curves'
nodes, and Mitsuba interpolates the band linearly; at 0.25 nm the difference is below 1e-5 of the integral."""

_BAND_NAMES = ("band0_R", "band1_G", "band2_B", "band3_Y")


def colour_film_bands(sensitivity) -> dict:
    """The ``specfilm`` bands of a colour sensor: ``eta_k(l) l / l_max`` for R, G, B on the curves' own range
    (a ``regular`` spectrum at most :data:`BAND_STEP_NM` apart) and ``y_bar`` on 360-830 nm (1 nm)."""
    lam = sensitivity.wavelengths_nm
    start, end = float(lam[0]), float(lam[-1])
    count = int(math.ceil((end - start) / BAND_STEP_NM)) + 1
    grid = np.linspace(start, end, count)
    bands = {}
    for k, name in enumerate(_BAND_NAMES[:3]):
        values = np.interp(grid, lam, sensitivity.curves[:, k]) * grid / end
        bands[name] = {"type": "regular", "wavelength_min": start, "wavelength_max": end,
                       "values": ", ".join(f"{v:.9g}" for v in values)}
    bands[_BAND_NAMES[3]] = spectra.Spectrum("y_bar", spectra.y_bar()).mitsuba()
    return bands


def colour_channel_scales(sensitivity, pixel_area: float) -> np.ndarray:
    """Factors from the colour film's four bands to ``S.R``, ``S.G``, ``S.B`` (e-/s) and ``Y`` (lux).

    Band k integrates ``f(l) eta_k(l) l / l_max``, ``f`` in the renderer's photometric units; the spectral
    irradiance is ``E_e = w f`` (``w`` = :func:`~imageform.spectra.watts_per_unit`), so ``S_k = A w l_max
    1e-9 / (h c)`` times the band (``l`` in nm); Y is the ``y_bar`` band over ``int y_bar``.
    """
    end = float(sensitivity.wavelengths_nm[-1])
    electrons = pixel_area * spectra.watts_per_unit("illuminance") * end * 1e-9 / H_C
    return np.array([electrons, electrons, electrons, 1.0 / spectra.integral(spectra.y_bar())])


def _film_channels(film, pixel_format, scales=None):
    """The contract's channels of a developed Mitsuba film: ``(data, names)``."""
    if pixel_format == "colour":
        return film[..., :4] * scales, COLOUR_FILM_CHANNELS
    if pixel_format == "luminance":
        return film[..., 0], ("Y",)
    if pixel_format == "xyz":
        xyz = film[..., :3] / spectral_luminance_scale()
        return np.concatenate([linear_srgb_from_xyz(xyz), xyz[..., 1:2]], axis=-1), ("R", "G", "B", "Y")
    rgb = film[..., :3]
    return np.concatenate([rgb, luminance_from_linear_srgb(rgb)[..., None]], axis=-1), ("R", "G", "B", "Y")


def monte_carlo_advice(ratio: float, spp: int, electrons: float) -> str:
    """The warning for a sensor render whose Monte Carlo noise is ``ratio`` times the photon noise.

    The Monte Carlo standard error falls as ``1/sqrt(spp)``, so the limit ``MC_NOISE_FRACTION`` needs
    ``spp (ratio / limit)^2`` samples. Beyond :data:`~imageform.scene.schema.MAX_SPP` (2^24) no render
    gets there: the advice says so and what helps instead.

    >>> "2^24" in monte_carlo_advice(1e4, 64, 1e9)
    True
    """
    limit = sensor_model.MC_NOISE_FRACTION
    needed = math.ceil(spp * (ratio / limit) ** 2)
    head = (f"the render's Monte Carlo noise is {ratio:.3g} of the photon noise (limit {limit}): the DN noise is "
            "not the sensor's; ")
    if needed <= MAX_SPP:
        return head + f"render with at least {needed} spp"
    return head + (f"it would take {needed:.3g} spp, beyond the limit of 2^24 = {MAX_SPP} spp: with "
                   f"{electrons:.3g} electrons per pixel the photon noise is too small for a Monte Carlo render to "
                   "resolve; shorten sensor.exposure_time or dim the scene (fewer electrons, more photon noise), "
                   "or read the DN noise of this render as an upper bound")


def render(scene: Scene, spp: int | None = None, seed: int | None = None, *, variant: str | None = None,
           integrator: str | None = None, progress: bool | None = None, keep_batches: bool = False) -> Image:
    """Render ``scene``; ``spp``, ``seed``, ``variant`` and ``integrator`` override the scene's.

    Returns an :class:`~imageform.image.Image` whose metadata holds the
    contract's header attributes plus ``imageform:integrator``; timing and
    pass counts are in ``image.info`` (not in the file, which stays
    bit-identical for the same scene, seed and variant). With ``render.batches
    = B > 1`` the samples are rendered as B independent batches (their own pass
    seeds) and averaged; ``keep_batches`` puts each batch's film (the contract's
    channels, before any sensor) in ``image.info["batches"]``.
    """

    with sigint_deferred():                 # native modules initialise: a Ctrl-C waits for the end of it
        import mitsuba as mi


    spp = _integer(scene.render.spp if spp is None else spp, "spp", 1, MAX_SPP)
    seed = _integer(scene.render.seed if seed is None else seed, "seed", 0, 2**31 - 1)
    integrator_name = resolve_integrator(scene, integrator)
    if integrator_name not in KNOWN_INTEGRATORS:
        raise ValueError(f"render.integrator = {integrator_name!r} is invalid: must be \"auto\" or one of "
                         f"{', '.join(KNOWN_INTEGRATORS)} (the integrators imageform's cameras work with)")
    camera = scene.camera
    model = camera.model
    w, h = model.film.pixels
    requested = check_variant_name(variant or scene.render.variant)
    needs_colour = scene.sensor is not None and scene.sensor.cfa != "none"
    colour_sensor = scene.sensor is not None and scene.sensor.sensitivity is not None
    spectral_inputs = any(o.type == "colorchecker" or o.reflectance_spectrum is not None or o.luminance_spectrum
                          is not None for o in scene.objects) or any(light.spectrum != scene.render.white
                                                                for light in scene.lights)
    if requested == "auto":     # spectral inputs are exact only in a spectral variant
        kind = "spectral" if colour_sensor or spectral_inputs else "rgb" if needs_colour else "mono"
    else:
        kind = channel_kind(requested)
    if colour_sensor and kind != "spectral":
        raise ValueError(f"render.variant = {requested!r} is invalid with sensor.spectral_sensitivity: a {kind} "
                         "variant has no wavelengths to integrate the filters' curves over; use \"auto\" or a "
                         "spectral variant (llvm_ad_spectral)")
    if colour_sensor and integrator_name == "ptracer":
        raise ValueError("render.integrator = \"ptracer\" is invalid with sensor.spectral_sensitivity: Mitsuba's "
                         "light tracer samples wavelengths at the emitters, not from the colour film's bands; use "
                         "\"path\" (or \"auto\")")
    if needs_colour and not colour_sensor and kind == "spectral":   # its R, G, B would go negative: refused here
        what = [f"objects[{i}]" for i, o in enumerate(scene.objects) if o.type == "colorchecker" or
                o.reflectance_spectrum is not None or o.luminance_spectrum is not None]
        why = f"render.variant = \"auto\" picks one for {', '.join(what) or 'the lights'}'s spectra" \
            if requested == "auto" else f"render.variant = {requested!r}"
        raise ValueError(f"sensor.cfa = {scene.sensor.cfa!r} without sensor.spectral_sensitivity is invalid in a "
                         f"spectral variant ({why}): the mosaic's filters are then the film's linear Rec. 709 R, G, "
                         "B, a matrix of the XYZ film with negative lobes, so colours outside the Rec. 709 gamut and "
                         "single sampled wavelengths give negative values that no sensor can expose; give "
                         "sensor.spectral_sensitivity (a camera's curves, e.g. \"Nikon 5100 (NPL)\") or an rgb "
                         "render.variant (e.g. \"llvm_ad_rgb\": the spectra become sRGB colours)")
    need = memory_estimate(w * h, "colour" if colour_sensor else kind)
    have = available_memory()

    check_mesh_memory(scene, need, MEMORY_FRACTION * have)
    if need > MEMORY_FRACTION * have:
        raise ValueError(f"camera.film.pixels = [{w}, {h}] is out of range: the render needs about "
                         f"{need / 1e9:.3g} GB ({MEMORY_BASE / 1e6:.0f} MB + {MEMORY_PER_PIXEL[kind]} bytes per "
                         f"pixel in a {kind} variant), {MEMORY_FRACTION * have / 1e9:.3g} GB can be used here "
                         f"({MEMORY_FRACTION:.0%} of the memory available)")
    if w * h >= 2**31:
        raise ValueError(f"camera.film.pixels = [{w}, {h}] is out of range: at most 2^31 pixels (Dr.Jit's index range)")
    chosen = select_variant(kind, requested)
    if model.diffraction and integrator_name == "ptracer" and channel_kind(chosen) == "spectral":
        raise ValueError(f"camera.diffraction = true with integrator 'ptracer' in {chosen} is not supported: "
                         "Mitsuba's light tracer does not pass a path's wavelengths to the sensor, so each "
                         "wavelength cannot be diffracted on its own; use render.integrator = \"path\" or a "
                         "mono or rgb variant")
    if integrator_name == "ptracer" and channel_kind(chosen) == "spectral":
        if shaped := shaped_textures(scene):
            raise ValueError(f"render.integrator = 'ptracer' in {chosen} is invalid with objects[{shaped[0]}]'s "
                             f"emissive pattern under render.white = {scene.render.white!r}: the light tracer "
                             "cannot sample a textured emitter of that spectrum; use \"path\" (or \"auto\")")
    if model.kind == "lens" and model.prescription.dispersive and integrator_name == "ptracer" and \
            channel_kind(chosen) == "spectral":
        raise ValueError(f"camera.prescription ({model.prescription.name}) is dispersive, and integrator 'ptracer' in "
                         f"{chosen} is not supported: Mitsuba's light tracer connects emitters to the sensor before it "
                         "samples their wavelengths, so rays cannot refract by their own wavelength; use "
                         "render.integrator = \"path\" or a mono or rgb variant")
    with sigint_deferred():
        mi.set_variant(chosen)

    for text in scene_warnings(scene, integrator_name):
        warnings.warn(text, SceneWarning, stacklevel=2)

    shortcut = spectral_shortcuts(scene, channel_kind(chosen))
    if shortcut:
        warnings.warn(shortcut, SceneWarning, stacklevel=2)
    integrator_entry = {"type": integrator_name, "max_depth": scene.render.max_depth}
    try:
        mi.load_dict(integrator_entry)
    except Exception as error:  # noqa: BLE001 - Mitsuba's plugin loader says why
        first = next((line for line in str(error).splitlines() if line.strip()), type(error).__name__)
        raise ValueError(f"render.integrator = {integrator_name!r} is invalid: Mitsuba cannot make it "
                         f"({first.strip()}); imageform's cameras work with {', '.join(KNOWN_INTEGRATORS)}") from None
    pixel_format = {"mono": "luminance", "rgb": "rgb", "spectral": "xyz"}[channel_kind(chosen)]
    bands = scales = None
    if colour_sensor:
        pixel_format = "colour"
        bands = colour_film_bands(scene.sensor.sensitivity)
        scales = colour_channel_scales(scene.sensor.sensitivity, model.film.pixel_area)
    sampler = scene.render.sampler
    if sampler in ("stratified", "orthogonal", "ldsampler"):
        _check_sampler_count(sampler, spp, w * h)
    sensor = scene.sensor
    if sensor is not None and sensor.cfa != "none" and channel_kind(chosen) == "mono":
        raise ValueError(f"sensor.cfa = {sensor.cfa!r} needs a colour variant (rgb or spectral); the scene renders "
                         f"in {chosen} (set render.variant)")
    # render.batches: the samples in independent batches (own pass seeds), averaged; they give every
    # measurement a standard error. A sensor needs two, for the render's Monte Carlo noise.
    groups = max(scene.render.batches, 2 if sensor is not None else 1)
    if groups > spp:
        if scene.render.batches > spp:
            raise ValueError(f"render.batches = {scene.render.batches} is out of range: must be <= spp = {spp}")
        groups = 1
    halves = [spp // groups + (1 if k < spp % groups else 0) for k in range(groups)]
    passes = [n for half in halves for n in pass_plan(w * h, half, sampler=sampler)]
    half_of_pass = [k for k, half in enumerate(halves) for _ in pass_plan(w * h, half, sampler=sampler)]
    entries = scene_entries(mi, scene)
    start = time.perf_counter()
    # one scene for all passes (loading one per pass would keep every pass's film alive); each pass
    # overrides the seed and spp. Loaded on one thread: a parallel load can order the emitters differently from
    # one load to the next, and the same seed would then sample other lights (seen with mi.load_string)
    with sigint_deferred():
        mi_scene = mi.load_dict(parallel=False, dict={
            "type": "scene", "integrator": integrator_entry,
            "sensor": sensor_dict(model, camera.position, camera.look_at, camera.up, spp=passes[0], seed=seed,
                                  sampler=scene.render.sampler, pixel_format=pixel_format, bands=bands),
            **entries})
    accumulated = [None] * len(halves)
    # Light tracing splats into the film with atomic float adds from every thread, so the sum's rounding
    # depends on thread timing. render.deterministic = true traces on every core and adds the splats in a
    # fixed order (scene/lighttrace.py): bit-identical for any thread count. Camera tracing adds each
    # pixel's samples in one thread: deterministic as it is.

    fixed_order = integrator_name == "ptracer" and scene.render.deterministic and not chosen.startswith("scalar")
    show = sys.stderr.isatty() if progress is None else progress
    with progress_bar(len(passes), "rendering", counter="pass {done}/{total}", bar_width=30, live=True,
                      quiet=not show) as bar:
        for index, pass_spp in enumerate(passes):
            pass_seed = _pass_seed(seed, index)
            if fixed_order:
                film = lighttrace.render_light_traced(mi, mi_scene, seed=pass_seed, spp=pass_spp,
                                                      max_depth=scene.render.max_depth)
            else:
                film = np.array(mi.render(mi_scene, seed=pass_seed, spp=pass_spp), dtype=np.float64)
            k = half_of_pass[index]
            accumulated[k] = film * pass_spp if accumulated[k] is None else accumulated[k] + film * pass_spp
            del film
            bar.advance()
    seconds = time.perf_counter() - start
    film = sum(accumulated) / spp
    data, channels = _film_channels(film, pixel_format, scales)
    u, v = model.film.pixel_centres()
    metadata = {
        "imageform:quantity": scene.render.quantity,
        "imageform:units": scene.units,
        "imageform:camera": json_text(camera.table, indent=None).rstrip("\n"),
        "imageform:scene": scene.source,
        "imageform:version": __version__,
        "imageform:variant": chosen,
        "imageform:spp": int(spp),
        "imageform:seed": int(seed),
        "imageform:integrator": integrator_name,
    }
    if model.kind != "pinhole":
        # the EXR standard's aperture and focus are 32-bit floats: stored rounded to float32 (exactly what the
        # file holds); the exact values are in imageform:camera
        metadata["aperture"] = float(np.float32(model.f_number()))
        focus = model.focus_distance_from_origin()          # the contract's datum, as the scene key
        if focus > 0:                                       # else no real object is in focus: no attribute
            metadata["focus"] = float(np.float32(focus)) if math.isfinite(focus) else float("inf")
    info = {"seconds": float(seconds), "passes": len(passes), "samples": int(spp) * w * h}
    if keep_batches and len(halves) > 1:
        info["batches"] = [_film_channels(a / n, pixel_format, scales)[0].astype(np.float32)
                           for a, n in zip(accumulated, halves, strict=True)]
    image = Image(data=data.astype(np.float32), channels=channels, u=u / 1e-3, v=v / 1e-3, metadata=metadata,
                  info=info)
    if sensor is None:
        return image

    metadata["imageform:sensor"] = json_text(sensor.table(), indent=None).rstrip("\n")
    # a colour sensor's S.R, S.G, S.B are already electrons per second of this film's pixel (no area to pass)
    counts: dict = {}
    digital = sensor_model.expose(image, sensor, seed,
                                  pixel_area=None if sensor.sensitivity is not None else model.film.pixel_area,
                                  clipped=counts)
    info["clipping"] = sensor_model.clipping_record(counts)
    clipped_line = sensor_model.clipping_warning(info["clipping"])
    if clipped_line is not None:
        warnings.warn(clipped_line, SceneWarning, stacklevel=2)
    if len(halves) >= 2:
        y_halves = [_film_channels(a / n, pixel_format, scales)[0] for a, n in zip(accumulated[:2], halves[:2],
                                                                                  strict=True)]
        if colour_sensor:       # the green filter's electrons: S.G t
            y_halves = [y[..., 1] * sensor.exposure_time for y in y_halves]
            electrons = float(np.mean(image.channel("S.G"))) * sensor.exposure_time
        else:
            y_halves = [y if y.ndim == 2 else y[..., -1] for y in y_halves]
            electrons = float(sensor_model.electrons_per_pixel(float(np.mean(image.channel("Y"))),
                                                               scene.render.quantity, model.film.pixel_area, sensor))
        ratio = sensor_model.monte_carlo_noise_ratio(*y_halves, electrons)
        info["monte_carlo_over_photon_noise"] = ratio
        if ratio > sensor_model.MC_NOISE_FRACTION:
            warnings.warn(monte_carlo_advice(ratio, spp, electrons), SceneWarning, stacklevel=2)
    names = tuple(digital)
    planes = [image.data] if image.data.ndim == 3 else [image.data[..., None]]
    planes += [digital[name][..., None] for name in names]
    return Image(data=np.concatenate(planes, axis=-1), channels=image.channels + names, u=image.u, v=image.v,
                 metadata=metadata, info=info)
