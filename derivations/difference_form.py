"""Eq. 12 evaluated in the form of (corrected) eq. 11: accurate for close rays.

Eq. 11 (corrected) states, per pair (i, j) of eq. 7, that the camera-frame side equals the
object side in length:

    |u_ij|² = X_ij² + Y_ij² + Z_ij²,   u_ij = λ_i v_i − λ_j v_j,   v_i = (x_i, y_i, −z).

Eq. 12 is its expansion, g_ii λ_i² − 2 g_ij λ_i λ_j + g_jj λ_j² = D_ij with g_ij = v_i · v_j.
Both are the same polynomial, but not the same computation in floating point: for two nearly
parallel rays (two object points close together, or a narrow field of view) the Gram form
subtracts terms of size λ²|v|² to leave |u_ij|² ≈ λ²|v|²θ² (θ the angle between the rays),
so its rounding error is ε/θ² relative to the residual — at θ = 10⁻⁵ already 10⁻⁶, which
stalls Newton's method and rejects true solutions. Here u_ij is formed component by component
as

    u_ij = λ_i Δv_ij + (λ_i − λ_j) v_j,   Δv_ij = v_i − v_j = (x_i − x_j, y_i − y_j, 0),

from the image differences Δx_ij = x_i − x_j, Δy_ij = y_i − y_j (computed once from the input)
and λ_i − λ_j: every term is small where u_ij is small, and the residual is accurate relative
to |u_ij|².

:func:`residual` is that form of eq. 12, :func:`jacobian` its λ-Jacobian (by sympy); both are
proved equal to the derived eq. 12 (:func:`proof`) once Δx_ij, Δy_ij and D_ij are replaced by
what they stand for.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations import symbols as s
from derivations.exact import is_zero
from derivations.scale_factors import scale_factor_system

Pair = tuple[int, int]

#: Image differences Δx_ij = x_i − x_j, Δy_ij = y_i − y_j (pairs of eq. 7).
dx = {p: sp.Symbol(rf"\Delta x_{{{p[0]}{p[1]}}}", real=True) for p in s.PAIRS}
dy = {p: sp.Symbol(rf"\Delta y_{{{p[0]}{p[1]}}}", real=True) for p in s.PAIRS}
#: Squared object distances D_ij = X_ij² + Y_ij² + Z_ij² (right-hand sides of eq. 12).
D = {p: sp.Symbol(f"D_{{{p[0]}{p[1]}}}", positive=True) for p in s.PAIRS}
LAMBDAS = tuple(s.lam[i] for i in s.INDICES)


def side(pair: Pair) -> sp.Matrix:
    """u_ij = λ_i v_i − λ_j v_j written as λ_i Δv_ij + (λ_i − λ_j) v_j (unexpanded)."""
    i, j = pair
    li, lj = s.lam[i], s.lam[j]
    dl = sp.Add(li, -lj, evaluate=False)
    return sp.Matrix(
        [li * dx[pair] + dl * s.x[j], li * dy[pair] + dl * s.y[j], sp.Mul(-1, dl, s.z)]
    )


@cache
def residual() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """F_ij = |u_ij|² − D_ij for the pairs (1,2), (2,3), (3,1): eq. 12 in eq. 11's form."""
    out = []
    for p in s.PAIRS:
        u = side(p)
        out.append(u[0] ** 2 + u[1] ** 2 + u[2] ** 2 - D[p])
    return tuple(out)


@cache
def jacobian() -> sp.Matrix:
    """∂F/∂λ (3×3), rows the pairs of eq. 7: ∂F_ij/∂λ_i = 2 u_ij·v_i, ∂F_ij/∂λ_j = −2 u_ij·v_j.

    Differentiated by sympy, then written with the same unexpanded u_ij (checked equal)."""
    f = sp.Matrix(residual())
    jac = f.jacobian(LAMBDAS)
    compact = sp.zeros(3, 3)
    for r, (i, j) in enumerate(s.PAIRS):
        u = side((i, j))
        compact[r, i - 1] = 2 * u.dot(s.image_vector(i))
        compact[r, j - 1] = -2 * u.dot(s.image_vector(j))
    if not is_zero(_on_data(jac - compact)):
        raise RuntimeError("difference form: the compact Jacobian differs from sympy's")
    return compact


def meaning() -> dict[sp.Symbol, sp.Expr]:
    """What Δx_ij, Δy_ij and D_ij stand for, in the symbols of eq. 12."""
    out: dict[sp.Symbol, sp.Expr] = {}
    for p in s.PAIRS:
        i, j = p
        out[dx[p]] = s.x[i] - s.x[j]
        out[dy[p]] = s.y[i] - s.y[j]
        out[D[p]] = s.Xd[p] ** 2 + s.Yd[p] ** 2 + s.Zd[p] ** 2
    return out


def _on_data(e: sp.Expr | sp.MatrixBase) -> sp.Expr | sp.MatrixBase:
    return e.xreplace(meaning())


@cache
def proof() -> dict[str, bool]:
    """Exact checks: the residual is eq. 12 as derived (per pair, sign included), and its
    Jacobian is the Jacobian of eq. 12 as derived."""
    derived = sp.Matrix(scale_factor_system())
    mine = sp.Matrix(residual())
    return {
        "residual = eq. 12": is_zero(_on_data(mine) - derived),
        "Jacobian = ∂(eq. 12)/∂λ": is_zero(_on_data(jacobian()) - derived.jacobian(LAMBDAS)),
    }
