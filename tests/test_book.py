"""The book: built from the committed notebooks with warnings as errors, then read page by page
in headless Chromium, offline.

The build (``jupyter-book build notebooks --all -W``, the README's command) writes
``notebooks/_build/html``; the browser checks need Debian's ``chromium`` and skip, saying why,
where it is absent. Two screenshots are written to ``notebooks/_build/screenshots``.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from helpers import require

from derivations.verdicts import registry

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
BUILD = NOTEBOOKS / "_build"
HTML = BUILD / "html"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
#: Schemes a page may load from: the build itself, and what a page makes in memory.
LOCAL_SCHEMES = {"file", "data", "blob", "about"}
#: MathJax typesets a long chapter in seconds, but a busy 2-core machine needs far more.
PAGE_TIMEOUT_MS = 300_000
#: Pages photographed into notebooks/_build/screenshots: the landing page and a chapter.
SCREENSHOTS = ("index.html", "05_rotation_and_centre.html")


def _extension():
    spec = importlib.util.spec_from_file_location(
        "resection_book", NOTEBOOKS / "_ext" / "resection_book.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --- the build --------------------------------------------------------------------------


def _build(source: Path) -> tuple[int, str]:
    """``jupyter-book build SOURCE --all -W``: exit status and output without colours."""
    jupyter_book = Path(sys.executable).parent / "jupyter-book"
    run = subprocess.run(
        [str(jupyter_book), "build", str(source), "--all", "-W", "--keep-going"],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    return run.returncode, re.sub(r"\x1b\[[0-9;]*m", "", run.stdout + run.stderr)


@pytest.fixture(scope="module")
def book() -> Path:
    """Build the book from scratch (``--all``) with warnings as errors."""
    status, output = _build(NOTEBOOKS)
    assert status == 0, f"book build failed:\n{output[-8000:]}"
    return HTML


@pytest.mark.slow
def test_build_fails_on_a_missing_page_link_or_figure(tmp_path: Path) -> None:
    """With the book's own configuration, a page left out of the table of contents, a broken
    cross-link and a missing figure each stop the build."""
    for name in ("_config.yml", "references.bib"):
        shutil.copy(NOTEBOOKS / name, tmp_path / name)
    shutil.copytree(NOTEBOOKS / "_ext", tmp_path / "_ext")
    pages = {
        "_toc.yml": "format: jb-book\nroot: index\nchapters:\n  - file: a\n",
        "index.md": "# Home\n\nSee [a](a.md).\n",
        "a.md": "# A\n\n[gone](missing.ipynb) and ![figure](nofig.png)\n",
        "b.md": "# B\n\nIn no table of contents.\n",
    }
    for name, text in pages.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    status, output = _build(tmp_path)
    assert status != 0
    assert "b.md: WARNING: document isn't included in any toctree" in output
    assert "cross-reference target not found: 'missing.ipynb'" in output
    assert "image file not readable: nofig.png" in output


def _sources() -> list[Path]:
    return sorted(
        p for p in NOTEBOOKS.iterdir() if p.suffix in {".ipynb", ".md"} and p.name != "README.md"
    )


@pytest.mark.slow
def test_every_notebook_and_page_is_in_the_book(book: Path) -> None:
    missing = [p.name for p in _sources() if not (book / f"{p.stem}.html").is_file()]
    assert not missing, f"sources without a page in the book: {missing}"


def test_pages_show_no_nbval_marker(book: Path) -> None:
    shown = [p.name for p in _pages(book) if "NBVAL_" in p.read_text(encoding="utf-8")]
    assert not shown, f"nbval markers visible on {shown}"


@pytest.mark.slow
def test_errata_page_says_what_the_registry_says(book: Path) -> None:
    """Every erratum of the verdict registry (what ``python -m derivations --json`` prints) has
    its section on the errata page, and no equation that holds is listed there."""
    verdicts = [v.as_json() for v in registry()]  # cached within one test run
    ids = _Anchors.of(book / "errata.html")
    errata = {v["equation"] for v in verdicts if v["verdict"] == "erratum"}
    listed = {i.removeprefix("eq-") for i in ids if i.startswith("eq-")}
    assert errata and listed == errata


def test_nbval_markers_are_removed_and_figures_hidden() -> None:
    ext = _extension()
    nb = {
        "cells": [
            {"cell_type": "code", "metadata": {}, "outputs": [],
             "source": ["# NBVAL_IGNORE_OUTPUT\n", "x = 1\n", "  # NBVAL_SKIP\n", "y = 2"]},
            {"cell_type": "code", "metadata": {"tags": ["nbval-ignore-output"]},
             "outputs": [{"output_type": "display_data", "data": {"image/png": "AA=="}}],
             "source": "plot()"},
            {"cell_type": "code", "metadata": {"tags": ["show-input"]},
             "outputs": [{"output_type": "display_data", "data": {"image/png": "AA=="}}],
             "source": "plot()"},
            {"cell_type": "markdown", "metadata": {}, "source": "# NBVAL_SKIP is text here"},
        ]
    }  # fmt: skip
    cells = json.loads(ext.clean_notebook(json.dumps(nb)))["cells"]
    assert cells[0]["source"] == "x = 1\ny = 2"
    assert cells[1]["metadata"]["tags"] == ["nbval-ignore-output", "hide-input"]
    assert cells[2]["metadata"]["tags"] == ["show-input"]
    assert cells[3]["source"] == "# NBVAL_SKIP is text here"


def test_generated_tables_escape_markdown() -> None:
    ext = _extension()
    verdicts = [
        {"equation": "1", "verdict": "holds", "why": "a | b with $x$", "printed": "x"},
        {"equation": "2", "verdict": "erratum", "why": "y*z", "printed": "y", "corrected": "z"},
    ]
    text = ext.fill_markers("A\n<!-- verdicts:table -->\nB", verdicts)
    assert text.splitlines() == [
        "A",
        "| eq. | verdict | why |",
        "|---|---|---|",
        "| 1 | holds | a \\| b with \\$x\\$ |",
        "| 2 | [erratum](errata.md#eq-2) | y\\*z |",
        "B",
    ]
    errata = ext.fill_markers("<!-- verdicts:errata -->", verdicts)
    assert "## Eq. 2" in errata and "Eq. 1" not in errata
    assert "```{math}\ny\n```" in errata and "```{math}\nz\n```" in errata


# --- the pages in a browser -------------------------------------------------------------


def _pages(book: Path) -> list[Path]:
    return sorted(p for p in book.glob("*.html"))


class _Anchors(HTMLParser):
    """The ids (and names) an HTML file defines: the targets of ``page.html#anchor``."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for key, value in attrs:
            if key in {"id", "name"} and value:
                self.ids.add(value)

    @classmethod
    def of(cls, path: Path) -> set[str]:
        parser = cls()
        parser.feed(path.read_text(encoding="utf-8"))
        return parser.ids


# Run in the page after MathJax has finished: what a reader would see that is wrong.
PAGE_REPORT = """async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  const text = (root) => {
    const copy = root.cloneNode(true);
    copy.querySelectorAll('pre, code, script, style, mjx-container, .highlight')
        .forEach((e) => e.remove());
    return copy.textContent;
  };
  const main = document.querySelector('main') || document.body;
  const math = [...document.querySelectorAll('.math')];
  return {
    mathjax: Boolean(window.MathJax && MathJax.startup),
    math: math.length,
    untypeset: math.filter((e) => !e.querySelector('mjx-container'))
        .map((e) => e.textContent.slice(0, 80)),
    errors: [...document.querySelectorAll('mjx-merror')].map((e) => e.textContent.slice(0, 80)),
    text: text(main),
    images: [...document.images].map((i) => ({src: i.src, ok: i.complete && i.naturalWidth > 0})),
    links: [...document.querySelectorAll('a[href]')].map((a) => a.href),
  };
}"""


@pytest.fixture(scope="module")
def browser(book: Path):
    require("chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield launched
        launched.close()


def _visit(browser, page_path: Path) -> dict:
    """Load one page in a fresh context; every request leaving the build is refused and
    recorded."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    outside: list[str] = []
    failed: list[str] = []
    console: list[str] = []

    def route(r) -> None:
        if urlsplit(r.request.url).scheme in LOCAL_SCHEMES:
            r.continue_()
        else:
            outside.append(r.request.url)
            r.abort()

    context.route("**/*", route)
    page = context.new_page()
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    page.on("console", lambda m: console.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: console.append(str(e)))
    page.on("requestfailed", lambda r: failed.append(f"{r.url} ({r.failure})"))
    page.goto(page_path.as_uri(), wait_until="load")
    report = page.evaluate(PAGE_REPORT)
    report.update(outside=outside, failed=failed, console=console, page=page, context=context)
    return report


def _broken_links(links: list[str], anchors: dict[Path, set[str]]) -> list[str]:
    broken = []
    for link in links:
        url = urlsplit(link)
        if url.scheme != "file":
            continue  # a link to the web is not loaded by the page
        target = Path(unquote(url.path))
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            broken.append(link)
        elif url.fragment and target.suffix == ".html":
            if target not in anchors:
                anchors[target] = _Anchors.of(target)
            if unquote(url.fragment) not in anchors[target]:
                broken.append(link)
    return broken


RAW_TEX = ("$$", "\\begin{", "\\(", "\\[")


def _problems(report: dict, anchors: dict[Path, set[str]]) -> list[str]:
    """What is wrong with one visited page, as readable lines (empty: nothing)."""
    found = [f"request outside the build: {u}" for u in report["outside"]]
    found += [f"failed request: {u}" for u in report["failed"]]
    found += [f"console error: {m}" for m in report["console"]]
    found += [f"MathJax did not typeset: {m!r}" for m in report["untypeset"]]
    found += [f"MathJax error: {m!r}" for m in report["errors"]]
    found += [f"raw TeX visible: {s!r}" for s in RAW_TEX if s in report["text"]]
    found += [f"image not loaded: {i['src']}" for i in report["images"] if not i["ok"]]
    found += [f"broken link: {u}" for u in _broken_links(report["links"], anchors)]
    if report["math"] and not report["mathjax"]:
        found.append("page has math but MathJax did not load")
    return found


@pytest.mark.slow
def test_every_page_renders_offline(book: Path, browser) -> None:
    problems: dict[str, list[str]] = {}
    anchors: dict[Path, set[str]] = {}
    typeset = 0
    shots = BUILD / "screenshots"
    shots.mkdir(exist_ok=True)
    for path in _pages(book):
        report = _visit(browser, path)
        typeset += report["math"] - len(report["untypeset"])
        if path.name in SCREENSHOTS:
            figure = report["page"].locator("main img")
            if figure.count():
                figure.first.scroll_into_view_if_needed()  # a chapter: show a figure
            report["page"].screenshot(path=str(shots / f"{path.stem}.png"))
        report["context"].close()
        if found := _problems(report, anchors):
            problems[path.name] = found
    assert not problems, json.dumps(problems, indent=1, ensure_ascii=False)
    assert typeset > 100, f"only {typeset} equations typeset in the whole book"
    assert all((shots / f"{Path(n).stem}.png").stat().st_size > 0 for n in SCREENSHOTS)
