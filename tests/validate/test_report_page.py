"""The validation report as a page (report.html): built from a stand-in report (no rendering), and opened in
headless chromium (figures load, sorting and filtering work, no console error, a screenshot)."""

import re
import time
from html.parser import HTMLParser
from pathlib import Path

import pytest

from imageform.validate.page import ERRATA_FILE, errata_checks, errata_entries, write_validation_page

from ..browser import broken_images, open_page
from .report_standin import standin_report

SCREENSHOTS = Path(__file__).resolve().parents[2] / "renders" / "test-screenshots"


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


@pytest.fixture
def page_file(tmp_path):
    report = standin_report(tmp_path)
    return write_validation_page(report, tmp_path), report


class TestPageFromStandIn:
    def test_every_claim_is_a_row_with_its_numbers(self, page_file):
        path, report = page_file
        html = path.read_text()
        for check in report["checks"]:
            assert f'id="claim-{check["id"]}"' in html
        assert "0.2501 ± 0.001" in html                     # measured ± SE of eq5
        assert ">0.333<" in html                             # eq14's printed value

    def test_figures_are_beside_it_and_exist(self, page_file):
        path, _ = page_file
        parser = _Tags()
        parser.feed(path.read_text())
        sources = [a["src"] for tag, a in parser.tags if tag == "img"]
        assert sources, "no figure on the page"
        for src in sources:
            assert (path.parent / src).is_file(), src

    def test_nothing_comes_from_the_network(self, page_file):
        path, _ = page_file
        parser = _Tags()
        parser.feed(path.read_text())
        for tag, attrs in parser.tags:
            for key in ("src", "href"):
                assert not re.match(r"(https?:)?//", attrs.get(key) or ""), (tag, attrs)

    def test_embedded_figures_are_data_uris(self, tmp_path):
        report = standin_report(tmp_path)
        html = write_validation_page(report, tmp_path, embed=True).read_text()
        assert 'src="data:image/png;base64,' in html and 'src="figures/' not in html

    def test_text_is_escaped(self, page_file):
        html = page_file[0].read_text()
        assert "a &lt;b&gt;title&lt;/b&gt; with markup &amp; an ampersand" in html

    def test_errata_with_their_derivations_linked_from_their_claims(self, page_file):
        html = page_file[0].read_text()
        entries = dict((e, body) for e, _, body in errata_entries(ERRATA_FILE.read_text()))
        assert 'id="erratum-E4"' in html and 'href="#erratum-E4"' in html     # eq14's erratum
        assert 'id="erratum-E3"' in html and 'href="#erratum-E3"' in html     # eq9's
        assert "Derivation" in entries["E2"] and "<strong>Derivation.</strong>" in html
        assert len(entries) >= 17

    def test_skipped_rows_with_their_reasons(self, page_file):
        html = page_file[0].read_text()
        section = html[html.index('id="skipped"'):]
        assert "lens_optiland" in section and "optiland is not installed" in section

    def test_filters_offer_every_status_and_evidence(self, page_file):
        html = page_file[0].read_text()
        for value in ("confirmed", "erratum", "failed", "skipped"):
            assert f'<option value="{value}">' in html
        for value in ("render", "derivation"):
            assert f'<option value="{value}">' in html

    def test_without_the_errata_file_the_page_says_so(self, tmp_path):
        html = write_validation_page(standin_report(tmp_path), tmp_path, errata_file=tmp_path / "none.md").read_text()
        assert "docs/errata.md is not in this installation" in html


def test_the_errata_table_names_check_ids():
    checks = errata_checks(ERRATA_FILE.read_text())
    assert checks["E4"] == ["eq14"] and "eq29a" in checks["E3"] and "eq27_f*" in checks["A1"]


def test_the_page_in_headless_chromium(tmp_path):
    """Every figure loads, a click on a header sorts, the status and evidence filters and the text box filter,
    no console error and no network request; a screenshot is saved under renders/test-screenshots."""
    from playwright.sync_api import sync_playwright

    path = write_validation_page(standin_report(tmp_path), tmp_path)
    start = time.perf_counter()
    with sync_playwright() as playwright:
        browser, page, errors = open_page(playwright, path.as_uri())
        try:
            assert broken_images(page) == []
            assert page.locator("img").count() >= 5

            def ids():
                return page.locator("#report-table tbody tr:not([hidden]) td:first-child").all_inner_texts()

            assert ids() == ["eq5", "eq14", "eq9", "eq4", "lens_optiland"]          # the report's order
            page.click("th[data-key=measured]")                                  # numbers; none last
            assert ids() == ["eq14", "eq5", "eq4", "eq9", "lens_optiland"]
            page.click("th[data-key=measured]")
            assert ids() == ["lens_optiland", "eq9", "eq4", "eq5", "eq14"]
            page.click("th[data-key=id]")                                        # text
            assert ids() == ["eq14", "eq4", "eq5", "eq9", "lens_optiland"]
            page.select_option("select[data-filter=status]", "erratum")
            assert sorted(ids()) == ["eq14", "eq9"]
            page.select_option("select[data-filter=evidence]", "derivation")
            assert ids() == ["eq9"]
            page.select_option("select[data-filter=status]", "")
            page.select_option("select[data-filter=evidence]", "")
            page.fill("#search", "optiland")
            assert ids() == ["lens_optiland"]
            page.fill("#search", "")
            assert len(ids()) == 5
            SCREENSHOTS.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(SCREENSHOTS / "validation_report.png"), full_page=True)
            assert errors == []
        finally:
            browser.close()
    assert time.perf_counter() - start < 30
