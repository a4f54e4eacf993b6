"""The validation harness: a block under a chosen Mitsuba variant."""

import pytest

from imageform.validate.harness import mitsuba_variant

mi = pytest.importorskip("mitsuba")


@pytest.fixture(autouse=True)
def keep_the_variant():
    """These tests set variants: the one in force before them comes back after them."""
    before = mi.variant()
    yield
    if before is not None:
        mi.set_variant(before)


def test_a_block_runs_under_the_variant_and_the_previous_one_returns():
    mi.set_variant("scalar_rgb")
    with mitsuba_variant("spectral") as chosen:
        assert mi.variant() == chosen and chosen.endswith("spectral")
    assert mi.variant() == "scalar_rgb"


def test_the_previous_variant_returns_after_an_error():
    mi.set_variant("scalar_spectral_polarized")
    with pytest.raises(RuntimeError, match="inside"):
        with mitsuba_variant("spectral"):
            raise RuntimeError("inside")
    assert mi.variant() == "scalar_spectral_polarized"

