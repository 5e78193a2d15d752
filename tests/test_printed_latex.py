"""derivations.printed_latex: the quotes are the paper's own text, and the misprint marks sit
exactly on the terms and entries the derivation finds wrong."""

from __future__ import annotations

import re

import pytest
import sympy as sp
from helpers import paper as paper_file
from helpers import require

from derivations import printed, printed_latex
from derivations import rotation_parameters as rp
from derivations import scale_factors as sf
from derivations.symbols import PAIRS, lam, x, y, z
from derivations.verdicts import registry


def _normalised(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


@pytest.fixture(scope="module")
def paper() -> str:
    require("paper")
    return _normalised(paper_file().read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def verdicts() -> dict[str, object]:
    return {v.equation: v for v in registry()}


def test_all_sixteen_equations_are_quoted() -> None:
    assert list(printed_latex.QUOTES) == [str(n) for n in range(1, 17)]
    assert all(q.equation == n for n, q in printed_latex.QUOTES.items())


@pytest.mark.parametrize("number", list(printed_latex.QUOTES))
def test_the_quoted_latex_and_sentence_occur_in_the_paper(paper: str, number: str) -> None:
    q = printed_latex.quote(number)
    assert _normalised(q.latex) in paper
    assert _normalised(q.hungarian) in paper
    assert q.english and q.english != q.hungarian


@pytest.mark.slow
def test_marked_equations_are_exactly_the_errata_of_the_registry(verdicts: dict) -> None:
    errata = {n for n, v in verdicts.items() if v.verdict == "erratum"}
    assert set(printed_latex.MISPRINTS) == errata


@pytest.mark.parametrize("number", list(printed_latex.MISPRINTS))
def test_each_mark_is_in_the_quote_and_named_by_the_verdict(verdicts: dict, number: str) -> None:
    q = printed_latex.quote(number)
    for m in q.misprints:
        assert m.term in q.latex
        assert m.named in verdicts[number].why
        assert m.correction != m.term


def _marked(text: str, q: printed_latex.Quote) -> bool:
    return any(m.term in text for m in q.misprints)


def _bmatrices(latex: str) -> list[str]:
    return re.findall(r"\\begin\{bmatrix\}(.*?)\\end\{bmatrix\}", latex, re.S)


def _rows(block: str) -> list[str]:
    return [r.strip() for r in block.split(r"\\")]


def test_eq13_marks_sit_on_the_mismatching_entries() -> None:
    q = printed_latex.quote("13")
    lhs, matrix, unknowns = _bmatrices(q.latex)
    assert _rows(unknowns) == ["a", "b", "c"]
    marked_lhs = [name for name, r in zip(rp.ROWS, _rows(lhs), strict=True) if _marked(r, q)]
    marked_a = [
        f"{name}:{p}"
        for name, r in zip(rp.ROWS, _rows(matrix), strict=True)
        for p, entry in zip("abc", r.split("&"), strict=True)
        if _marked(entry, q)
    ]
    cmp = rp.comparison()
    assert marked_lhs == cmp["13_lhs"] and marked_lhs
    assert marked_a == cmp["13_matrix"] and marked_a


def test_eq14_marks_sit_on_the_mismatching_entries() -> None:
    q = printed_latex.quote("14")
    body = q.latex.removeprefix(r"\begin{aligned}").removesuffix(r"\end{aligned}")
    lines = _rows(body)
    names = [re.match(r"a_\{(\d\d)\}", line).group(1) for line in lines]
    assert names == [e[1:] for e in rp.ENTRIES]
    marked = [f"a{n}" for n, line in zip(names, lines, strict=True) if _marked(line, q)]
    upper = [k for k in rp.ENTRIES if k in rp.comparison()["14"]]  # a21 = a12 etc.
    assert marked == upper and marked


def test_eq15_marks_sit_on_the_mismatching_entries() -> None:
    q = printed_latex.quote("15")
    (vector,) = _bmatrices(q.latex)
    marked = [f"n{k}" for k, r in enumerate(_rows(vector), 1) if _marked(r, q)]
    assert marked == rp.comparison()["15"] and marked


@pytest.mark.parametrize("number", ["9", "10"])
def test_eq9_10_mark_is_the_undefined_x_ij_the_derivation_blames(number: str) -> None:
    (m,) = printed_latex.quote(number).misprints
    assert "x_{ij}" in m.term and "x_i" in m.correction
    for i, j in PAIRS:
        factor = sf.misprint_factor(number, (i, j))
        assert printed.x_pair[(i, j)] in factor.free_symbols
        assert sp.expand(factor.subs(printed.x_pair[(i, j)], x[i])) == 0


def test_eq11_mark_is_the_term_the_derivation_blames() -> None:
    (m,) = printed_latex.quote("11").misprints
    assert m.term == r"(y_i - \lambda_j)^2" and m.correction == r"(\lambda_i - \lambda_j)^2"
    for i, j in PAIRS:
        # printed − derived: the marked term replaces the right one, nothing else differs
        blamed = z**2 * ((y[i] - lam[j]) ** 2 - (lam[i] - lam[j]) ** 2)
        assert sp.expand(sf.misprint_factor("11", (i, j)) - blamed) == 0


def test_highlighted_and_corrected_colour_every_mark_and_keep_the_rest() -> None:
    q = printed_latex.quote("13")
    red = printed_latex.highlighted("13")
    green = printed_latex.corrected("13")
    count = sum(q.latex.count(m.term) for m in q.misprints)
    assert red.count(r"\color{red}") == count == 9
    assert green.count(r"\color{green}") == count
    assert "(-z)" in green and "(-z)" not in q.latex
    # removing the colour markup gives back the quote
    unwrapped = re.sub(r"\{\\color\{red\}\{(.*?)\}\}(?=[ +\\\]])", r"\1", red)
    assert unwrapped == q.latex
    assert printed_latex.highlighted("12") == printed_latex.quote("12").latex


def test_unknown_equation_is_a_value_error_naming_the_argument() -> None:
    with pytest.raises(ValueError, match="number"):
        printed_latex.quote("17")
