"""The derived expressions of the eq. 12 stages: Gram system, eliminant, back-substitution,
Newton step, Jacobian, the fallback factor — each checked exact where it is rewritten."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from derivations import difference_form
from derivations import symbols as s
from derivations.codegen.names import GRAM_INPUTS, I3, LAMBDAS, PRINTABLE, SIDE_INPUTS, T, V
from derivations.elimination import systems as es


@cache
def scale_system() -> tuple[dict[sp.Symbol, sp.Expr], tuple[sp.Expr, ...]]:
    """Eq. 12 as Σ g·λλ − d: the Gram values and the Gram system, in printable symbols.

    Both come from :mod:`derivations.elimination.systems` (the one Gram symbol set), renamed
    by :data:`~derivations.codegen.names.PRINTABLE`: ``values`` maps each g_ij / d_ij to its
    expression in the data (read off the derived eq. 12, expanded), ``system`` is eq. 12 in
    those symbols, g_ii λ_i² − 2 g_ij λ_i λ_j + g_jj λ_j² − d_ij. Refused unless
    ``gram_matches_eq12`` proves that the Gram form reproduces the derived eq. 12.
    """
    if not es.gram_matches_eq12():
        raise RuntimeError("eq. 12: the Gram form does not reproduce the derived system")
    values = {PRINTABLE[k]: sp.expand(v) for k, v in es.gram_values().items()}
    system = tuple(e.xreplace(PRINTABLE) for e in es.gram_system())
    return values, system


@dataclass(frozen=True)
class Elimination:
    """An eliminant quartic and its back-substitution root ↦ (λ1, λ2, λ3), in g, d, root."""

    coefficients: tuple[sp.Expr, ...]  # root⁴ … root⁰
    back_substitution: tuple[sp.Expr, sp.Expr, sp.Expr]
    source: str


#: Which eliminant of :mod:`derivations.elimination` the solver is generated from:
#: ``"grunert"`` — Grunert's quartic in v = λ3/λ1 (:mod:`~derivations.elimination.grunert`);
#: ``"canonical"`` — the canonical eliminant, a quartic in λ1² (``eliminant_coefficients``,
#: ``back_substitution``). Both were generated and measured (numpy solver, PoseLib protocol,
#: 2·10⁵ problems, seed 5): Grunert 0 ground truths missed, eliminant 141 ops after CSE;
#: canonical 15 missed, 865 ops (its coefficients are larger and worse conditioned, and λ3
#: comes from a subresultant of high degree). Hence Grunert.
ELIMINANT = "grunert"


@cache
def _imported_elimination() -> Elimination:
    """The eliminant of :mod:`derivations.elimination.eliminant`, a quartic in t = λ1².

    ``eliminant_coefficients("gram")`` (in g_ij, D_ij) and ``back_substitution("gram")``
    (λ3 from λ1, then λ2 from λ1 and λ3), renamed to this module's symbols; their Gram
    system is checked equal to :func:`scale_system`'s rewrite of eq. 12. λ1 = √t (λ1 > 0).
    """
    from derivations.elimination import eliminant as el

    rename = PRINTABLE
    coeffs = tuple(c.xreplace(rename) for c in el.eliminant_coefficients("gram"))
    back = {k: v.xreplace(rename) for k, v in el.back_substitution("gram").items()}
    l1, l2, l3 = LAMBDAS
    lam1 = sp.sqrt(T)
    lam3 = back[l3].subs(l1, lam1)
    lam2 = back[l2].subs({l1: lam1, l3: lam3})
    return Elimination(coeffs, (lam1, lam2, lam3), "derivations.elimination.eliminant")


@cache
def _grunert_elimination() -> Elimination:
    """Grunert's quartic G(v), v = λ3/λ1, of :func:`derivations.elimination.grunert.grunert`.

    Back-substitution from the same route: u = λ2/λ1 from ``u_of_v``, λ1 from its ``link``
    λ1² k31(v) = D31 (λ1 > 0), λ2 = u λ1, λ3 = v λ1.
    """
    from derivations.elimination import grunert as gr

    rename = PRINTABLE | {gr.v: V}
    route = gr.grunert(es.gram_system(), es.LAMBDAS)
    coeffs = tuple(sp.expand(c.xreplace(rename)) for c in route.quartic.all_coeffs())
    l1 = LAMBDAS[0]
    link = sp.Poly(route.link.xreplace(rename), l1)  # λ1² k31(v) − D31
    if set(link.monoms()) != {(2,), (0,)}:
        raise RuntimeError("Grunert link is not λ1² k − D")
    lam1 = sp.sqrt(-link.coeff_monomial(1) / link.coeff_monomial(l1**2))
    if route.u_of_v is None:
        raise AssertionError("Grunert: no back-substitution u(v) in the symbolic form")
    u_of_v = route.u_of_v.xreplace(rename)
    return Elimination(coeffs, (lam1, u_of_v * lam1, V * lam1), "derivations.elimination.grunert")


def elimination() -> Elimination:
    """The eliminant used by the generator (see :data:`ELIMINANT`)."""
    if ELIMINANT == "canonical":
        return _imported_elimination()
    if ELIMINANT == "grunert":
        return _grunert_elimination()
    raise ValueError(f"ELIMINANT: expected 'grunert' or 'canonical', got {ELIMINANT!r}")


def root_symbol() -> sp.Symbol:
    return T if ELIMINANT == "canonical" else V


def root_name() -> str:
    return "t = lambda1^2" if ELIMINANT == "canonical" else "v = lambda3/lambda1"


def _structured_step(f: sp.Matrix, jac: sp.Matrix, inputs: list[sp.Symbol]) -> sp.Matrix:
    """J⁻¹F = adj(J) F / det J formed on placeholders for the entries of J and F, which are
    substituted afterwards (not expanded): row ij of J has only the two entries ∂F_ij/∂λ_i,
    ∂F_ij/∂λ_j, and CSE then shares them; the expanded polynomial costs about twice the
    operations. The two forms are checked equal at exact rational points of ``inputs``, λ."""
    jp = sp.Matrix(3, 3, lambda r, c: sp.Symbol(f"_J{r}{c}") if jac[r, c] != 0 else 0)
    fp = sp.Matrix([sp.Symbol(f"_F{r}") for r in range(3)])
    step_p = jp.adjugate() * fp / jp.det()
    sub = {jp[r, c]: jac[r, c] for r in range(3) for c in range(3) if jac[r, c] != 0}
    sub.update({fp[r]: f[r] for r in range(3)})
    step = step_p.xreplace(sub)
    expanded = (jac.adjugate() * f) / jac.det()
    for seed in range(2):  # the substitution is exact algebra; confirm it on exact numbers
        point = {v: sp.Rational(3 + 2 * seed + k, 7 + k) for k, v in enumerate((*inputs, *LAMBDAS))}
        if (step.xreplace(point) - expanded.xreplace(point)) != sp.zeros(3, 1):
            raise RuntimeError("structured Newton step differs from adj(J) F / det J")
    return step


@cache
def newton_step() -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """Residual F of eq. 12 (in g, d, λ) and the Newton step J⁻¹F, J = ∂F/∂λ
    (:func:`_structured_step`)."""
    _, system = scale_system()
    f = sp.Matrix(system)
    return tuple(system), tuple(_structured_step(f, f.jacobian(LAMBDAS), GRAM_INPUTS))


@cache
def scale_jacobian() -> sp.Matrix:
    """J = ∂F/∂λ of eq. 12 (sympy ``jacobian`` of :func:`scale_system`), 3 × 3, rows F_ij.

    The solver's start for a second solution near a double root follows the null directions
    of J (``_second_root`` / ``rp3p_second_root``). Row ij has only ∂F_ij/∂λ_i and ∂F_ij/∂λ_j.
    """
    _, system = scale_system()
    return sp.Matrix(system).jacobian(LAMBDAS)


@cache
def side_newton_step() -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """Residual F of eq. 12 in eq. 11's form (:mod:`derivations.difference_form`: accurate
    where two rays are nearly parallel, where the Gram form loses ε/θ²) and the Newton step
    J⁻¹F (:func:`_structured_step`); proved equal to eq. 12 and its Jacobian by
    ``difference_form.proof()``."""
    if not all(difference_form.proof().values()):
        raise RuntimeError("derivations.difference_form: its proof fails")
    f = sp.Matrix(difference_form.residual())
    step = _structured_step(f, difference_form.jacobian(), SIDE_INPUTS)
    return tuple(f), tuple(step)


def fallback_index() -> int:
    """0-based index of the scale factor the back-substitution takes from a *linear* equation.

    That equation's coefficient can vanish at a root (Grunert's singularity), so the solver
    has a fallback for this factor (:func:`fallback_scale`): λ2 for Grunert's v-route, λ3 for
    the canonical λ1² eliminant.
    """
    return 1 if ELIMINANT == "grunert" else 2  # canonical: λ3 from a subresultant


@cache
def fallback_scale() -> tuple[sp.Expr, sp.Expr]:
    """The fallback factor λ_k (k = :func:`fallback_index` + 1) from λ1 by eq. 12.

    λ_k solves eq. 12 for the pair (1, k) — (1, 2) or (3, 1) — a quadratic A λ_k² + B λ_k + C,
    returned in vertex form (−B/(2A), (B² − 4AC)/(4A²)): λ_k = mid ± √rad2.
    """
    _, system = scale_system()
    k = fallback_index() + 1
    eq = system[0] if k == 2 else system[2]
    poly = sp.Poly(eq, s.lam[k])
    if poly.degree() != 2 or poly.free_symbols & {s.lam[j] for j in I3 if j not in (1, k)}:
        raise RuntimeError(f"eq. 12 for the pair with λ{k} is not a quadratic in λ{k} and λ1")
    a2, a1, a0 = poly.all_coeffs()
    return sp.cancel(-a1 / (2 * a2)), sp.cancel((a1**2 - 4 * a2 * a0) / (4 * a2**2))
