"""The λ system of eq. 12 in the three forms the elimination works on.

* **coordinate form** — :func:`derivations.scale_factors.scale_factor_system` exactly as
  derived (x_i, y_i, z, X_ij, Y_ij, Z_ij, λ_i);
* **Gram form** — the same polynomials with their coefficients named: eq. 12 reads
  g_ii λ_i² − 2 g_ij λ_i λ_j + g_jj λ_j² − D_ij, where g_ij = v_i·v_j (image vectors
  v_i = (x_i, y_i, −z) of eq. 1) and D_ij = X_ij² + Y_ij² + Z_ij². :func:`gram_values` reads
  g and D off the derived polynomials and :func:`gram_matches_eq12` proves the identity;
* **cosine form** — Grunert's law of cosines s_i² + s_j² − 2 s_i s_j cos γ_ij − d_ij²
  (:func:`derivations.scale_factors.cosine_form`), linked to the Gram form by the
  substitution s_i = λ_i √g_ii, cos γ_ij = g_ij / √(g_ii g_jj), d_ij² = D_ij
  (:func:`cosine_to_gram`, proved by :func:`cosine_matches_gram`).

Internally the cosine form is handled with q_ij = d_ij² (the system only contains d_ij²);
:data:`Q` maps back.

The Gram symbols here are the project's one set for eq. 12: the generator
(:mod:`derivations.codegen.names`) prints them under plain names (g11 … d31).
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache

import sympy as sp

from derivations import scale_factors
from derivations.exact import is_zero
from derivations.symbols import PAIRS, Xd, Yd, Zd, image_vector, lam, x, y, z

Pair = tuple[int, int]
LAMBDAS = (lam[1], lam[2], lam[3])

#: Gram entries g_ij = v_i · v_j of the image vectors (eq. 1), g_ji = g_ij.
_NAMES = {frozenset(p): f"{p[0]}{p[1]}" for p in PAIRS} | {
    frozenset((i,)): f"{i}{i}" for i in (1, 2, 3)
}
_G = {
    (i, j): sp.Symbol(f"g_{{{_NAMES[frozenset((i, j))]}}}", positive=(i == j), real=True)
    for i in (1, 2, 3)
    for j in (1, 2, 3)
}
GRAM = {k: _G[k] for k in ((1, 1), (2, 2), (3, 3), (1, 2), (2, 3), (3, 1))}
#: Squared object distances D_ij = X_ij² + Y_ij² + Z_ij² (right-hand sides of eq. 12).
D = {p: sp.Symbol(f"D_{{{p[0]}{p[1]}}}", positive=True) for p in PAIRS}

#: Cosine-form symbols, shared with :mod:`derivations.scale_factors`.
S = dict(scale_factors.s_dist)
COS = dict(scale_factors.cos_gamma)
DIST = dict(scale_factors.d_dist)
#: q_ij = d_ij² (the cosine system only contains the squares).
Q = {p: sp.Symbol(f"q_{{{p[0]}{p[1]}}}", positive=True) for p in PAIRS}


def gram(i: int, j: int) -> sp.Symbol:
    """g_ij (symmetric)."""
    return _G[(i, j)]


@cache
def gram_system() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Eq. 12 in Gram form: g_ii λ_i² − 2 g_ij λ_i λ_j + g_jj λ_j² − D_ij, pairs of eq. 7."""
    return tuple(
        gram(i, i) * lam[i] ** 2
        - 2 * gram(i, j) * lam[i] * lam[j]
        + gram(j, j) * lam[j] ** 2
        - D[(i, j)]
        for i, j in PAIRS
    )


@cache
def gram_values() -> dict[sp.Symbol, sp.Expr]:
    """g_ij and D_ij as read off the derived eq. 12 (coefficients of its λ monomials)."""
    out: dict[sp.Symbol, sp.Expr] = {}
    for (i, j), f in zip(PAIRS, scale_factors.scale_factor_system(), strict=True):
        p = sp.Poly(f, lam[i], lam[j])
        out[gram(i, i)] = sp.factor(p.coeff_monomial(lam[i] ** 2))
        out[gram(i, j)] = sp.factor(-p.coeff_monomial(lam[i] * lam[j]) / 2)
        out[D[(i, j)]] = sp.factor(-p.coeff_monomial(1))
    return out


@cache
def gram_matches_eq12() -> bool:
    """The Gram form under :func:`gram_values` expands to the derived eq. 12, term by term.

    Also checks that the g_ii read from two different pairs agree (so the naming is
    consistent) and that g and D are the dot products they are named after.
    """
    vals = gram_values()
    same = all(
        is_zero(g.subs(vals) - e)
        for g, e in zip(gram_system(), scale_factors.scale_factor_system(), strict=True)
    )
    # g_ii occurs in two pairs: the value kept must fit both (checked by `same`); the values
    # themselves must be v_i · v_j and |P_i − P_j|²:
    v = {i: image_vector(i) for i in (1, 2, 3)}
    dots = all(is_zero(vals[gram(i, j)] - v[i].dot(v[j])) for (i, j) in GRAM)
    dist = all(is_zero(vals[D[p]] - (Xd[p] ** 2 + Yd[p] ** 2 + Zd[p] ** 2)) for p in PAIRS)
    return same and dots and dist


@cache
def cosine_system() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Grunert's cosine form with d_ij² written q_ij (from ``scale_factors.cosine_form``)."""
    form = scale_factors.cosine_form()
    return tuple(sp.expand(f.subs({DIST[p] ** 2: Q[p] for p in PAIRS})) for f in form.system)


def cosine_to_gram(roots: dict[int, sp.Expr] | None = None) -> dict[sp.Symbol, sp.Expr]:
    """s_i → λ_i r_i, cos γ_ij → g_ij/(r_i r_j), q_ij → D_ij (unit rays of eq. 12), where
    r_i = √g_ii unless ``roots`` gives other symbols for them."""
    r = roots or {i: sp.sqrt(gram(i, i)) for i in (1, 2, 3)}
    sub: dict[sp.Symbol, sp.Expr] = {S[i]: lam[i] * r[i] for i in (1, 2, 3)}
    for i, j in PAIRS:
        sub[COS[(i, j)]] = gram(i, j) / (r[i] * r[j])
        sub[Q[(i, j)]] = D[(i, j)]
    return sub


@cache
def cosine_matches_gram() -> bool:
    """Proof that :func:`cosine_to_gram` turns the cosine form into the Gram form exactly."""
    sub = cosine_to_gram()
    return all(
        is_zero(c.subs(sub) - g) for c, g in zip(cosine_system(), gram_system(), strict=True)
    )


# --- exact instances -------------------------------------------------------------------------


def instance_values(
    image: tuple[tuple[Fraction, Fraction], ...],
    objects: tuple[tuple[Fraction, Fraction, Fraction], ...],
    camera_constant: Fraction,
) -> dict[sp.Symbol, sp.Rational]:
    """Exact values of x_i, y_i, z and X_ij, Y_ij, Z_ij (eq. 7) for one instance."""
    r = sp.Rational
    sub: dict[sp.Symbol, sp.Rational] = {z: r(camera_constant)}
    for i in (1, 2, 3):
        sub[x[i]], sub[y[i]] = (r(v) for v in image[i - 1])
    for i, j in PAIRS:
        sub[Xd[(i, j)]] = r(objects[i - 1][0]) - r(objects[j - 1][0])
        sub[Yd[(i, j)]] = r(objects[i - 1][1]) - r(objects[j - 1][1])
        sub[Zd[(i, j)]] = r(objects[i - 1][2]) - r(objects[j - 1][2])
    return sub


def instance_system(values: dict[sp.Symbol, sp.Rational]) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """The derived eq. 12 (coordinate form) with exact numbers substituted."""
    return tuple(sp.expand(f.xreplace(values)) for f in scale_factors.scale_factor_system())


def instance_gram(values: dict[sp.Symbol, sp.Rational]) -> dict[sp.Symbol, sp.Rational]:
    """g_ij and D_ij of one instance (from :func:`gram_values`)."""
    return {k: v.xreplace(values) for k, v in gram_values().items()}
