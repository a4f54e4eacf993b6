"""
A report as one HTML page: summary, a sortable and filterable table, figures inline
===================================================================================

:func:`render_page` builds the page of a report (the validation's ``report.html``, a sweep's ``sweep.html``)
with Jinja2 from one template (:data:`TEMPLATE`, autoescaped). The page is self-contained: its style and its
small script are inline, it loads nothing from the network, and its figures are either embedded as ``data:``
URIs (``embed=True``) or linked beside it by relative paths.

The table is a :class:`Table`: columns (a column is sortable; one with ``filter=True`` gets a drop-down of its
values), and rows whose cells carry the text shown and the value sorted by. A click on a column's header sorts
by it (again: the other way); the drop-downs and the text box keep only the rows that match. Each row may carry
figures (shown inline as thumbnails, linked to the full size) and a detail block.

Errata and other long texts come as Markdown (:func:`markdown_html`, markdown-it-py with raw HTML disabled).

References
----------
Jinja2 documentation, "Template Designer Documentation": https://jinja.palletsprojects.com/en/stable/templates/
markdown-it-py: https://markdown-it-py.readthedocs.io/
"""

from __future__ import annotations

import base64
import math
import mimetypes
import os
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
from markdown_it import MarkdownIt

from .._atomic import write_text_atomic

__all__ = ["Column", "Cell", "Row", "Table", "Section", "Page", "TEMPLATE", "render_page", "write_page",
           "figure_source", "markdown_html", "number_text"]


@dataclass(frozen=True)
class Column:
    """A table column: its key in the rows' cells, its header, whether it is filtered by a drop-down."""

    key: str
    label: str
    filter: bool = False
    numeric: bool = False


@dataclass(frozen=True)
class Cell:
    """What a cell shows (``text``, escaped; or ``html``, trusted) and what it sorts by (``sort``)."""

    text: str = ""
    sort: float | str | None = None
    html: str | None = None
    css: str = ""


@dataclass
class Row:
    """A table row: cells by column key, figures shown inline (paths or data URIs), an optional detail block
    (trusted HTML) and an anchor id."""

    cells: dict
    figures: list = field(default_factory=list)
    detail: str = ""
    anchor: str = ""


@dataclass
class Table:
    columns: list
    rows: list
    caption: str = ""


@dataclass
class Section:
    """A titled block of trusted HTML (an erratum's derivation, the skipped rows ...)."""

    title: str
    html: str
    anchor: str = ""


@dataclass
class Page:
    title: str
    summary: list                      # lines of text, escaped
    table: Table
    sections: list = field(default_factory=list)
    figures: list = field(default_factory=list)      # (name, source, caption) shown at full size
    footer: str = ""


TEMPLATE = "report.html.j2"
"""The page's Jinja2 template, package data beside this module (autoescaped; ``| safe`` only on the trusted
HTML of sections and details)."""


def number_text(x) -> str:
    """A number as the report prints it (5 significant digits; ``-`` for none, ``n/a`` for non-finite).

    >>> number_text(0.123456789), number_text(None), number_text(float("nan")), number_text(2.5e-7)
    ('0.12346', '-', 'n/a', '2.500e-07')
    """
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    return f"{x:.5g}" if 1e-3 <= abs(x) < 1e5 else f"{x:.3e}"


def markdown_html(text: str) -> str:
    """Markdown (CommonMark with tables) as HTML; raw HTML in the text is escaped, never passed through."""
    return MarkdownIt("commonmark", {"html": False}).enable("table").render(text)


def figure_source(path, page_folder, embed: bool = False) -> str:
    """How the page refers to the figure file ``path``: a ``data:`` URI (``embed``) or its path relative to the
    page's folder (forward slashes)."""
    path = Path(path)
    if embed:
        kind = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"
    return Path(os.path.relpath(path, Path(page_folder))).as_posix()


def _sort_value(cell) -> str:
    if cell is None:
        return ""
    value = cell.sort if cell.sort is not None else cell.text
    if isinstance(value, float) and not math.isfinite(value):
        return "" if math.isnan(value) else ("1e308" if value > 0 else "-1e308")
    return str(value)


def render_page(page: Page) -> str:
    """The page's HTML (:data:`TEMPLATE`)."""
    env = jinja2.Environment(loader=jinja2.PackageLoader("imageform", "figures"), autoescape=True,
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    template = env.get_template(TEMPLATE)
    filter_values = {}
    for column in page.table.columns:
        if column.filter:
            values = [row.cells[column.key].text for row in page.table.rows if column.key in row.cells]
            filter_values[column.key] = sorted(set(values))
    return template.render(page=page, filter_values=filter_values, sort_value=_sort_value)


def write_page(page: Page, path) -> Path:
    """Write the page atomically to ``path``; returns the path."""
    return write_text_atomic(path, render_page(page))
