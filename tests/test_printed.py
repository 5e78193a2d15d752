"""The transcription of the printed equations 1–16 (``derivations.printed``) must not drift.

The digests below were produced from ``derivations.printed`` AFTER the transcription had been
checked symbol by symbol, by eye, against the LaTeX of the paper
(``/work/shared/paper/000_f207845406cde245.txt``): every line of eqs. 5 and 6, the three
matrices of eq. 4, the templated eqs. 7–12 (including the undefined ``x_{ij}`` of eqs. 9–10 and
the ``(y_i − λ_j)²`` of eq. 11), the 9×1 and 9×3 arrays of eq. 13, the six sums of eq. 14, the
normal vector of eq. 15 and the rotation of eq. 16. A changed digest means the transcription
changed: re-check it against the paper before updating the value. The structural tests below
pin the features the verdicts depend on independently of the digests.
"""

from __future__ import annotations

import hashlib
import re

import pytest
import sympy as sp

from derivations import printed as P
from derivations.symbols import PAIRS, Xd, Yd, Zd, a, b, c, lam, x, y, z

#: sha256 (first 16 hex digits) of the canonical form of each printed equation, checked by eye.
DIGESTS = {
    "1": "c774550a52b83d4c",
    "2": "1940c83ca512c437",
    "3": "3ec04ed068f834d5",
    "4": "707fa0d5c3d05572",
    "5": "d2e874a08b29eaa8",
    "6": "26a8ff721e8c869b",
    "7": "5d778a23494dc601",
    "8": "2a6f3c8b3b532891",
    "9": "f14593ae3b9b52e7",
    "10": "032294b2b699786d",
    "11": "4abb401c92f0d5dd",
    "12": "92bd3f817cb04d84",
    "13": "ffa9684433f3b843",
    "14": "e45e6acc8d0b98b9",
    "15": "26cf4981b4d1fdf3",
    "16": "7b86b65b3a03235d",
}


def canonical(o: object) -> object:
    """A hash-seed-independent structural form: srepr of expanded scalar entries."""
    if isinstance(o, sp.Equality):
        return ("Eq", canonical(o.lhs), canonical(o.rhs))
    if isinstance(o, dict):
        return tuple((k, canonical(v)) for k, v in sorted(o.items()))
    if isinstance(o, tuple | list):
        return tuple(canonical(v) for v in o)
    if isinstance(o, sp.MatrixBase):
        return ("Matrix", o.shape, tuple(canonical(v) for v in o))
    if isinstance(o, sp.MatrixExpr):
        return sp.srepr(o)
    return sp.srepr(sp.expand(o))


def digest(number: str) -> str:
    return hashlib.sha256(repr(canonical(P.equation(number))).encode()).hexdigest()[:16]


@pytest.mark.parametrize("number", P.EQUATIONS)
def test_transcription_digest(number: str) -> None:
    assert digest(number) == DIGESTS[number]


def _free_symbols(part: object) -> set[sp.Basic]:
    """Free symbols of a printed equation: an expression, matrix, or a tuple or dict of them."""
    if isinstance(part, sp.Basic | sp.MatrixBase):
        return set(part.free_symbols)
    items = part.values() if isinstance(part, dict) else part
    if isinstance(items, tuple | list) or isinstance(part, dict):
        return set().union(*(_free_symbols(v) for v in items))
    return set()


def _shown(name: str, text: str) -> bool:
    """Whether the LaTeX ``name`` of a symbol occurs in ``text`` as a whole token: not inside
    a command (``a`` in ``\\lambda``, ``R`` in ``\\Rightarrow``; a row break ``\\\\`` may
    precede it) nor a part of a longer name (``z`` in ``z_{1}``)."""
    start = r"(?<![A-Za-z])(?<!(?<!\\)\\)"
    return re.search(start + re.escape(name) + r"(?![A-Za-z0-9{_])", text) is not None


@pytest.mark.parametrize("number", P.EQUATIONS)
def test_latex_shows_every_symbol_of_the_equation(number: str) -> None:
    """The LaTeX of each printed equation names every symbol the transcription contains (a
    dropped term or factor drops its symbols) and has balanced braces."""
    text = P.latex(number)
    symbols = _free_symbols(P.equation(number))
    assert symbols, number
    missing = sorted(str(v) for v in symbols if not _shown(sp.latex(v), text))
    assert not missing, (number, missing)
    depth = 0
    for ch in text:
        depth += {"{": 1, "}": -1}.get(ch, 0)
        assert depth >= 0, text
    assert depth == 0, text


def test_bad_number_is_value_error() -> None:
    with pytest.raises(ValueError, match="number"):
        P.equation("17")
    with pytest.raises(ValueError, match="number"):
        P.latex("0")


def test_counts_and_shapes() -> None:
    assert len(P.equation("5")) == 9 and len(P.equation("6")) == 9 and len(P.equation("7")) == 9
    for n in ("8", "9", "10", "11", "12"):
        assert len(P.equation(n)) == 3
    lhs, A = P.equation("13")
    assert lhs.shape == (9, 1) and A.shape == (9, 3)
    assert set(P.equation("14")) == {"a11", "a12", "a13", "a22", "a23", "a33"}
    assert P.equation("15").shape == (3, 1)
    e16 = P.equation("16")
    assert e16.rotation.shape == (3, 3) and e16.image.shape == (3, 1)


def test_eq12_printed_cross_term() -> None:
    """Eq. 12: λ_i² |v_i|² − 2 λ_i λ_j (x_i x_j + y_i y_j + z²) + λ_j² |v_j|² = |P_i P_j|²."""
    for (i, j), eq in zip(PAIRS, P.equation("12"), strict=True):
        poly = sp.Poly(sp.expand(eq.lhs), lam[i], lam[j])
        assert poly.coeff_monomial(lam[i] * lam[j]) == sp.expand(
            -2 * (x[i] * x[j] + y[i] * y[j] + z**2)
        )
        assert poly.coeff_monomial(lam[i] ** 2) == sp.expand(x[i] ** 2 + y[i] ** 2 + z**2)
        assert poly.coeff_monomial(lam[j] ** 2) == sp.expand(x[j] ** 2 + y[j] ** 2 + z**2)
        assert eq.rhs == Xd[(i, j)] ** 2 + Yd[(i, j)] ** 2 + Zd[(i, j)] ** 2


def test_misprints_survive_transcription() -> None:
    """Eqs. 9–10 print x_{ij} (never defined); eq. 11 prints (y_i − λ_j)² z²."""
    for k, (i, j) in enumerate(PAIRS):
        for n in ("9", "10"):
            free = P.equation(n)[k].free_symbols
            assert P.x_pair[(i, j)] in free
            assert P.x_pair[(i, j)] not in {x[1], x[2], x[3]}
        lhs11 = sp.expand(P.equation("11")[k].lhs)
        # the printed third term expands to y_i² z² − 2 y_i λ_j z² + λ_j² z²
        assert lhs11.coeff(y[i] ** 2 * z**2) == 1
        assert lhs11.coeff(y[i] * lam[j] * z**2) == -2


def test_eq8_denominator_and_eq16_factor() -> None:
    for (i, j), d in zip(PAIRS, P.equation("8"), strict=True):
        for key, sym in (("b", b), ("a", a)):
            assert d[key].lhs == sym
            _, den = sp.fraction(sp.together(d[key].rhs))
            assert sp.expand(den) == sp.expand(Zd[(i, j)] - (lam[i] - lam[j]) * z)
    rot = P.equation("16").rotation
    assert all(sp.fraction(sp.factor(e))[1] == 1 + a**2 + b**2 + c**2 for e in rot)


def test_eq4_printed_factors_are_I_minus_S_and_I_plus_S() -> None:
    """The printed 3×3 blocks of eq. 4 are exactly I − S and I + S with S of eq. 3."""
    e4 = P.equation("4")
    s = P.equation("3").rhs.as_mutable()
    assert e4.left == sp.eye(3) - s and e4.centre_factor == sp.eye(3) - s
    assert e4.image_factor == sp.eye(3) + s


def test_callers_cannot_alter_the_cached_transcription() -> None:
    lhs, _ = P.equation("13")
    lhs[0] = 0
    P.equation("14")["a11"] = 0
    P.equation("8")[0]["b"] = None
    assert digest("13") == DIGESTS["13"]
    assert digest("14") == DIGESTS["14"]
    assert digest("8") == DIGESTS["8"]
