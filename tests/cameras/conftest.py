"""Fixtures for the camera tests: a working mono Mitsuba variant."""

import pytest


@pytest.fixture(scope="session")
def mi():
    """mitsuba, set to the variant imageform would pick for mono scenes."""
    from imageform.variants import select_variant

    try:
        variant = select_variant("mono")
    except RuntimeError as error:  # pragma: no cover - only on machines without any working variant
        pytest.skip(f"no working Mitsuba variant: {error}")
    import mitsuba

    mitsuba.set_variant(variant)
    from imageform.cameras import register

    register()
    return mitsuba


@pytest.fixture
def mono(mi):
    """Re-select the mono variant (tests of other variants switch it)."""
    from imageform.variants import select_variant

    mi.set_variant(select_variant("mono"))
    return mi
