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
