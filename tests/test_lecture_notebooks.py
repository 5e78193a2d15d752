"""The derivation notebooks (01, 02, 03, 05) as lessons: linked to the notation table, every
printed equation quoted, 2–4 exercises with checked solutions, readable outputs, nbval tags."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
#: The derivation notebooks and the printed equations each one quotes.
LESSONS = {
    "01_cayley_rotation.ipynb": {"2", "3"},
    "02_collinearity_and_elimination.ipynb": {"1", "4", "5", "6", "7"},
    "03_scale_factor_system.ipynb": {"8", "9", "10", "11", "12"},
    "05_rotation_and_centre.ipynb": {"13", "14", "15", "16"},
}
#: Longest text an output may show (characters).
OUTPUT_LIMIT = 1500


def _cells(name: str) -> list[dict]:
    return json.loads((NOTEBOOKS / name).read_text(encoding="utf-8"))["cells"]


def _source(cell: dict) -> str:
    return "".join(cell["source"])


def _tags(cell: dict) -> list[str]:
    return cell.get("metadata", {}).get("tags", [])


def test_the_lessons_quote_all_sixteen_equations_once() -> None:
    quoted = [n for numbers in LESSONS.values() for n in numbers]
    assert sorted(quoted, key=int) == [str(n) for n in range(1, 17)]


@pytest.mark.parametrize("name", list(LESSONS))
def test_lesson_links_the_notation_table(name: str) -> None:
    text = "".join(_source(c) for c in _cells(name) if c["cell_type"] == "markdown")
    assert "(notation.md)" in text


@pytest.mark.parametrize("name", list(LESSONS))
def test_lesson_shows_its_equations_as_printed(name: str) -> None:
    code = "".join(_source(c) for c in _cells(name) if c["cell_type"] == "code")
    assert set(re.findall(r'show_quote\("(\d+)"\)', code)) == LESSONS[name]


@pytest.mark.parametrize("name", list(LESSONS))
def test_lesson_ends_with_exercises_and_checked_collapsed_solutions(name: str) -> None:
    cells = _cells(name)
    headings = [i for i, c in enumerate(cells) if "\n## Exercises" in "\n" + _source(c)]
    assert len(headings) == 1
    after = cells[headings[0] + 1 :]
    solutions = [c for c in after if c["cell_type"] == "code"]
    assert 2 <= len(solutions) <= 4
    for c in solutions:
        assert "hide-cell" in _tags(c)
        assert "assert " in _source(c)  # the solution checks its answer


@pytest.mark.parametrize("name", list(LESSONS))
def test_lesson_outputs_are_short_and_carry_no_raw_reprs(name: str) -> None:
    for cell in _cells(name):
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            text = "".join(out.get("text", "")) + "".join(data.get("text/latex", ""))
            assert len(text) <= OUTPUT_LIMIT, _source(cell)[:80]
            # a line that is nothing but a Python list, tuple, set or dict repr
            raw = re.search(r"^[\[({].*, .*[\])}]$", "".join(out.get("text", "")), re.M)
            assert not raw, _source(cell)[:80]
            assert out.get("output_type") != "error"


@pytest.mark.parametrize("name", list(LESSONS))
def test_lesson_uses_nbval_tags_not_comments_and_hides_plotting_code(name: str) -> None:
    for cell in _cells(name):
        if cell["cell_type"] != "code":
            continue
        assert "# NBVAL" not in _source(cell)
        if "plt.show()" in _source(cell):
            assert "hide-input" in _tags(cell)
