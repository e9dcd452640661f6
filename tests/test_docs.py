"""The documentation site as a reader sees it, offline, in headless Chromium.

``make docs`` builds ``build/docs`` first (``make test`` does it before this
tier).  The faults guarded against: maths left as raw TeX or typeset by a
MathJax fetched from a CDN (which a reader offline, and this machine, cannot
load), figures that do not load, internal links to missing pages or anchors,
a module of ``fracgrasp/`` or a numbered notebook without its page,
notebook pages rendered from output-free copies, and code blocks cut off at
1,280 px.  Chromium loads every page once (``rendered``), at 1,280 px, and
each check reads what it needs from that one pass.
"""

from __future__ import annotations

import html
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import chromium
import docs_site
import pytest
from playwright.sync_api import sync_playwright

from fracgrasp.core import paths

pytestmark = pytest.mark.browser

SITE = docs_site.SITE
WIDTH = 1280
"""The viewport's width (px) at which every page is loaded: a laptop's."""


@pytest.fixture(scope="module")
def site() -> Path:
    if not (SITE / "index.html").is_file():
        pytest.fail(f"{SITE / 'index.html'} is missing: build the site with `make docs` first")
    return SITE


def _pages(site: Path) -> list[Path]:
    skip = {"_static", "_sources", "_images"}
    return sorted(p for p in site.rglob("*.html") if not skip & set(p.relative_to(site).parts))


class _Links(HTMLParser):
    """Collects ids and the href/src of every element of one page."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("id", "name") and value:
                self.ids.add(value)
            if name in ("href", "src") and value:
                self.links.append(value)


def _parse(page: Path) -> _Links:
    parser = _Links()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser


def test_no_internal_link_or_anchor_is_broken(site):
    parsed = {p: _parse(p) for p in _pages(site)}
    broken, checked = [], 0
    for page, links in parsed.items():
        for link in links.links:
            parts = urlsplit(link)
            if parts.scheme or link.startswith("//"):
                continue  # external (none may be loaded: see the network test)
            target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
            if target.is_dir():
                target = target / "index.html"
            checked += 1
            if not target.is_file():
                broken.append(f"{page.relative_to(site)} -> {link} (no file)")
            elif parts.fragment and target.suffix == ".html":
                ids = (parsed.get(target) or _parse(target)).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{page.relative_to(site)} -> {link} (no anchor)")
    assert checked > 500, f"only {checked} internal links found: is the site complete?"
    assert not broken, f"{len(broken)} broken internal links:\n" + "\n".join(broken[:40])


def test_every_module_of_the_package_has_an_api_page(site):
    package = paths.ROOT / "fracgrasp"
    names = [  # every subpackage and every module in one, as dotted names
        ".".join(("fracgrasp", *p.relative_to(package).with_suffix("").parts)).removesuffix(
            ".__init__"
        )
        for p in package.rglob("*.py")
        if p.parent != package and (p.stem == "__init__" or not p.stem.startswith("_"))
    ]
    assert len(names) >= 60
    missing = []
    for name in ["fracgrasp", *sorted(names)]:
        page = site / "api" / f"{name}.html"
        # the module anchor exists only when autodoc imported the module and documented it
        if not page.is_file() or f'id="module-{name}"' not in page.read_text(encoding="utf-8"):
            missing.append(name)
    assert not missing, f"modules without an API page: {missing}"


def test_every_numbered_notebook_has_a_page_with_its_executed_outputs(site):
    notebooks = docs_site.generator().numbered_notebooks()
    assert len(notebooks) >= 8
    problems = []
    for nb in notebooks:
        page = site / "notebooks" / f"{nb.stem}.html"
        if not page.is_file():
            problems.append(f"{nb.name}: no page")
            continue
        html = page.read_text(encoding="utf-8")
        # executed copies carry outputs; the stored notebooks have none
        if html.count('class="cell_output') < 1:
            problems.append(f"{nb.name}: page shows no outputs (rendered from an unexecuted copy?)")
    assert not problems, "\n".join(problems)


def test_every_figure_in_the_readme_table_is_on_its_paper_figure_page(site):
    gen = docs_site.generator()
    rows = gen.readme_table()
    assert sum(len(row.files) for row in rows) >= 20
    missing = []
    for row in rows:
        for name in row.files:
            number = gen.paper_figure(row, name)
            page = (
                site / "figures" / (f"fig{number:02d}.html" if number else "beyond_the_paper.html")
            )
            if not page.is_file() or f"_images/{name}" not in page.read_text(encoding="utf-8"):
                missing.append(f"{name} (expected on {page.relative_to(site)})")
    assert not missing, "figures without their image on their figure page:\n" + "\n".join(missing)


_PAGE_CHECK = """async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) await MathJax.startup.promise;
  const maths = [...document.querySelectorAll('.math')];
  const untypeset = maths.filter(e => !e.querySelector('mjx-container')).map(e => e.textContent);
  // text a reader sees outside code: raw TeX delimiters there mean maths was not typeset
  const clone = document.querySelector('main, body').cloneNode(true);
  clone.querySelectorAll('pre, code, mjx-container, script, style, .highlight').forEach(e => e.remove());
  const text = clone.textContent;
  const raw = (text.match(/\\\\\\(|\\\\\\[|\\$\\$|\\$[^$\\s][^$\\n]{0,80}\\$/g) || []).slice(0, 3);
  const images = [...document.images].map(i => ({src: i.getAttribute('src'), w: i.naturalWidth}));
  return {maths: maths.length, untypeset: untypeset.slice(0, 3), raw, images};
}"""


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module's page checks (its start costs more than a page)."""
    with sync_playwright() as p:
        browser = chromium.launch(p)
        try:
            yield browser
        finally:
            browser.close()


def _longest_code_lines(site: Path, n: int) -> list[Path]:
    """The ``n`` pages of the site whose code blocks hold the longest lines (characters)."""
    longest = {}
    for page in _pages(site):
        blocks = re.findall(r"<pre[^>]*>(.*?)</pre>", page.read_text(encoding="utf-8"), re.S)
        lines = [
            html.unescape(re.sub(r"<[^>]+>", "", line)) for b in blocks for line in b.split("\n")
        ]
        if lines:
            longest[page] = max(len(line) for line in lines)
    return sorted(longest, key=lambda p: (-longest[p], p.as_posix()))[:n]


CODE_BLOCKS_CUT = """(disable) => {
  for (const link of document.querySelectorAll('link[href*="fracgrasp.css"]')) link.disabled = disable;
  return [...document.querySelectorAll('pre')]
    .filter(e => e.clientWidth > 0 && e.scrollWidth > e.clientWidth + 1)
    .map(e => `${e.scrollWidth} > ${e.clientWidth}: ${e.innerText.slice(0, 50)}`);
}"""
"""The code blocks wider than their box; ``disable``: with the docs' own stylesheet switched off."""

CODE_PAGES = 8
"""How many pages the code-block check looks at: those with the longest code lines."""


@pytest.fixture(scope="module")
def rendered(site, browser):
    """Every page loaded in headless Chromium at 1,280 px: what it typeset, loaded and fetched.

    On the :data:`CODE_PAGES` pages whose code lines are longest, also the code blocks
    wider than their box (``"code"``), then the same with the docs' stylesheet switched
    off (``"unstyled"``), last, so that it changes nothing the other checks read.
    """
    results, external, errors = {}, [], []
    code_pages = set(_longest_code_lines(site, CODE_PAGES))
    page = browser.new_page(viewport={"width": WIDTH, "height": 900})
    try:
        page.on("pageerror", lambda exc: errors.append(f"{page.url}: {exc}"))
        page.on(
            "request",
            lambda r: (
                None if r.url.startswith(("file:", "data:", "blob:")) else external.append(r.url)
            ),
        )
        for path in _pages(site):
            page.goto(path.as_uri(), wait_until="load")
            result = page.evaluate(_PAGE_CHECK)
            if path in code_pages:
                result["code"] = page.evaluate(CODE_BLOCKS_CUT, False)
                result["unstyled"] = page.evaluate(CODE_BLOCKS_CUT, True)
            results[path.relative_to(site).as_posix()] = result
    finally:
        page.close()
    return results, external, errors


def test_pages_fetch_nothing_from_the_network(rendered):
    results, external, _ = rendered
    assert len(results) > 30
    assert not external, f"pages requested {len(external)} outside resources: {external[:5]}"


def test_pages_run_their_scripts_without_errors(rendered):
    _, _, errors = rendered
    assert not errors, "JavaScript errors (theme, search, MathJax):\n" + "\n".join(errors[:10])


def test_all_maths_is_typeset_by_the_bundled_mathjax(rendered):
    results, _, _ = rendered
    with_maths = {name: r for name, r in results.items() if r["maths"]}
    # the index and the failure-task notebook carry maths; a site without any means it was dropped
    assert "index.html" in with_maths and "notebooks/01_failure_task.html" in with_maths
    assert sum(r["maths"] for r in with_maths.values()) > 100
    bad = {n: r["untypeset"] for n, r in with_maths.items() if r["untypeset"]}
    assert not bad, f"maths left untypeset: {bad}"
    raw = {n: r["raw"] for n, r in results.items() if r["raw"]}
    assert not raw, f"raw TeX left in the text of: {raw}"


def test_every_image_loads(rendered):
    results, _, _ = rendered
    images = [(n, i) for n, r in results.items() for i in r["images"]]
    assert len(images) > 40, f"only {len(images)} images on the whole site"
    broken = [f"{n}: {i['src']}" for n, i in images if not i["w"]]
    assert not broken, "images that did not load:\n" + "\n".join(broken)
    for name, r in results.items():
        if name.startswith("figures/"):
            assert r["images"], f"{name}: a paper-figure page without a figure"


def test_the_docs_code_blocks_fit_1280_px(rendered):
    results, _, _ = rendered
    # where a line is likeliest to be cut off: the pages with the longest code lines
    checked = {name: r for name, r in results.items() if "code" in r}
    assert len(checked) == CODE_PAGES
    assert {name: r["code"] for name, r in checked.items() if r["code"]} == {}
    # the check can fail: without the docs' stylesheet the same pages have blocks cut off
    assert any(r["unstyled"] for r in checked.values())


def test_raw_tex_detector_catches_untypeset_maths(browser, tmp_path):
    """The page check itself: a page whose maths MathJax never saw must be reported."""
    page_file = tmp_path / "raw.html"
    page_file.write_text(
        '<html><body><main><p>Q is <span class="math">\\(w_y\\)</span> and $M_b$ here.</p>'
        '<img src="missing.png"></main></body></html>'
    )
    page = browser.new_page()
    try:
        page.goto(page_file.as_uri(), wait_until="load")
        r = page.evaluate(_PAGE_CHECK)
    finally:
        page.close()
    assert r["untypeset"] == ["\\(w_y\\)"]
    assert r["raw"] and re.search(r"M_b", " ".join(r["raw"]))
    assert r["images"] == [{"src": "missing.png", "w": 0}]
