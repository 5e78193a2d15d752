"""Rendering of printed-versus-derived equations for the notebooks.

The notebooks set each printed equation (``printed.latex``) beside its sympy derivation and
print the verdict of the comparison. These helpers build the LaTeX and the verdict text
(``*_latex``, ``verdict_text``: plain strings, testable without a kernel) and display them
(``side_by_side``, ``show``, ``show_labelled``, ``report``). Only this module of
``derivations`` imports IPython, so the library itself needs no Jupyter.
"""

from __future__ import annotations

from collections.abc import Iterable

import sympy as sp
from IPython.display import Math, display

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
