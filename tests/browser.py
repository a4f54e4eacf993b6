"""Opening a page in a real headless browser: Debian's chromium driven by Playwright's Python API.

Playwright's own browser download is not used: :func:`chromium_path` finds the system's chromium (installed by
``tools/ensure-chromium.sh``, which ``make env`` runs). Without it, or without Playwright, the browser tests are
skipped with the reason. As root, chromium runs with ``--no-sandbox`` (it refuses to start otherwise).
"""

import os
import shutil

import pytest

CHROMIUM_NAMES = ("chromium", "chromium-browser")


def chromium_path() -> str:
    """The system chromium's executable, or skip the test saying how to install it."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.skip("Playwright is not installed (pip install -e '.[test]')")
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    if os.geteuid() != 0:
        pytest.skip("no chromium here and not root: run tools/ensure-chromium.sh as root (apt-get install chromium)")
    if shutil.which("apt-get") is None:
        pytest.skip("no chromium here and no apt-get (not Debian): install a chromium and put it on PATH")
    pytest.skip("no chromium here: run tools/ensure-chromium.sh (make env does)")


def launch_arguments() -> list[str]:
    """Chromium's arguments: ``--no-sandbox`` as root (the sandbox refuses to run as root)."""
    return ["--no-sandbox"] if os.geteuid() == 0 else []


def open_page(playwright, url: str):
    """Open ``url`` in headless chromium; returns ``(browser, page, console_errors)`` where ``console_errors``
    collects every console error and uncaught page error from then on."""
    browser = playwright.chromium.launch(executable_path=chromium_path(), headless=True, args=launch_arguments())
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors = []
    page.on("console", lambda message: errors.append(message.text) if message.type == "error" else None)
    page.on("pageerror", lambda error: errors.append(str(error)))
    # nothing may come from the network: every request that is not a file: or data: URL is refused and recorded
    page.route("**/*", lambda route: route.continue_() if route.request.url.startswith(("file:", "data:"))
               else (errors.append(f"network request {route.request.url}"), route.abort()))
    page.goto(url)
    page.wait_for_load_state("load")
    return browser, page, errors


def broken_images(page) -> list[str]:
    """The sources of the page's images that did not load (no pixels)."""
    return page.evaluate("""() => Array.from(document.images)
        .filter(img => !(img.complete && img.naturalWidth > 0)).map(img => img.getAttribute('src'))""")
