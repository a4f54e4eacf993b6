"""Shared test settings: hypothesis profiles (fixed seed in CI) and renders shared between tests."""

import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, max_examples=60, deadline=None)
settings.register_profile("dev", max_examples=100, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="session")
def render_once():
    """Share a render between tests: ``render_once(key, make)`` calls ``make()`` the first time a key is asked
    for in the session and returns that result every time (treat it as read-only: copy before changing it).

    A key names everything the render depends on, e.g. ``("radiometry", "thin_lens", spp, seed)``.
    """
    cache = {}

    def get(key, make):
        if key not in cache:
            cache[key] = make()
        return cache[key]

    return get
