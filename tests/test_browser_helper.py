"""The browser tests' set-up: without chromium they are skipped with the reason, never failed."""

import pytest

from . import browser


@pytest.mark.parametrize("uid, apt, words", [(1000, "/usr/bin/apt-get", "not root"),
                                             (0, None, "not Debian"),
                                             (0, "/usr/bin/apt-get", "tools/ensure-chromium.sh")])
def test_no_chromium_is_a_skip_with_its_reason(monkeypatch, uid, apt, words):
    pytest.importorskip("playwright.sync_api")
    monkeypatch.setattr(browser.shutil, "which", lambda name: apt if name == "apt-get" else None)
    monkeypatch.setattr(browser.os, "geteuid", lambda: uid)
    with pytest.raises(pytest.skip.Exception, match=words):
        browser.chromium_path()


def test_root_runs_chromium_without_its_sandbox(monkeypatch):
    monkeypatch.setattr(browser.os, "geteuid", lambda: 0)
    assert browser.launch_arguments() == ["--no-sandbox"]
    monkeypatch.setattr(browser.os, "geteuid", lambda: 1000)
    assert browser.launch_arguments() == []
