"""A crop report's HTML page as a reader sees it at 1,280 px, in headless Chromium (issue 20 §2).

The report is the template (``notebooks/07_crop_report.ipynb``) run by papermill for a
crop in its scene and exported by :func:`fracgrasp.reports.notebooks.notebook_to_html`, as
a batch does.  The faults guarded against: an element wider than its box at 1,280 px (a
table, a figure or a code block cut off or scrolling sideways), a page titled
"Notebook" instead of the crop, "At a glance" without P(success) or its warnings.  The
docs site's code blocks are checked at 1,280 px in ``tests/test_docs.py``, in its one pass
over the site's pages.  The screenshots are left in ``build/test-screens/`` for a person to look at.
"""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

import chromium
import docs_site
import nbformat
import pytest
from playwright.sync_api import sync_playwright

from fracgrasp.core import paths
from fracgrasp.grasping import quality
from fracgrasp.reports import notebooks

WIDTH = 1280
SCREENS = paths.BUILD / "test-screens"
SITE = docs_site.SITE

OVERFLOWING = """() => {
  const out = [];
  for (const el of document.querySelectorAll('body *')) {
    const style = getComputedStyle(el);
    if (style.display === 'none' || style.visibility === 'hidden' || el.clientWidth === 0) continue;
    if (el.scrollWidth > el.clientWidth + 1) {
      out.push(`${el.tagName.toLowerCase()}.${el.className}: ${el.scrollWidth} > ${el.clientWidth}`
               + ` (${(el.innerText || '').slice(0, 60).replace(/\\s+/g, ' ')})`);
    }
  }
  const doc = document.documentElement;
  if (doc.scrollWidth > doc.clientWidth) out.push(`page: ${doc.scrollWidth} > ${doc.clientWidth}`);
  return out;
}"""
"""Every rendered element whose content is wider than its box (scrollWidth > clientWidth)."""


def _render(html: Path, shot: str, width: int = WIDTH) -> dict:
    """Open ``html`` at ``width`` px, screenshot it to ``build/test-screens/<shot>``, report what overflows."""
    SCREENS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        browser = chromium.launch(p)
        try:
            page = browser.new_page(viewport={"width": width, "height": 900})
            page.goto(html.as_uri(), wait_until="load")
            page.screenshot(path=str(SCREENS / shot), full_page=True)
            return {
                "title": page.title(),
                "overflowing": page.evaluate(OVERFLOWING),
                "text": page.inner_text("body"),
            }
        finally:
            browser.close()


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    """The tomato on the Robotiq 2F-85 in its truss, as a batch reports it (summary and page)."""
    out = tmp_path_factory.mktemp("report")
    summary = out / "summary.json"
    nb = notebooks.run_notebook(
        paths.NOTEBOOKS / "07_crop_report.ipynb",
        out / "tomato_truss.ipynb",
        {
            "crop_name": "tomato_truss",
            "gripper": "robotiq_2f85",
            "scene": "truss_neighbours",
            "summary_path": str(summary),
            "estimated": ["stem_length_mm", "poisson_ratio"],
        },
    )
    html = notebooks.notebook_to_html(nb, out / "tomato_truss.html")
    return {"summary": json.loads(summary.read_text()), **_render(html, "report_1280.png")}


@pytest.mark.browser
def test_the_report_fits_1280_px(report):
    assert report["overflowing"] == []


@pytest.mark.browser
def test_the_report_is_titled_with_the_crop_and_says_its_facts_at_a_glance(report):
    assert report["title"] == "tomato_truss"
    summary = report["summary"]
    glance = report["text"].split("At a glance", 1)[1].split("1. The failure task", 1)[0]
    for label, value in summary["facts"].items():
        assert f"{label}: {value}" in glance  # as summary.json words it
    assert "P(success): " in glance
    for w in summary["warnings"]:
        assert w in glance
    assert ("Warnings: none" in glance) == (not summary["warnings"])


def test_the_html_title_is_the_crop_not_notebook(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# Harvest report: plum")]
    nb.metadata["papermill"] = {"parameters": {"crop_name": "plum"}}
    nbformat.write(nb, tmp_path / "a.ipynb")
    html = notebooks.notebook_to_html(tmp_path / "a.ipynb", tmp_path / "plum_sweep_1.html")
    assert "<title>plum</title>" in html.read_text()
    del nb.metadata["papermill"]  # not a papermill run: the file's name
    nbformat.write(nb, tmp_path / "b.ipynb")
    html = notebooks.notebook_to_html(tmp_path / "b.ipynb", tmp_path / "cherry.html")
    assert "<title>cherry</title>" in html.read_text()


@pytest.mark.browser
def test_the_explorer_docs_page_shows_its_figure_not_widget_text():
    page = SITE / "notebooks" / "08_explore.html"
    if not page.is_file():
        pytest.fail(f"{page} is missing: build the site with `make docs` first")
    html = page.read_text(encoding="utf-8")
    assert "VBox(children=" not in html and "Output()" not in html
    assert html.count("<img") >= 1  # the explorer's figure at the crop's values


ASCII_MATHS = ("||", "^T", "^-1", " in N(", "alpha", "mu ", ">= 1", "d_i")
"""What the API docstrings of quality wrote as code before they typeset it (issue 20)."""


def test_the_quality_docstrings_typeset_their_maths():
    docs = {"fracgrasp.grasping.quality": quality.__doc__}
    for name in quality.__all__:
        obj = getattr(quality, name)
        docs[name] = inspect.getdoc(obj) or ""
        for member, value in vars(obj).items() if inspect.isclass(obj) else ():
            if not member.startswith("_") and getattr(value, "__doc__", None):
                docs[f"{name}.{member}"] = inspect.getdoc(value) or ""
    literal = re.compile(r"``(.+?)``")
    ascii_maths = {
        name: hit
        for name, text in docs.items()
        for hit in literal.findall(text)
        if any(m in hit for m in ASCII_MATHS) and not hit.startswith(("'", ">>>"))
    }
    assert ascii_maths == {}
    assert sum(text.count(":math:`") for text in docs.values()) > 30
    assert ".. math::" in quality.__doc__  # eq. (15)'s program as a display
