"""The validation registry: experiments declare their claims, figures and tier; figures learn their claims by
reading them (fast tier: nothing is rendered here)."""

from __future__ import annotations

import fnmatch
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from imageform.figures import raydiagrams
from imageform.figures import registry as figure_registry
from imageform.validate import experiments, registry
from imageform.validate.claims import Outcome, claim
from imageform.validate.report import draw_figures

ROOT = Path(__file__).resolve().parents[2]
README_ROW = re.compile(r"^\| `([^`]+)` \|", re.M)


def readme_ids() -> list[str]:
    """The claim ids of the README's validation table (written by tools/readme_table.py from a quick run)."""
    text = (ROOT / "README.md").read_text()
    section = text.split("<!-- validation:start -->", 1)[1].split("<!-- validation:end -->", 1)[0]
    return README_ROW.findall(section)


def row(claim_id, status="confirmed"):
    """A judged row as a figure reads it."""
    return SimpleNamespace(id=claim_id, title=claim_id, measured=1.0, stderr=0.01, predicted=1.0, unit="mm",
                           status=status, figure="")


# --------------------------------------------------------------------------- the declarations, read without rendering
def test_the_declared_quick_claims_are_the_readme_tables():
    """The README's table comes from a quick run: the registry's dry listing names the same claims."""
    declared = registry.claim_ids(quick=True, topics=experiments.TOPICS)
    assert len(declared) == len(set(declared))
    assert set(declared) == set(readme_ids())


def test_the_errata_tables_check_ids_are_declared():
    """Each check id of docs/errata.md's table (some as patterns, `eq27_f*`) names declared claims."""
    text = (ROOT / "docs" / "errata.md").read_text()
    cells = [line.rsplit("|", 2)[-2] for line in text.splitlines() if re.match(r"\| [EA]\d+ \|", line)]
    patterns = [p for cell in cells for p in re.findall(r"`([^`]+)`", cell)]
    assert len(patterns) > 20
    declared = registry.claim_ids(quick=True, topics=experiments.TOPICS)
    assert [p for p in patterns if not fnmatch.filter(declared, p)] == []


def test_the_full_run_adds_the_full_tier_and_its_claims():
    quick = {e.name for e in experiments.planned(quick=True)}
    full = {e.name for e in experiments.planned(quick=False)}
    assert full - quick == {"inverse_chart"} and quick <= full
    assert registry.EXPERIMENTS["inverse_chart"].tier == "full"
    extra = set(registry.claim_ids(False, topics=experiments.TOPICS)) - set(registry.claim_ids(True,
                                                                                               topics=experiments.TOPICS))
    assert "derivative_lens_image_distance" in extra and "inverse_chart_magnification" in extra
    # --only runs a full-tier experiment in quick settings too
    assert [e.name for e in experiments.planned(quick=True, only={"inverse_chart"})] == ["inverse_chart"]


def test_the_report_follows_the_topics():
    names = [e.name for e in experiments.planned(quick=True)]
    assert names[:4] == ["pinhole_spots", "pinhole_blur_slow", "pinhole_illuminance", "pinhole_falloff"]
    assert names.index("lateral_shift") < names.index("scheimpflug") < names.index("compound_lens")
    assert names[-2:] == ["autofocus", "autofocus_lens"]


def test_every_experiment_module_is_a_topic():
    assert {e.module for e in registry.EXPERIMENTS.values()} <= set(experiments.TOPICS)
    assert len(experiments.planned(quick=False)) == len(registry.EXPERIMENTS)


def test_an_unknown_name_in_only_is_refused():
    with pytest.raises(ValueError, match=r"only = \['pinhole_spot'\] is invalid: must be experiment names"):
        experiments.planned(quick=True, only={"pinhole_spot"})


def test_declarations_are_checked(monkeypatch):
    monkeypatch.setattr(registry, "EXPERIMENTS", {})
    with pytest.raises(ValueError, match="tier = 'slow' is invalid"):
        registry.experiment(claims=("a",), tier="slow")
    with pytest.raises(ValueError, match=r"claims = \['a'\] are declared twice"):
        registry.experiment(claims=("a", "a"))

    def first(s):
        return Outcome([])

    def second(s):
        return Outcome([])

    registry.experiment(claims=("a",))(first)
    with pytest.raises(ValueError, match=r"claims \['a'\] are already declared by \['first'\]"):
        registry.experiment(claims=("a",))(second)


def test_a_run_returning_other_claims_than_declared_is_an_error(monkeypatch):
    monkeypatch.setattr(registry, "EXPERIMENTS", {})

    @registry.experiment(claims=("stand_in", "forgotten"))
    def stand_in(settings):
        """Returns one of its two declared claims, and one it does not declare."""
        return Outcome([claim("stand_in", "a claim", measured=1.0, stderr=0.01, predicted=1.0, unit=""),
                        claim("surprise", "a claim", measured=1.0, stderr=0.01, predicted=1.0, unit="")])

    with pytest.raises(RuntimeError, match=r"'stand_in' \(quick settings\) returned other claims than it declares: "
                                           r"missing \['forgotten'\], undeclared \['surprise'\]"):
        experiments.run_all(quick=True, progress=None)


# --------------------------------------------------------------------------- figures learn their claims by reading
def test_a_figure_shows_what_it_reads():
    reads = figure_registry.ClaimReads([row("eq1"), row("eq12"), row("eq2")])
    with reads.reading_for("diagram"):
        assert [r.id for r in reads.matching("eq1")] == ["eq1"]        # a pattern is exact: eq1 is not eq12
        _ = reads["eq2"]
    assert "eq12" in reads and len(reads) == 3                            # looking is not reading
    assert reads.shown == {"diagram": ["eq1", "eq2"]}


def test_figures_drawn_without_data_show_nothing(tmp_path):
    reads = figure_registry.ClaimReads([row("eq9"), row("eq5")])
    drawn = figure_registry.draw_all({}, tmp_path, reads, kind="measured")
    assert drawn and not any(drawn.values()) and reads.shown == {}


@pytest.fixture(scope="module")
def diagrams(tmp_path_factory):
    """The notes' ray diagrams drawn with a row for every declared claim (they need no series); returns the
    checks and what each figure showed."""
    ids = registry.claim_ids(quick=True, topics=experiments.TOPICS)
    checks = [row(i) for i in ids]
    folder = tmp_path_factory.mktemp("figures")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(raydiagrams, "save_figure", _closed_unsaved)
        shown = draw_figures(checks, {}, folder)
    return {c.id: c for c in checks}, shown


def _closed_unsaved(fig, folder, name) -> list[str]:
    """Stands in for save_figure: closes the figure and names the file it would write (writing is not tested)."""
    import matplotlib.pyplot as plt

    plt.close(fig)
    return [str(Path(folder) / f"{name}.png")]


def test_every_claim_with_a_figure_is_among_its_figures_claims(diagrams):
    checks, shown = diagrams
    with_figure = {i: c.figure for i, c in checks.items() if c.figure}
    assert with_figure
    for claim_id, path in with_figure.items():
        assert claim_id in shown[Path(path).stem], (claim_id, path)
    for name, ids in shown.items():
        assert {checks[i].figure for i in ids} == {f"figures/{name}.png"}, name


def test_the_figures_agree_with_the_experiments_declarations(diagrams):
    _, shown = diagrams
    assert registry.check_figures(shown, experiments.planned(quick=True)) == []


def test_no_claim_borrows_the_pinhole_chief_ray_diagram(diagrams):
    """A prefix rule gave eq12, eq13, eq20-eq22 and eq24 figure03 (eq1's, the pinhole chief ray); the diagram
    shows the claims it reads: the chief-ray rows, and eq12/eq13 the thin-lens bundle of figure10."""
    checks, shown = diagrams
    assert shown["figure03"] == ["eq1", "eq2", "eq3"]
    for claim_id in ("eq12", "eq13", "eq20", "eq21", "eq22a", "eq22b", "eq24a", "eq24b"):
        assert checks[claim_id].figure != "figures/figure03.png", claim_id
    assert checks["eq12"].figure == checks["eq13"].figure == "figures/figure10.png"
    assert set(shown["figure10"]) == {"eq11", "eq12", "eq13", "example1"}


def test_check_figures_names_a_figure_the_experiment_does_not_declare():
    entry = registry.Experiment("stand_in", lambda s: None, "tests", ("a", "b"), figures=("one",))
    problems = registry.check_figures({"one": ["a"], "two": ["b"]}, [entry])
    assert problems == ["figure 'two' shows ['b'] of experiment 'stand_in', which does not declare it"]
    assert registry.check_figures({"one": []}, [entry]) == [
        "experiment 'stand_in' declares figure 'one', which shows none of its claims"]
