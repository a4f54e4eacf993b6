"""The full validation (slow tier, `make validate`): eight times the samples of the quick run."""

import pytest

from imageform.validate.report import validate

from .test_quick import EXPECTED_ERRATA


@pytest.mark.slow
def test_full_validation(tmp_path):
    report = validate(quick=False, folder=tmp_path, progress=None)
    statuses = {c["id"]: c["status"] for c in report["checks"]}
    assert not [k for k, s in statuses.items() if s == "failed"]
    assert {k for k, s in statuses.items() if s == "erratum"} == EXPECTED_ERRATA


@pytest.mark.slow
@pytest.mark.parametrize("seed", [5000, 6000, 7000, 8000, 9000])
def test_quick_validation_on_fresh_seeds(seed, tmp_path):
    """A correct model fails a fresh seed set at most 1 % of the time (k from t and Sidak): none fails."""
    report = validate(quick=True, folder=tmp_path, progress=None, seed=seed)
    failed = [(c["id"], c["measured"], c["predicted"], c["tolerance"]) for c in report["checks"]
              if c["status"] == "failed"]
    assert not failed
