"""
The validation experiments: every claim of the notes against a render
=====================================================================

One module per topic of the notes. Each experiment builds scenes with the
contract's keys, asks :mod:`imageform.optics` for the prediction and the
printed form, measures the render with :mod:`imageform.measure` and returns an
:class:`~imageform.validate.claims.Outcome`: its claims (unjudged) and the
measured series of its figures. Each registers itself where it is defined,
with its claim ids, the figures that show them and its tier
(:func:`~imageform.validate.registry.experiment`); a new experiment is a
decorated function in the module of its topic (a new module joins
:data:`TOPICS`). :func:`run_all` runs them and judges every claim in one loop
(:func:`~imageform.validate.claims.judge_all`).

Spot sizes are second-moment diameters (``measure.second_moment_diameter``),
the uniform-disk equivalent: the blur circle of geometric optics is a
uniformly lit disk, and the finite source adds its own geometric image ``a``
in quadrature (second moments of convolved distributions add), so the
prediction is ``sqrt(C^2 + a^2)``.
"""

from __future__ import annotations

from ..claims import Skip, judge_all, missing_optional
from ..harness import Settings
from ..registry import EXPERIMENTS, check_claims, plan
from . import (
    aspheres,
    autofocus,
    colour_isp,
    colour_render,
    compound,
    depth_of_field,
    derivatives,
    diffraction,
    illuminance,
    imaging_3d,
    inverse,
    lens_optimize,
    meshes,
    mitsuba_cameras,
    mitsuba_scene,
    pinhole,
    real_lens,
    sensor,
    simulate,
    thin_lens,
    tilted_planes,
    wave_psf,
    zemax,
)

__all__ = ["EXPERIMENTS", "TOPICS", "planned", "run_all", "run_claims"]

TOPICS = tuple(module.__name__ for module in (
    pinhole, thin_lens, depth_of_field, illuminance, imaging_3d, tilted_planes, compound, sensor, diffraction,
    real_lens, simulate, meshes, mitsuba_cameras, mitsuba_scene, zemax, lens_optimize, colour_render, colour_isp,
    aspheres, wave_psf, derivatives, autofocus, inverse))
"""The experiment modules in report order (the notes' topics, then the later ones); each registers its experiments
with :func:`~imageform.validate.registry.experiment`."""


def planned(quick: bool = True, only=None):
    """The registered experiments a run makes, in report order (:func:`imageform.validate.registry.plan`)."""
    return plan(quick, only, TOPICS)


def run_claims(settings: Settings, only=None, progress=print, skipped=None):
    """Run the experiments (:func:`planned`); returns ``(claims, figure_data)``, nothing judged.

    Each experiment's claims are checked against its declaration (:func:`~imageform.validate.registry.check_claims`).

    An experiment that needs a missing optional module (:data:`~imageform.validate.claims.OPTIONAL_MODULES`)
    is appended to ``skipped`` (a list, as a :class:`~imageform.validate.claims.Skip`) when one is given, and
    re-raises otherwise; every other error propagates.
    """
    claims, figures = [], {}
    for entry in planned(settings.quick, only):
        try:
            outcome = entry.run(settings)
        except ModuleNotFoundError as error:
            reason = missing_optional(error)
            if reason is None or skipped is None:
                raise
            skipped.append(Skip(entry.name, entry.title, reason))
            if progress:
                progress(f"  {entry.name}: skipped ({reason})")
            continue
        check_claims(entry, outcome.claims, settings.quick)
        claims.extend(outcome.claims)
        for name, data in outcome.figures.items():
            if isinstance(data, dict) and isinstance(figures.get(name), dict):
                figures[name] = figures[name] | data
            else:
                figures[name] = data
        if progress:
            progress(f"  {entry.name}: {len(outcome.claims)} claims")
    return claims, figures


def run_all(quick: bool = True, only=None, progress=print, seed: int | None = None):
    """Run every experiment and judge its claims; returns ``(checks, figure_data)``."""
    settings = Settings.make(quick) if seed is None else Settings.make(quick, seed=seed)
    skipped = []
    claims, figures = run_claims(settings, only, progress, skipped)
    return judge_all(claims, settings.batches, skipped=skipped), figures
