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



def test_render_once_shares_a_result(render_once):
    calls = []
    first = render_once(("test_harness", 1), lambda: calls.append(1) or [1.0])
    again = render_once(("test_harness", 1), lambda: calls.append(2) or [2.0])
    other = render_once(("test_harness", 2), lambda: calls.append(3) or [3.0])
    assert first is again and other == [3.0] and calls == [1, 3]
