"""Shared helpers: an eliminant is the λ1-primitive part of a polynomial (factors free of λ1
removed), compared between routes by exact division."""

from __future__ import annotations

import sympy as sp

from derivations.exact import is_zero


def primitive_in(expr: sp.Expr, var: sp.Symbol) -> tuple[sp.Expr, sp.Poly]:
    """Split ``expr`` into its content with respect to ``var`` and the primitive part.

    The content (gcd of the coefficients of the powers of ``var``, a polynomial in the other
    symbols, or a rational number on an exact instance) is the extraneous factor that
    carries no solution information. The primitive part is returned as a Poly in ``var``
    normalised to a positive leading coefficient in sympy's canonical term order.
    """
    poly = sp.Poly(sp.expand(expr), var)
    if poly.is_zero:
        raise ValueError(f"expr: vanishes identically, no eliminant in {var}")
    content, prim = poly.primitive()
    lc = sp.Poly(prim.LC(), *sorted(prim.free_symbols - {var}, key=str) or [var])
    if lc.LC() < 0:
        content, prim = -content, -prim
    return content, prim


def ratio_if_proportional(p: sp.Poly, q: sp.Poly, var: sp.Symbol) -> sp.Expr | None:
    """k with p = k·q exactly (k free of ``var``), or None if p is not such a multiple of q.

    Proof by exact polynomial arithmetic: p·lc(q) − lc(p)·q must expand to zero.
    """
    p, q = sp.Poly(p.as_expr(), var), sp.Poly(q.as_expr(), var)
    if p.degree() != q.degree():
        return None
    if not is_zero(p.as_expr() * q.LC() - p.LC() * q.as_expr()):
        return None
    return sp.cancel(p.LC() / q.LC())


def monic_rational(poly: sp.Poly) -> list[sp.Rational]:
    """Coefficients (highest degree first) of an exact univariate polynomial made monic."""
    coeffs = poly.all_coeffs()
    lead = coeffs[0]
    return [sp.Rational(c) / lead for c in coeffs]
