"""
The registry of validation experiments
======================================

Every experiment declares itself once, where it is defined::

    @experiment(claims=("eq5", "eq4"), figures=("blur_vs_distance", "figure04"))
    def pinhole_spots(s: Settings) -> Outcome: ...

- ``claims``: the ids of the claims it returns (in both runs); ``full_claims``: the ids only the full run adds
  (more cameras, say). A run whose ids differ from the declaration is an error, so the list is the truth and can
  be read without rendering (:func:`claim_ids`);
- ``figures``: the report figures that show its claims. Which claims a figure shows is not declared: the figure
  reads them (:mod:`imageform.figures.registry`), and :func:`check_figures` holds the two sides together;
- ``tier``: ``"quick"`` (the quick and the full run) or ``"full"`` (the full run only; ``--only`` runs it in
  quick settings too).

The report lists the experiments in the order of the notes' topics (:data:`TOPICS` in
:mod:`imageform.validate.experiments`), each topic's experiments in the order they are defined.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

__all__ = ["Experiment", "experiment", "EXPERIMENTS", "TIERS", "plan", "claim_ids", "check_claims",
           "check_figures"]

TIERS = ("quick", "full")
"""``quick``: runs in the quick and the full validation; ``full``: in the full validation only."""


@dataclass(frozen=True)
class Experiment:
    """One registered experiment: its function and what it declares."""

    name: str
    run: Callable
    module: str
    claims: tuple[str, ...]
    figures: tuple[str, ...] = ()
    tier: str = "quick"
    full_claims: tuple[str, ...] = ()

    @property
    def title(self) -> str:
        """The first line of the experiment's docstring (its name without one)."""
        return (self.run.__doc__ or self.name).strip().splitlines()[0]

    def claim_ids(self, quick: bool) -> tuple[str, ...]:
        """The claim ids the experiment returns in the quick (``quick = True``) or the full settings."""
        return self.claims if quick else self.claims + self.full_claims


EXPERIMENTS: dict[str, Experiment] = {}
"""Every registered experiment by name, in registration order."""


def experiment(*, claims: Iterable[str], figures: Iterable[str] = (), tier: str = "quick",
               full_claims: Iterable[str] = ()):
    """Register the decorated function as a validation experiment (see the module docstring); returns it as is."""
    claims, figures, full_claims = tuple(claims), tuple(figures), tuple(full_claims)
    if tier not in TIERS:
        raise ValueError(f"tier = {tier!r} is invalid: must be one of {TIERS}")
    repeated = sorted({c for c in claims + full_claims if (claims + full_claims).count(c) > 1})
    if repeated:
        raise ValueError(f"claims = {repeated} are declared twice")

    def register(function):
        name = function.__name__
        if name in EXPERIMENTS and EXPERIMENTS[name].run is not function:
            raise ValueError(f"experiment {name!r} is registered twice")
        taken = {c: e.name for e in EXPERIMENTS.values() if e.name != name for c in e.claims + e.full_claims}
        clash = sorted(c for c in claims + full_claims if c in taken)
        if clash:
            raise ValueError(f"experiment {name!r}: claims {clash} are already declared by "
                             f"{sorted({taken[c] for c in clash})}")
        EXPERIMENTS[name] = Experiment(name, function, function.__module__, claims, figures, tier, full_claims)
        return function

    return register


def plan(quick: bool, only=None, topics=()) -> list[Experiment]:
    """The experiments a run makes: those named in ``only`` (any tier), else every experiment of the tier.

    ``topics``: module names in report order; an experiment of another module follows them. Unknown names in
    ``only`` are an error (one line listing them and the valid names).
    """
    order = {name: k for k, name in enumerate(topics)}
    ranked = sorted(enumerate(EXPERIMENTS.values()), key=lambda ke: (order.get(ke[1].module, len(order)), ke[0]))
    ordered = [e for _, e in ranked]
    if only:
        unknown = sorted(set(only) - set(EXPERIMENTS))
        if unknown:
            raise ValueError(f"only = {unknown} is invalid: must be experiment names, one of "
                             f"{', '.join(e.name for e in ordered)}")
        return [e for e in ordered if e.name in only]
    return [e for e in ordered if not quick or e.tier == "quick"]


def claim_ids(quick: bool = True, only=None, topics=()) -> list[str]:
    """Every claim id a run reports, in report order, read from the declarations (nothing is rendered)."""
    return [c for e in plan(quick, only, topics) for c in e.claim_ids(quick)]


def check_claims(entry: Experiment, returned, quick: bool) -> None:
    """Raise ``RuntimeError`` if an experiment returned other claim ids than it declares."""
    ids = [c.id for c in returned]
    declared = entry.claim_ids(quick)
    missing = [c for c in declared if c not in ids]
    extra = [c for c in ids if c not in declared]
    twice = sorted({c for c in ids if ids.count(c) > 1})
    if missing or extra or twice:
        raise RuntimeError(f"experiment {entry.name!r} ({'quick' if quick else 'full'} settings) returned other "
                           f"claims than it declares: missing {missing}, undeclared {extra}, twice {twice}")


def check_figures(shown: dict, experiments: Iterable[Experiment]) -> list[str]:
    """What disagrees between the experiments' declared figures and the claims the figures read.

    ``shown``: figure name -> the claim ids it read (only figures that were drawn). Returns one line per
    disagreement (empty when all agree): a claim shown by a figure its experiment does not declare, or a declared
    figure, drawn, that shows none of the experiment's claims.
    """
    problems = []
    for e in experiments:
        ids = set(e.claims + e.full_claims)
        for name, claims in shown.items():
            here = sorted(ids & set(claims))
            if here and name not in e.figures:
                problems.append(f"figure {name!r} shows {here} of experiment {e.name!r}, which does not declare it")
        for name in e.figures:
            if name in shown and not ids & set(shown[name]):
                problems.append(f"experiment {e.name!r} declares figure {name!r}, which shows none of its claims")
    return problems
