"""derivations.display: the LaTeX and verdict text the notebooks show, and no IPython
import in the rest of the library."""

from __future__ import annotations

import subprocess
import sys

import pytest
import sympy as sp
from IPython.display import Math

from derivations import display
from derivations.verdicts import Verdict

x = sp.Symbol("x")


@pytest.fixture
def shown(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """What the helpers pass to IPython's display."""
    out: list[object] = []
    monkeypatch.setattr(display, "display", out.append)
    return out


def test_side_by_side_renders_printed_and_derived_columns(shown: list[object]) -> None:
    rows = [("x^{2} - 1", sp.latex(sp.factor(x**2 - 1))), (r"\alpha", r"\beta")]
    display.side_by_side(rows)
    assert len(shown) == 1 and isinstance(shown[0], Math)
    assert shown[0].data == (
        r"\begin{array}{l|l} \textbf{printed (paper)} & \textbf{derived (sympy)} \\ \hline "
        r"x^{2} - 1 & \left(x - 1\right) \left(x + 1\right) \\[4pt] \hline "
        r"\alpha & \beta \end{array}"
    )


def test_side_by_side_takes_column_titles_and_a_generator() -> None:
    rows = ((str(k), str(k + 1)) for k in range(1))
    assert display.side_by_side_latex(rows, left="a", right="b") == (
        r"\begin{array}{l|l} \textbf{a} & \textbf{b} \\ \hline 0 & 1 \end{array}"
    )


def test_show_sets_lhs_equals_sympy_or_latex_string(shown: list[object]) -> None:
    display.show("D_{12}", sp.Rational(1, 2) * x**2)
    display.show(r"\text{corrected}", r"\lambda_1")  # a string is LaTeX already, not escaped
    assert [m.data for m in shown] == [r"D_{12} = \frac{x^{2}}{2}", r"\text{corrected} = \lambda_1"]


def test_show_labelled_puts_the_label_in_text(shown: list[object]) -> None:
    display.show_labelled("R =", sp.Matrix([[x, 0], [0, 1]]))
    assert shown[0].data == (r"\text{R =}\quad \left[\begin{matrix}x & 0\\0 & 1\end{matrix}\right]")


def test_report_prints_verdict_proof_cut_correction_and_counterexample(
    capsys: pytest.CaptureFixture[str],
) -> None:
    erratum = Verdict(
        "9", "erratum", "p", "c" * 161, "sign of one term", "expand", counterexample={"a": 1}
    )
    display.report(erratum)
    assert capsys.readouterr().out == (
        "eq. 9: ERRATUM — sign of one term\n"
        "  proof: expand\n"
        f"  corrected (LaTeX): {'c' * 160}…\n"
        "  counterexample: {'a': 1}\n"
    )
    display.report(Verdict("1", "holds", "p", None, "derived", "cancel to zero"))
    assert capsys.readouterr().out == "eq. 1: HOLDS — derived\n  proof: cancel to zero\n"


@pytest.mark.slow
def test_the_library_does_not_import_ipython_without_display() -> None:
    code = (
        "import sys, importlib, pkgutil, derivations\n"
        "for m in pkgutil.walk_packages(derivations.__path__, 'derivations.'):\n"
        "    if m.name not in ('derivations.display', 'derivations.__main__'):\n"
        "        importlib.import_module(m.name)\n"
        "print(sorted(k for k in sys.modules if k.split('.')[0] == 'IPython'))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_quote_markdown_gives_the_hungarian_sentence_and_its_translation() -> None:
    text = display.quote_markdown("11")
    assert "További egyszerűsítések után az alábbi egyenletek adódnak:" in text
    assert "English: After further simplifications" in text


def test_printed_math_is_the_paper_latex_with_red_misprints_and_its_number() -> None:
    assert display.printed_math("11").endswith(r"\qquad (11)")
    assert r"{\color{red}{(y_i - \lambda_j)^2}}" in display.printed_math("11")
    assert r"\color" not in display.printed_math("12")
    assert r"{\color{green}{(\lambda_i - \lambda_j)^2}}" in display.corrected_math("11")


def test_show_quote_adds_the_corrected_form_only_for_errata(shown: list[object]) -> None:
    display.show_quote("12")
    assert [type(o).__name__ for o in shown] == ["Markdown", "Math"]
    shown.clear()
    display.show_quote("9")
    assert [type(o).__name__ for o in shown] == ["Markdown", "Math", "Markdown", "Math"]
    assert r"\color{green}" in shown[3].data


def test_system_blocks_split_long_systems_and_keep_every_row() -> None:
    rows = [(f"f_{k}", "x" * 50) for k in range(10)]
    blocks = display.system_blocks(rows, limit=130)
    assert len(blocks) == 5
    assert all(len(b) < 130 + 40 for b in blocks)
    assert sum(b.count("&=") for b in blocks) == 10
    assert blocks[0].startswith(r"\begin{aligned} f_0 &= ")


def test_show_system_displays_sympy_rows_aligned(shown: list[object]) -> None:
    display.show_system([("y", x**2), ("w", r"\alpha")])
    assert [m.data for m in shown] == [r"\begin{aligned} y &= x^{2} \\ w &= \alpha \end{aligned}"]


def test_verdict_markdown_sets_the_verdict_in_bold() -> None:
    v = Verdict("12", "holds", "p", None, "Grunert's system")
    assert display.verdict_markdown(v) == "**eq. 12 — holds.** Grunert's system"
