"""The exact zero test behind every "holds" of the derivations (one definition, used everywhere).

The identities proved here are between rational functions, with rational coefficients, of the
paper's symbols (eqs. 1–16: polynomials, and the Cayley rotation with its denominator
1 + a² + b² + c²). For those,
``sympy.cancel`` is a decision procedure: it returns the normal form p/q with p, q coprime and
expanded, which is 0 exactly when the rational function is. So :func:`is_zero` decides both
ways — ``False`` proves the identity does *not* hold, which the erratum verdicts rely on.
"""

from __future__ import annotations

import sympy as sp


def is_zero(m: sp.Expr | sp.MatrixBase) -> bool:
    """True iff ``m`` (an expression or every entry of a matrix) is identically zero.

    A polynomial entry with rational coefficients is expanded (its expanded form is canonical,
    and cheaper to reach than ``cancel``'s); any other rational function with rational
    coefficients is cancelled (the p/q normal form). An entry that is neither is refused with
    ``ValueError`` unless it expands to 0 (radicals, trigonometric functions: no other answer
    here would be a proof).
    """
    entries = m if isinstance(m, sp.MatrixBase) else (m,)
    for e in entries:
        e = sp.sympify(e)
        symbols = e.free_symbols
        if _rational_coefficients(e) and e.is_polynomial(*symbols):
            zero = sp.expand(e) == 0
        elif _rational_coefficients(e) and e.is_rational_function(*symbols):
            zero = sp.cancel(e) == 0
        elif sp.expand(e) == 0:
            zero = True
        else:
            raise ValueError(f"m: not a rational function of its symbols, undecided: {e}")
        if not zero:
            return False
    return True


def _rational_coefficients(e: sp.Expr) -> bool:
    """No constant other than a rational number in ``e`` (no float, radical such as √2, π or
    function value such as sin 1): only then are expand/cancel decision procedures."""
    return not e.atoms(sp.Float, sp.NumberSymbol, sp.Function) and all(
        p.exp.is_Integer for p in e.atoms(sp.Pow)
    )
