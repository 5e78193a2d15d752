"""Resultant routes from eq. 12 to a univariate eliminant in λ1.

* :func:`sylvester_eliminant` — two successive Sylvester resultants, first in λ2
  (pairs (1,2), (2,3)), then in λ3 with pair (3,1): the Battha–Závoti route cited after
  eq. 12;
* :func:`dixon_eliminant` — the Dixon resultant eliminating λ2, λ3 at once
  (``sympy.polys.multivariate_resultants.DixonResultant``): the determinant of the Dixon
  matrix, or, where that matrix is singular, the Kapur–Saxena–Yang projection operator
  (``get_KSY_Dixon_resultant``). Paláncz's route cited after eq. 12.

For eq. 12 the Dixon matrix is 5×5 and regular, with determinant −2 g23 g22³ g33³ · E(λ1)
(symbolically, and on every instance tried; where g23 = 0 sympy's matrix shrinks to a regular
4×4). Singular Dixon matrices were found only on degenerate data — two object points
coincident and seen along one ray (e.g. cos γ23 = 1, d23 = 0) — where the system has a curve of
solutions and no eliminant exists: a ValueError then says so (the KSY operator, a projection
operator, is taken only where the solutions are finitely many, and is a ValueError too where
sympy's KSY degenerates to nan).

Both return the product of factors free of λ1 (the *extraneous* part, e.g. g22² g33² for
Sylvester, −2 g23 g22³ g33³ for Dixon in the Gram form) and the eliminant itself. Where a
factor of the KSY operator depends on λ1 but carries no solution (checked by a Gröbner
basis: the system plus that factor is inconsistent), it is extraneous too.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.polys.matrices import DomainMatrix
from sympy.polys.multivariate_resultants import DixonResultant

from derivations.elimination.common import primitive_in


@dataclass(frozen=True)
class Route:
    """One route's raw output, its extraneous factor and the eliminant (a Poly in λ1)."""

    name: str
    raw: sp.Expr
    extraneous: sp.Expr
    eliminant: sp.Poly
    note: str = ""


def sylvester_eliminant(system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...]) -> Route:
    """Res_λ3(Res_λ2(f12, f23), f31): eliminate λ2, then λ3 (eq. 12, pairs of eq. 7)."""
    f12, f23, f31 = system
    l1, l2, l3 = lams
    r1 = sp.resultant(f12, f23, l2)
    raw = sp.expand(sp.resultant(r1, f31, l3))
    content, prim = primitive_in(raw, l1)
    return Route("sylvester", raw, sp.factor(content), prim)


class _PolyDixon(DixonResultant):
    """sympy's Dixon resultant with the Dixon polynomial formed in polynomial arithmetic.

    sympy forms δ = det A / ((x1 − α1)(x2 − α2)) as an expression and ``factor()``s it to
    cancel the denominator: factoring a polynomial in five variables whose coefficients are
    the instance's rationals is what took minutes on 20-digit data (its cost grows with the
    coefficients' size, not with the degree). Here det A is expanded as a Poly and divided
    exactly by the product; the polynomial, hence the Dixon matrix, is the same.
    """

    def get_dixon_polynomial(self) -> sp.Poly:
        if self.m != self.n + 1:
            raise ValueError("Dixon: needs one polynomial more than variables")
        rows = [list(self.polynomials)]
        temp = list(self.variables)
        for idx in range(self.n):
            temp[idx] = self.dummy_variables[idx]
            substitution = dict(zip(self.variables, temp, strict=True))
            rows.append([sp.sympify(f).subs(substitution) for f in self.polynomials])
        symbols = set().union(*(sp.sympify(f).free_symbols for row in rows for f in row))
        gens = [*sorted(symbols, key=str), *self.dummy_variables]
        gens = list(dict.fromkeys(gens))  # (dummy variables once)
        a = [[sp.Poly(f, *gens) for f in row] for row in rows]
        det = (
            a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        )
        product = sp.Poly(
            sp.Mul(*[x - d for x, d in zip(self.variables, self.dummy_variables, strict=True)]),
            *gens,
        )
        quotient, remainder = sp.div(det, product)
        if not remainder.is_zero:
            raise AssertionError("Dixon: det A is not divisible by the product of differences")
        return sp.Poly(quotient.as_expr(), *self.dummy_variables)


def dixon_matrix(system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """The Dixon matrix eliminating λ2, λ3 (zero rows and columns removed)."""
    dixon = _PolyDixon(list(system), [lams[1], lams[2]])
    m = dixon.get_dixon_matrix(dixon.get_dixon_polynomial())
    return dixon.delete_zero_rows_and_columns(m)


def _inconsistent(system: tuple[sp.Expr, ...], factor: sp.Expr, lams) -> bool:
    basis = sp.groebner([*system, factor], *lams[::-1], order="grevlex")
    return basis.exprs == [1]


def dixon_eliminant(
    system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...], ksy: bool = False
) -> Route:
    """Dixon resultant of eq. 12 in λ2, λ3; KSY operator where the Dixon matrix is singular.

    ``ksy=True`` takes the KSY operator (sympy's ``get_KSY_Dixon_resultant``: product of the
    pivots of the echelon form) even where the matrix is regular, where it equals the
    determinant up to sign — a check of that code path on every instance.
    """
    l1 = lams[0]
    m = dixon_matrix(system, lams)
    det = sp.S.Zero
    if m.rows == m.cols and not ksy:
        dm = DomainMatrix.from_Matrix(m)
        det = dm.domain.to_sympy(dm.det())
    note = f"det of the {m.rows}×{m.cols} Dixon matrix"
    if det != 0:
        content, prim = primitive_in(det, l1)
        return Route("dixon", det, sp.factor(content), prim, note)
    # singular Dixon matrix: Kapur–Saxena–Yang projection operator, which is a multiple of
    # the eliminant only where one exists (finitely many solutions)
    if not sp.groebner(list(system), *lams[::-1], order="grevlex").is_zero_dimensional:
        raise ValueError(
            "system: the solutions form a curve (the ideal is not zero-dimensional): no "
            f"eliminant exists, and the KSY operator of the singular Dixon matrix is none ({note})"
        )
    dixon = DixonResultant(list(system), [lams[1], lams[2]])
    operator = sp.factor(sp.cancel(dixon.get_KSY_Dixon_resultant(m)))
    note = f"Dixon matrix {m.rows}×{m.cols}{'' if ksy else ' singular'}: KSY operator"
    if operator == 0 or operator.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        raise ValueError(f"system: degenerate, the KSY operator is {operator} ({note})")
    num, den = sp.fraction(operator)
    if den.has(l1):
        raise RuntimeError("Dixon: KSY operator has a denominator in λ1")
    content, prim = primitive_in(num, l1)
    extraneous = content / den
    # factors in λ1 that carry no solution of the system are extraneous too
    keep = sp.S.One
    for f, mult in sp.factor_list(prim.as_expr())[1]:
        if f.has(l1) and _inconsistent(system, f, lams):
            extraneous *= f**mult
        else:
            keep *= f**mult
    _, prim = primitive_in(keep, l1)
    return Route("dixon", operator, sp.factor(extraneous), prim, note)
