"""The project speaks of the project, not of how it was built.

Every tracked text file (code, tests, docs, notebooks, generated files; not ``tests/data``,
which holds third-party data) is searched for references to the work's bookkeeping: tracker
numbers, numbered stages of the work, the task description, and commit hashes. Each rule is
narrow enough to leave alone what merely looks similar (hex colours, SHA-256 digests, C
preprocessor lines, URL fragments, ordinals in mathematics such as "the fourth root").

This file is the one place that must spell the forbidden forms out, so it is not searched.
"""

from __future__ import annotations

import json
import re
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXCLUDED_DIRS = ("tests/data/",)
THIS_FILE = Path(__file__).resolve().relative_to(ROOT).as_posix()

_ORDINAL = (
    r"(?:first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|eleventh|twelfth"
    r"|last|previous|next|earlier|later|this|that|current|\d+(?:st|nd|rd|th))"
)
#: (name, pattern): each match is a finding.
RULES: tuple[tuple[str, re.Pattern[str]], ...] = (
    # a tracker word followed by a number (see tests/data/history_phrases.txt)
    ("tracker number", re.compile(r"\b(?:issues?|PRs?|pull requests?|tickets?)\s*#?\d+", re.I)),
    # "#12" standing alone: not "#include", not "#fff"/"#1f77b4" or a quoted "#123" colour,
    # not a URL fragment ("page#12") or a Markdown heading ("# 1.")
    ("tracker number", re.compile(r"(?<![\w&/#\"'=:])#\d{1,5}\b(?![\w.-])")),
    # an ordinal or "this"/"earlier" before the word for a stage of the work
    ("stage of the work", re.compile(rf"\b{_ORDINAL}\s+(?:sessions?|rounds? of work)\b", re.I)),
    ("stage of the work", re.compile(r"\bsessions?\b(?! ?(?:state|cookie|id|token))", re.I)),
    # the task description named as such
    ("task description", re.compile(r"\b(?:the|this|our|per|in|from) brief\b(?! \w+ly\b)", re.I)),
    ("task description", re.compile(r"\bbrief (?:says|asks|requires|wants)\b", re.I)),
    # an explicit commit reference, whether or not the object exists here
    ("commit hash", re.compile(r"\bcommits?\s+[0-9a-f]{7,40}\b", re.I)),
)
#: a word of 7–40 hex digits with at least one digit and one letter; a finding if git knows it
HEX_WORD = re.compile(r"(?<![\w.+/=-])(?=[0-9a-f]*[a-f])(?=[a-f]*[0-9])[0-9a-f]{7,40}(?![\w+/=-])")


def _tracked_files() -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.decode()
    return [
        f
        for f in out.split("\0")
        if f and f != THIS_FILE and not f.startswith(EXCLUDED_DIRS) and (ROOT / f).is_file()
    ]


def _notebook_lines(path: Path) -> Iterator[tuple[str, str]]:
    """(where, line) for every source line and every text output line; images are skipped."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    for c, cell in enumerate(nb.get("cells", []), 1):
        texts = [("", cell.get("source", ""))]
        for out in cell.get("outputs", []):
            texts.append((" output", out.get("text", "")))
            for mime, data in out.get("data", {}).items():
                if mime.startswith("text/"):
                    texts.append((" output", data))
        for label, text in texts:
            text = "".join(text) if isinstance(text, list) else text
            for k, line in enumerate(text.splitlines(), 1):
                yield f"cell {c}{label} line {k}", line


def _lines(rel: str) -> Iterator[tuple[str, str]]:
    path = ROOT / rel
    raw = path.read_bytes()
    if b"\0" in raw[:8192]:
        return  # binary
    if rel.endswith(".ipynb"):
        for where, line in _notebook_lines(path):
            yield f"{rel}:{where}", line
        return
    for k, line in enumerate(raw.decode("utf-8", errors="replace").splitlines(), 1):
        yield f"{rel}:{k}", line


def _git_objects(words: set[str]) -> set[str]:
    """The words that name an existing git object (abbreviated or full) in this repository."""
    if not words:
        return set()
    ordered = sorted(words)
    res = subprocess.run(
        ["git", "cat-file", "--batch-check=%(objectname)"],
        cwd=ROOT,
        input="\n".join(ordered) + "\n",
        capture_output=True,
        text=True,
        check=True,
    )
    answers = res.stdout.splitlines()
    assert len(answers) == len(ordered), res.stdout
    # "<word> missing" / "<word> ambiguous" for non-objects
    absent = ("missing", "ambiguous")
    return {w for w, a in zip(ordered, answers, strict=True) if not a.endswith(absent)}


def _line_findings(line: str) -> list[tuple[str, re.Match[str]]]:
    """(rule, match) for every rule that matches ``line``, a span reported once."""
    found: list[tuple[str, re.Match[str]]] = []
    for name, pattern in RULES:
        for m in pattern.finditer(line):
            if not any(m.start() < f.end() and f.start() < m.end() for _, f in found):
                found.append((name, m))
    return found


def findings(lines: Iterator[tuple[str, str]]) -> list[str]:
    """``where: rule: text`` for every hit in ``lines`` ((where, line) pairs)."""
    hits, hex_hits = [], []
    for where, line in lines:
        found = _line_findings(line)
        hits += [f"{where}: {name}: {m.group(0)!r}" for name, m in found]
        hex_hits += [
            (where, m.group(0))
            for m in HEX_WORD.finditer(line)
            if not any(f.start() <= m.start() < f.end() for _, f in found)
        ]
    known = _git_objects({w for _, w in hex_hits})
    hits += [f"{where}: commit hash: {w!r}" for where, w in hex_hits if w in known]
    return hits


@pytest.mark.slow
def test_no_file_speaks_of_the_history_of_the_work() -> None:
    hits = [h for rel in _tracked_files() for h in findings(_lines(rel))]
    assert not hits, "\n".join(hits)


def _head_abbrev() -> str:
    return subprocess.run(
        ["git", "rev-parse", "--short=9", "HEAD"], cwd=ROOT, capture_output=True, text=True,
        check=True,
    ).stdout.strip()  # fmt: skip


#: One phrase a line that each rule must find (kept in tests/data, which the rules skip).
PHRASES = (ROOT / "tests" / "data" / "history_phrases.txt").read_text(encoding="utf-8").splitlines()


@pytest.mark.parametrize("text", PHRASES)
def test_each_rule_finds_its_kind(text: str) -> None:
    assert findings(iter([("x", text)])), text


def test_a_commit_hash_of_this_repository_is_found() -> None:
    abbrev = _head_abbrev()
    assert findings(iter([("x", f"pinned at {abbrev} before the change")]))


@pytest.mark.parametrize(
    "text",
    [
        "#include <stdio.h>",
        "#define RESECTION_P3P_MAX 4",
        'color="#1f77b4"',
        "ax.plot(x, y, '#123')",
        "https://example.org/page#12",
        "# 1. set-up",
        "the fourth root of unity; the third point; the second solution",
        "a brief description of eq. 12",
        "SHA-256 " + "0123456789abcdef" * 4,
        "0x7f3a2b1c9d8e",
        "the float 1.0e-12 and the word facade",
        "deadbeef12 is a hex word that names no object here",
    ],
)
def test_look_alikes_are_not_findings(text: str) -> None:
    assert not findings(iter([("x", text)])), text
