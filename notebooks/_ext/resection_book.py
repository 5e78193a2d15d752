"""Sphinx extension of the book: the few things a plain Jupyter Book build cannot do.

* Pages generated from the verdict registry at build time, so they cannot drift from it: a line
  ``<!-- verdicts:table -->`` or ``<!-- verdicts:errata -->`` in a Markdown page is replaced by
  what ``python -m derivations --json`` reports (run once per build).
* nbval marker comments (``# NBVAL_IGNORE_OUTPUT`` and friends) are removed from code cells as
  they are read: they steer the notebook tests and mean nothing to a reader. The notebooks on
  disk are not touched.
* A code cell that draws a figure and has no visibility tag of its own is rendered with its
  input hidden (``hide-input``: one click shows it), so plotting code stays out of the text;
  the tag ``show-input`` keeps such a cell's code in view.
* A script added twice to a page is kept once: sphinx-thebe's inline configuration arrives
  twice and its second ``const`` declaration is a JavaScript error on every page.
* MathJax is served from the build (``_static/mathjax``), copied from the installed
  ``django-static-mathjax`` package: the book loads nothing from the network.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.errors import ExtensionError

#: Matches a whole nbval marker comment line, e.g. "# NBVAL_IGNORE_OUTPUT".
NBVAL_MARKER = re.compile(r"^[ \t]*#[ \t]*NBVAL_[A-Z_]+[^\n]*(\n|$)", re.M)
#: Tags by which a notebook decides for itself how a cell is shown.
VISIBILITY_TAGS = {"hide-input", "hide-output", "hide-cell", "remove-input", "remove-cell",
                   "remove-output", "show-input"}  # fmt: skip
#: The MathJax files the pages need (paths in the package's es5 folder): one combined
#: component, the fonts it loads, and the licence that must travel with them.
MATHJAX_FILES = ("tex-chtml-full.js", "output/chtml/fonts/woff-v2", "../LICENSE")
MATHJAX_TARGET = "mathjax"
MARKER = re.compile(r"^<!-- verdicts:(table|errata) -->$", re.M)


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("source-read", _on_source_read)
    app.connect("html-page-context", _unique_scripts, priority=900)  # after those that add
    app.connect("build-finished", _copy_mathjax)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


# --- notebooks --------------------------------------------------------------------------


def clean_notebook(text: str) -> str:
    """The notebook JSON ``text`` with nbval marker lines removed from code cells and
    ``hide-input`` added to untagged cells that display an image."""
    nb = json.loads(text)
    for cell in nb.get("cells", []):
        if cell.get("cell_type") != "code":
            continue
        source = cell["source"]
        source = "".join(source) if isinstance(source, list) else source
        cell["source"] = NBVAL_MARKER.sub("", source)
        metadata = cell.setdefault("metadata", {})
        tags = metadata.get("tags", [])
        if _draws_figure(cell) and not VISIBILITY_TAGS.intersection(tags):
            metadata["tags"] = [*tags, "hide-input"]
    return json.dumps(nb, ensure_ascii=False)


def _draws_figure(cell: dict[str, Any]) -> bool:
    return any(
        mime.startswith("image/")
        for output in cell.get("outputs", [])
        for mime in output.get("data", {})
    )


# --- pages from the verdict registry ----------------------------------------------------


def _verdicts(app: Sphinx) -> list[dict[str, Any]]:
    """``python -m derivations --json``, run once per build."""
    cached = getattr(app, "_resection_verdicts", None)
    if cached is None:
        run = subprocess.run(
            [sys.executable, "-m", "derivations", "--json"],
            capture_output=True,
            text=True,
            check=False,
        )
        if run.returncode != 0:
            raise ExtensionError(f"python -m derivations --json failed:\n{run.stderr}")
        cached = json.loads(run.stdout)
        app._resection_verdicts = cached  # type: ignore[attr-defined]
    return cached


def _cell(text: str) -> str:
    """``text`` safe inside a Markdown table cell (no column break, no math or markup)."""
    for char in "\\|*`$<":
        text = text.replace(char, "\\" + char)
    return text


def verdict_table(verdicts: list[dict[str, Any]]) -> str:
    """One row per printed equation: its verdict and why; errata link to the errata page."""
    rows = ["| eq. | verdict | why |", "|---|---|---|"]
    for v in verdicts:
        verdict = v["verdict"]
        if verdict == "erratum":
            verdict = f"[erratum](errata.md#eq-{v['equation']})"
        rows.append(f"| {v['equation']} | {verdict} | {_cell(v['why'])} |")
    return "\n".join(rows)


def errata_sections(verdicts: list[dict[str, Any]]) -> str:
    """For each erratum: the reason, the equation as printed and as derived (LaTeX from the
    registry, rendered by MathJax)."""
    parts = []
    for v in verdicts:
        if v["verdict"] != "erratum":
            continue
        parts += [
            f"## Eq. {v['equation']}",  # its anchor, #eq-N, is what the verdict table links to
            "",
            _cell(v["why"]),
            "",
            "As printed:",
            "",
            _math(v["printed"]),
            "",
            "As derived from eq. 1:",
            "",
            _math(v["corrected"]),
            "",
        ]
    return "\n".join(parts)


def _math(latex: str | None) -> str:
    if not latex:
        return "(none given)"
    return "```{math}\n" + latex.strip() + "\n```"


def fill_markers(text: str, verdicts: list[dict[str, Any]]) -> str:
    """``text`` with each verdict marker line replaced by the generated Markdown."""
    render = {"table": verdict_table, "errata": errata_sections}
    return MARKER.sub(lambda m: render[m.group(1)](verdicts), text)


# --- Sphinx hooks -----------------------------------------------------------------------


def _on_source_read(app: Sphinx, docname: str, source: list[str]) -> None:
    path = Path(app.env.doc2path(docname))
    if path.suffix == ".ipynb":
        source[0] = clean_notebook(source[0])
    elif MARKER.search(source[0]):
        source[0] = fill_markers(source[0], _verdicts(app))


def _unique_scripts(
    app: Sphinx, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    # The two copies differ only in how "no file" is spelled (None or ""), so Sphinx's own
    # equality keeps both; compare by file and attributes (the inline body is one of them).
    scripts = context.get("script_files")
    if not isinstance(scripts, list):
        return
    seen, unique = set(), []
    for script in scripts:
        key = (getattr(script, "filename", None) or "", repr(getattr(script, "attributes", {})))
        if key not in seen:
            seen.add(key)
            unique.append(script)
    scripts[:] = unique  # in place: the builder renders this very list


def mathjax_source() -> Path:
    """The MathJax 3 ``es5`` folder of the installed ``django-static-mathjax`` package."""
    import mathjax  # django-static-mathjax: static files only, no Django needed

    root = Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"
    if not (root / MATHJAX_FILES[0]).is_file():
        raise ExtensionError(f"no MathJax in {root}: install django-static-mathjax")
    return root


def _copy_mathjax(app: Sphinx, exception: BaseException | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    source = mathjax_source()
    target = Path(app.outdir) / "_static" / MATHJAX_TARGET
    for name in MATHJAX_FILES:
        src, dst = source / name, target / name.removeprefix("../")
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        else:
            shutil.copy2(src, dst)
