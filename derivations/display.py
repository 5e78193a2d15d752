"""Rendering of printed-versus-derived equations for the notebooks.

The notebooks set each printed equation (``printed.latex``) beside its sympy derivation and
print the verdict of the comparison. These helpers build the LaTeX and the verdict text
(``*_latex``, ``verdict_text``: plain strings, testable without a kernel) and display them
(``side_by_side``, ``show``, ``show_labelled``, ``report``). ``show_quote`` sets a printed
equation in the paper's own LaTeX (:mod:`derivations.printed_latex`) with its misprints in red,
the corrected form in green and the Hungarian sentence that introduces it; ``show_system``
splits a wide system into aligned blocks of readable size. Only this module of
``derivations`` imports IPython, so the library itself needs no Jupyter.
"""

from __future__ import annotations

from collections.abc import Iterable

import sympy as sp
from IPython.display import Markdown, Math, display

from derivations import printed_latex
from derivations.verdicts import Verdict

#: Longest corrected form (LaTeX characters) ``report`` prints before cutting it with "…".
CORRECTED_PREVIEW = 160


def as_latex(expr: sp.Basic | str) -> str:
    """LaTeX of a sympy object; a string is taken as LaTeX already (e.g. ``printed.latex``)."""
    return expr if isinstance(expr, str) else sp.latex(expr)


def side_by_side_latex(
    rows: Iterable[tuple[str, str]],
    left: str = "printed (paper)",
    right: str = "derived (sympy)",
) -> str:
    """A two-column LaTeX array: one row per (printed LaTeX, derived LaTeX) pair."""
    body = r" \\[4pt] \hline ".join(f"{p} & {d}" for p, d in rows)
    return (
        rf"\begin{{array}}{{l|l}} \textbf{{{left}}} & \textbf{{{right}}} \\ \hline {body} "
        r"\end{array}"
    )


def side_by_side(
    rows: Iterable[tuple[str, str]],
    left: str = "printed (paper)",
    right: str = "derived (sympy)",
) -> None:
    """Display rows of (printed LaTeX, derived LaTeX) as a two-column table."""
    display(Math(side_by_side_latex(rows, left, right)))


def equation_latex(lhs: str, expr: sp.Basic | str) -> str:
    """``lhs = expr`` in LaTeX; ``lhs`` is LaTeX."""
    return lhs + " = " + as_latex(expr)


def show(lhs: str, expr: sp.Basic | str) -> None:
    """Display ``lhs = expr`` in LaTeX."""
    display(Math(equation_latex(lhs, expr)))


def labelled_latex(label: str, expr: sp.Basic | str) -> str:
    """``expr`` after a text label (set upright, as ``\\text``), without an equals sign."""
    return rf"\text{{{label}}}\quad " + as_latex(expr)


def show_labelled(label: str, expr: sp.Basic | str) -> None:
    """Display ``expr`` after a text label, e.g. ``show_labelled("printed 15:", ...)``."""
    display(Math(labelled_latex(label, expr)))


def verdict_text(v: Verdict) -> str:
    """A verdict as printed lines: equation, verdict, why, how sympy proved it, and (errata)
    the corrected form, cut to ``CORRECTED_PREVIEW`` characters, and the counterexample."""
    lines = [f"eq. {v.equation}: {v.verdict.upper()} — {v.why}", f"  proof: {v.proof}"]
    if v.corrected:
        cut = "…" if len(v.corrected) > CORRECTED_PREVIEW else ""
        lines.append(f"  corrected (LaTeX): {v.corrected[:CORRECTED_PREVIEW]}{cut}")
    if v.counterexample:
        lines.append(f"  counterexample: {v.counterexample}")
    return "\n".join(lines)


def report(v: Verdict) -> None:
    """Print a verdict: equation, verdict, why, and how sympy proved it."""
    print(verdict_text(v))


#: Longest LaTeX (characters) one displayed block of ``show_system`` may have.
BLOCK_CHARS = 1400


def quote_markdown(number: str) -> str:
    """The paper's sentence before equation ``number`` (Hungarian, verbatim) and its English."""
    q = printed_latex.quote(number)
    return f"> *{q.hungarian}*\n>\n> English: {q.english}"


def printed_math(number: str) -> str:
    """Equation ``number`` as printed (the paper's LaTeX), misprinted terms in red, numbered."""
    return rf"{printed_latex.highlighted(number)} \qquad ({number})"


def corrected_math(number: str) -> str:
    """Equation ``number`` in the paper's layout with its misprints corrected (in green)."""
    return rf"{printed_latex.corrected(number)} \qquad ({number}^\ast)"


def show_quote(number: str) -> None:
    """Display eq. ``number`` as printed: the introducing sentence, the paper's LaTeX with the
    misprinted terms in red and, for an erratum, the corrected form (green) below it."""
    q = printed_latex.quote(number)
    display(Markdown(quote_markdown(number)))
    display(Math(printed_math(number)))
    if q.misprints:
        display(Markdown(f"Corrected (eq. {number}*, the corrections in green):"))
        display(Math(corrected_math(number)))


def system_blocks(rows: Iterable[tuple[str, str]], limit: int = BLOCK_CHARS) -> list[str]:
    """Rows (lhs LaTeX, rhs LaTeX) as ``aligned`` blocks of at most ``limit`` characters each
    (a single longer row gets a block of its own)."""
    blocks: list[list[str]] = [[]]
    size = 0
    for lhs, rhs in rows:
        row = f"{lhs} &= {rhs}"
        if blocks[-1] and size + len(row) > limit:
            blocks.append([])
            size = 0
        blocks[-1].append(row)
        size += len(row) + 4
    return [r"\begin{aligned} " + r" \\ ".join(b) + r" \end{aligned}" for b in blocks if b]


def show_system(rows: Iterable[tuple[str, str | sp.Basic]], limit: int = BLOCK_CHARS) -> None:
    """Display ``lhs = rhs`` rows aligned at "=", in blocks of at most ``limit`` characters."""
    pairs = [(lhs, as_latex(rhs)) for lhs, rhs in rows]
    for block in system_blocks(pairs, limit):
        display(Math(block))


def verdict_markdown(v: Verdict) -> str:
    """A verdict as one Markdown line: equation, verdict in bold, why."""
    return f"**eq. {v.equation} — {v.verdict}.** {v.why}"


def show_verdict(v: Verdict) -> None:
    """Display a verdict as Markdown (``verdict_markdown``)."""
    display(Markdown(verdict_markdown(v)))
