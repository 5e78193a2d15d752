"""Grunert's classical route (1841), as reviewed by Haralick et al. (1994).

With λ2 = u·λ1 and λ3 = v·λ1 each equation of eq. 12 becomes λ1²·k_ij(u, v) = D_ij
(k_ij the quadratic form of the pair with λ1 factored out). Eliminating λ1² pairwise gives two
conics in (u, v)

    C1 = D31·k12(u) − D12·k31(v),      C2 = D23·k12(u) − D12·k23(u, v),

and Res_u(C1, C2), stripped of its factors free of v, is Grunert's quartic G(v). The link to λ1
is λ1²·k31(v) = D31; eliminating v from G and that relation (Res_v) gives a polynomial in λ1 of
degree 8 — which :mod:`derivations.elimination.eliminant` proves to be the same eliminant as
the other three routes.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivations.elimination.common import primitive_in

#: Grunert's ratios u = λ2/λ1, v = λ3/λ1 (Haralick's notation).
u, v = sp.symbols("u v")


@dataclass(frozen=True)
class GrunertRoute:
    """Grunert's quartic G(v), the link relation and the eliminant it gives in λ1."""

    quartic: sp.Poly  # G(v), primitive
    quartic_extraneous: sp.Expr
    link: sp.Expr  # λ1²·k31(v) − D31
    u_of_v: sp.Expr | None  # u from C1 − C2 (linear in u), Haralick's back-substitution
    eliminant: sp.Poly  # primitive in λ1
    extraneous: sp.Expr


def _ratio_forms(system, lams):
    l1, l2, l3 = lams
    out = []
    for f in system:
        g = sp.Poly(sp.expand(f.subs({l2: u * l1, l3: v * l1}, simultaneous=True)), l1)
        if set(g.monoms()) - {(2,), (0,)}:
            raise ValueError("system: not of the form λ1²·k(u, v) − D (eq. 12)")
        out.append((sp.expand(g.coeff_monomial(l1**2)), -g.coeff_monomial(1)))
    return out


def grunert(system: tuple[sp.Expr, ...], lams: tuple[sp.Symbol, ...]) -> GrunertRoute:
    """Grunert's quartic in v = λ3/λ1 for eq. 12 and the eliminant in λ1 it implies."""
    l1 = lams[0]
    (k12, d12), (k23, d23), (k31, d31) = _ratio_forms(system, lams)
    c1 = sp.expand(d31 * k12 - d12 * k31)
    c2 = sp.expand(d23 * k12 - d12 * k23)
    q_extra, quartic = primitive_in(sp.resultant(c1, c2, u), v)
    # the combination of C1 and C2 that cancels u² is linear in u: Haralick's u(v)
    a1 = sp.Poly(c1, u).coeff_monomial(u**2)
    a2 = sp.Poly(c2, u).coeff_monomial(u**2)
    lin = sp.Poly(sp.expand(a2 * c1 - a1 * c2), u)
    # (on special instances, e.g. rays at right angles, the combination loses u as well:
    # the eliminant stands, only this back-substitution is not available there)
    u_of_v = (
        sp.cancel(-lin.coeff_monomial(1) / lin.coeff_monomial(u)) if lin.degree() == 1 else None
    )
    link = sp.expand(l1**2 * k31 - d31)
    extra, elim = primitive_in(sp.resultant(quartic.as_expr(), link, v), l1)
    return GrunertRoute(quartic, sp.factor(q_extra), link, u_of_v, elim, sp.factor(extra))
