"""A sweep's figures and page from a stand-in table (no rendering): the x axis is the key that varies most,
the page lists every case with its preview inline, and opens cleanly in headless chromium."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from imageform.image import png_bytes
from imageform.sweeps.figures import key_unit, write_figures, x_key

from ..browser import broken_images, open_page

F_NUMBERS, DISTANCES = (2.8, 8.0), tuple(float(d) for d in range(400, 950, 50))


@pytest.fixture
def sweep(tmp_path):
    """example3_dof's shape: two f-numbers crossed with 11 focus distances; the last case failed."""
    rows = []
    for i, (n, d) in enumerate((n, d) for n in F_NUMBERS for d in DISTANCES):
        exr = tmp_path / "cases" / f"case-{i:03d}.exr"
        exr.parent.mkdir(exist_ok=True)
        exr.with_suffix(".png").write_bytes(png_bytes(np.full((8, 8), 20 * (i % 12), np.uint8), {}))
        rows.append({"case": f"{i:03d}", "camera.f_number": n, "camera.focus_distance": d,
                     "spot.diameter": 0.01 * abs(d - 550) / n, "spot.diameter.se": 1e-4,
                     "pred.objects.0.spot_rms_diameter_mm": 0.01 * abs(d - 550) / n, "exr": str(exr),
                     "seconds": 0.5, "error": ""})
    rows[-1]["error"] = "RuntimeError: a failed case"
    plan = SimpleNamespace(keys=("camera.f_number", "camera.focus_distance"), name="dof")
    return pd.DataFrame(rows), plan, tmp_path


def test_the_key_that_varies_most_is_on_the_x_axis(sweep):
    frame, plan, _ = sweep
    assert x_key(frame, plan.keys) == "camera.focus_distance"      # not the two-valued f-number


def test_units_of_keys():
    assert key_unit("camera.focus_distance") == "mm" and key_unit("camera.f_number") == ""
    assert key_unit("objects.0.center") == "mm" and key_unit("camera.film.tilt_0") == "deg"


def test_figures_and_page(sweep):
    frame, plan, folder = sweep
    paths = write_figures(frame, plan, folder)
    assert str(folder / "figures" / "spot_diameter.png") in paths
    html = (folder / "report.html").read_text()
    for case in frame["case"]:
        assert f'id="case-{case}"' in html
    assert html.count('src="cases/case-') == len(frame)
    assert "camera.focus_distance (mm)" in html and "RuntimeError: a failed case" in html
    assert '<option value="failed">' in html


def test_the_sweep_page_in_headless_chromium(sweep):
    from playwright.sync_api import sync_playwright

    frame, plan, folder = sweep
    write_figures(frame, plan, folder)
    with sync_playwright() as playwright:
        browser, page, errors = open_page(playwright, (folder / "report.html").as_uri())
        try:
            assert broken_images(page) == []
            page.select_option("select[data-filter=status]", "failed")
            assert page.locator("#report-table tbody tr:not([hidden])").count() == 1
            page.select_option("select[data-filter=status]", "")
            page.click("th[data-key=k1]")                   # focus distance, ascending
            first = page.locator("#report-table tbody tr td:nth-child(4)").all_inner_texts()
            assert [float(x) for x in first] == sorted(float(x) for x in first)
            page.screenshot(path=str(folder / "sweep.png"))
            assert errors == []
        finally:
            browser.close()
