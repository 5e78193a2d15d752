"""The scale-factor system (eqs. 8–12) derived from the difference equations of eq. 6.

Chain, per pair (i, j) of eq. 7, starting from :func:`collinearity.difference_equations`
(which itself starts at eq. 1):

* eq. 8  — solve the first difference equation (f14, f47, f71) for b and the second
  (f25, f58, f82) for a. Both are linear with the common coefficient
  D_ij = Z_ij − (λ_i − λ_j) z, so eq. 8 needs D_ij ≠ 0;
* eq. 9  — the third difference equation (f36, f69, f93) rearranged as
  a·A_ij − b·B_ij = Z_ij + (λ_i − λ_j) z;
* eq. 10 — eq. 8 substituted into eq. 9 and multiplied by D_ij (denominator cleared);
* eq. 11 — eq. 10 expanded: every term in c cancels;
* eq. 12 — the same polynomial read as a homogeneous quadratic in λ_i, λ_j.

Public: :func:`scale_factor_system` (derived eq. 12 for the pairs (1,2), (2,3), (3,1) as
``lhs − rhs``), the per-step functions, the geometry of eq. 12 (:func:`cosine_form`,
Grunert's law-of-cosines system) and :func:`verdicts` for eqs. 8–12.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import NamedTuple

import sympy as sp

from derivations import collinearity, printed
from derivations.configurations import Configuration, rational_configuration
from derivations.exact import is_zero
from derivations.symbols import PAIRS, Xd, Yd, Zd, a, b, c, lam, x, y, z
from derivations.verdicts import Verdict, holds_if_proved

Pair = tuple[int, int]


@cache
def denominator(pair: Pair) -> sp.Expr:
    """D_ij, the coefficient of b in the first row of eq. 6 and of −a in the second (eq. 8).

    Read off the derived difference equations (it is Z_ij − (λ_i − λ_j) z); eq. 8 divides
    by it, so eq. 8 holds only where D_ij ≠ 0.
    """
    fx, fy, _ = collinearity.difference_equations()[pair]
    d = sp.expand(fx).coeff(b)
    if not is_zero(sp.expand(fy).coeff(a) + d):
        raise RuntimeError("eq. 8: b in row 1 and a in row 2 have different coefficients")
    return d


def _solve_linear(expr: sp.Expr, unknown: sp.Symbol) -> sp.Expr:
    """The unique root of ``expr`` = 0, which must be linear in ``unknown``."""
    roots = sp.solve(expr, unknown, dict=False)
    if len(roots) != 1:
        raise RuntimeError(f"expected one root for {unknown}, got {roots}")
    return roots[0]


@cache
def eq8(pair: Pair) -> dict[str, sp.Expr]:
    """Eq. 8 derived: ``{"b": …, "a": …}`` solved from the first and second rows of eq. 6.

    Valid where D_ij = Z_ij − (λ_i − λ_j) z ≠ 0 (the coefficient of both unknowns).
    """
    fx, fy, _ = collinearity.difference_equations()[pair]
    denominator(pair)  # checks that both rows share the coefficient D_ij
    return {"b": _solve_linear(fx, b), "a": _solve_linear(fy, a)}


class Eq9(NamedTuple):
    """Eq. 9 derived: ``a·A − b·B = rhs`` from the third difference equation."""

    A: sp.Expr
    B: sp.Expr
    rhs: sp.Expr

    def residual(self) -> sp.Expr:
        return a * self.A - b * self.B - self.rhs


@cache
def eq9(pair: Pair) -> Eq9:
    """Eq. 9 derived: the third difference equation split into its a-, b- and free parts."""
    fz = sp.expand(collinearity.difference_equations()[pair][2])
    poly = sp.Poly(fz, a, b)
    if poly.total_degree() != 1:
        raise RuntimeError("eq. 9: third difference equation is not linear in (a, b)")
    A = poly.coeff_monomial(a)
    B = -poly.coeff_monomial(b)
    rhs = -poly.coeff_monomial(1)
    if not is_zero(a * A - b * B - rhs - fz):
        raise RuntimeError("eq. 9: the split does not reproduce the difference equation")
    return Eq9(A, B, rhs)


@cache
def eq10(pair: Pair) -> sp.Expr:
    """Eq. 10 derived as a residual: D_ij · (eq. 9 with a, b from eq. 8).

    Written, like the paper, as A·(a D) − B·(b D) − rhs·D with a·D and b·D the (polynomial)
    numerators of eq. 8 — products left unexpanded, so c is still present (eq. 11 expands).
    """
    sol, nine, d = eq8(pair), eq9(pair), denominator(pair)
    numerators = {}
    for key, value in sol.items():
        num, den = sp.fraction(sp.cancel(value * d))
        if den != 1:
            raise RuntimeError(f"eq. 10: {key}·D_ij is not a polynomial")
        numerators[key] = sp.factor_terms(num)
    out = nine.A * numerators["a"] - nine.B * numerators["b"] - nine.rhs * d
    # the same thing as substituting eq. 8 into eq. 9 and multiplying by D_ij
    direct = nine.residual().subs({a: sol["a"], b: sol["b"]}, simultaneous=True) * d
    if not is_zero(direct - out):
        raise RuntimeError("eq. 10: clearing the denominator changed the equation")
    return out


@cache
def eq11(pair: Pair) -> sp.Expr:
    """Eq. 11 derived: eq. 10 expanded — c cancels (checked)."""
    if c not in eq10(pair).free_symbols:
        raise RuntimeError("eq. 10 should still contain c before simplification")
    out = sp.expand(eq10(pair))
    if c in out.free_symbols:
        raise RuntimeError("eq. 11: c did not cancel")
    return out


@cache
def scale_factor_system() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Eq. 12 derived: for pairs (1,2), (2,3), (3,1), ``lhs − rhs`` as polynomials.

    Each entry is quadratic and homogeneous in (λ_i, λ_j) minus X_ij² + Y_ij² + Z_ij², in the
    symbols x_i, y_i, z, λ_i and X_ij, Y_ij, Z_ij of :mod:`derivations.symbols`. Sign: the
    λ-quadratic form is positive (λ_i² (x_i² + y_i² + z²) + …).
    """
    out = []
    for pair in PAIRS:
        poly = sp.Poly(eq11(pair), lam[pair[0]], lam[pair[1]])
        # eq. 12: homogeneous quadratic in the λs, right-hand side free of them
        degrees = {sum(m) for m in poly.monoms()}
        if degrees != {0, 2}:
            raise RuntimeError(f"eq. 12: unexpected λ-degrees {degrees} for pair {pair}")
        out.append(poly.as_expr())
    return tuple(out)


# --- Geometry: eq. 12 is Grunert's law-of-cosines system -----------------------------------

#: Distances s_i = |P_i − O| from the projection centre O to object point P_i.
s_dist = {i: sp.Symbol(f"s_{i}", positive=True) for i in (1, 2, 3)}
#: cos γ_ij, γ_ij the angle at O between the rays to P_i and P_j.
cos_gamma = {p: sp.Symbol(rf"\cos\gamma_{{{p[0]}{p[1]}}}", real=True) for p in PAIRS}
#: d_ij = |P_i − P_j|.
d_dist = {p: sp.Symbol(f"d_{{{p[0]}{p[1]}}}", positive=True) for p in PAIRS}


def ray_length(i: int) -> sp.Expr:
    """|v_i| = sqrt(x_i² + y_i² + z²), the length of the image vector of eq. 1."""
    v = collinearity.image_vector(i)
    return sp.sqrt(sp.expand((v.T * v)[0]))


def ray_cosine(pair: Pair) -> sp.Expr:
    """cos γ_ij = v_i · v_j / (|v_i| |v_j|) (image vectors of eq. 1)."""
    i, j = pair
    vi, vj = collinearity.image_vector(i), collinearity.image_vector(j)
    return sp.expand((vi.T * vj)[0]) / (ray_length(i) * ray_length(j))


class CosineForm(NamedTuple):
    """Grunert's system s_i² + s_j² − 2 s_i s_j cos γ_ij − d_ij² and its link to eq. 12."""

    system: tuple[sp.Expr, sp.Expr, sp.Expr]
    substitution: dict[sp.Symbol, sp.Expr]
    s: dict[int, sp.Symbol]
    cos: dict[Pair, sp.Symbol]
    d: dict[Pair, sp.Symbol]


@cache
def cosine_form() -> CosineForm:
    """The law of cosines for the triangles (O, P_i, P_j), pairs (1,2), (2,3), (3,1).

    ``substitution`` maps s_i → λ_i |v_i| (valid as a distance for λ_i > 0; in general
    s_i = |λ_i| |v_i|), cos γ_ij → :func:`ray_cosine`, d_ij → sqrt(X_ij² + Y_ij² + Z_ij²);
    after it, the system equals :func:`scale_factor_system` term by term
    (:func:`cosine_form_matches_eq12`).
    """
    system = tuple(
        s_dist[i] ** 2
        + s_dist[j] ** 2
        - 2 * s_dist[i] * s_dist[j] * cos_gamma[(i, j)]
        - d_dist[(i, j)] ** 2
        for i, j in PAIRS
    )
    sub: dict[sp.Symbol, sp.Expr] = {s_dist[i]: lam[i] * ray_length(i) for i in (1, 2, 3)}
    for p in PAIRS:
        sub[cos_gamma[p]] = ray_cosine(p)
        sub[d_dist[p]] = sp.sqrt(Xd[p] ** 2 + Yd[p] ** 2 + Zd[p] ** 2)
    return CosineForm(system, sub, dict(s_dist), dict(cos_gamma), dict(d_dist))


@cache
def cosine_form_matches_eq12() -> bool:
    """True iff the cosine form under its substitution expands to the derived eq. 12."""
    form = cosine_form()
    return all(
        is_zero(g.subs(form.substitution) - e)
        for g, e in zip(form.system, scale_factor_system(), strict=True)
    )


@cache
def model_geometry_identities() -> tuple[sp.Expr, ...]:
    """On the model (eq. 1) the symbols of the cosine form are the triangle's true elements.

    Returns residuals that simplify to 0 (a test checks them): for every point
    |P_i − O|² − λ_i² |v_i|², and for every pair (P_i − O)·(P_j − O) − λ_i λ_j v_i·v_j and
    |P_i − P_j|² − (eq. 12's λ-quadratic form); P_i − O = λ_i R v_i with R of eqs. 2–3.
    """
    rot = collinearity.rotation_matrix()
    ray = {i: lam[i] * rot * collinearity.image_vector(i) for i in (1, 2, 3)}
    out = []
    for i in (1, 2, 3):
        v = collinearity.image_vector(i)
        out.append((ray[i].T * ray[i])[0] - lam[i] ** 2 * (v.T * v)[0])
    for i, j in PAIRS:
        vi, vj = collinearity.image_vector(i), collinearity.image_vector(j)
        out.append((ray[i].T * ray[j])[0] - lam[i] * lam[j] * (vi.T * vj)[0])
        diff = ray[i] - ray[j]
        dist2 = Xd[(i, j)] ** 2 + Yd[(i, j)] ** 2 + Zd[(i, j)] ** 2
        quad = scale_factor_system()[PAIRS.index((i, j))] + dist2
        out.append((diff.T * diff)[0] - quad)
    return tuple(sp.cancel(e) for e in out)  # exact normal form of a rational function


# --- When eq. 8 breaks down: D_ij = 0 -------------------------------------------------------


@cache
def denominator_on_model(pair: Pair) -> sp.Expr:
    """D_ij − e₃·(I + R)(λ_i v_i − λ_j v_j) on the model (eq. 1); cancels to 0.

    So D_ij is the third entry of (I + R) u_ij, u_ij = λ_i v_i − λ_j v_j. For a vertical
    photograph (R = I) it is −2 (λ_i − λ_j) z: it vanishes when two points have equal scale
    factors (equal depth), and eq. 8 then reads 0/0.
    """
    i, j = pair
    rot = collinearity.rotation_matrix()
    u = lam[i] * collinearity.image_vector(i) - lam[j] * collinearity.image_vector(j)
    model_zij = (rot * u)[2]  # Z_i − Z_j from eq. 1 (the centre cancels)
    d = denominator(pair).subs(Zd[pair], model_zij)
    return sp.cancel(d - ((sp.eye(3) + rot) * u)[2])


def degenerate_configuration() -> Configuration:
    """An exact instance of eq. 1 with D_12 = 0: vertical photo (a = b = c = 0), λ_1 = λ_2."""
    q = sp.Rational
    return Configuration(
        cayley=(q(0), q(0), q(0)),
        centre=(q(0), q(0), q(50)),
        scales=(q(5), q(5), q(4)),
        image=((q(-3), q(2)), (q(4), q(3)), (q(1), q(-4))),
        camera_constant=q(10),
    )


@cache
def degenerate_case() -> dict[str, object]:
    """On :func:`degenerate_configuration`: D_12, the numerators of eq. 8, and eq. 12's values.

    D_12 = 0 and both numerators of eq. 8 vanish (0/0: the pair (1, 2) does not determine
    a, b), while the derived eq. 12 still holds for every pair.
    """
    sub = degenerate_configuration().substitution()
    pair = (1, 2)
    d = denominator(pair)
    return {
        "D_12": denominator(pair).subs(sub),
        "b_numerator": sp.cancel(eq8(pair)["b"] * d).subs(sub),
        "a_numerator": sp.cancel(eq8(pair)["a"] * d).subs(sub),
        "eq12": tuple(e.subs(sub) for e in scale_factor_system()),
    }


# --- Verdicts for eqs. 8–12 -------------------------------------------------------------

_JOIN = r" ;\quad "


def _k(pair: Pair) -> int:
    return PAIRS.index(pair)


def printed_residual(number: str, pair: Pair) -> sp.Expr:
    """lhs − rhs of the printed eq. ``number`` (9, 10, 11 or 12) for ``pair``."""
    e = printed.equation(number)[_k(pair)]
    return e.lhs - e.rhs


def corrected_eq9(pair: Pair) -> sp.Eq:
    """Printed eq. 9 with the undefined x_{ij} replaced by x_i (the only reading that holds)."""
    return printed.equation("9")[_k(pair)].subs(printed.x_pair[pair], x[pair[0]])


def corrected_eq10(pair: Pair) -> sp.Eq:
    """Printed eq. 10 with the undefined x_{ij} replaced by x_i."""
    return printed.equation("10")[_k(pair)].subs(printed.x_pair[pair], x[pair[0]])


def corrected_eq11(pair: Pair) -> sp.Eq:
    """Printed eq. 11 with (y_i − λ_j) replaced by (λ_i − λ_j)."""
    i, j = pair
    e = printed.equation("11")[_k(pair)]
    out = e.subs(y[i] - lam[j], lam[i] - lam[j])
    if out == e:
        raise RuntimeError("eq. 11: the printed factor (y_i − λ_j) was not found")
    return out


def _residual(e: sp.Eq) -> sp.Expr:
    return e.lhs - e.rhs


@cache
def misprint_factor(number: str, pair: Pair) -> sp.Expr:
    """Factored (printed − derived) residual of eq. 9, 10 or 11 for ``pair``.

    Eq. 9: −b λ_i (x_{ij} − x_i); eq. 10: λ_i (x_{ij} − x_i) times the numerator of b in
    eq. 8; eq. 11: z² (y_i − λ_i)(y_i + λ_i − 2 λ_j) (up to sign/ordering by sympy).
    """
    derived = {"9": lambda p: eq9(p).residual(), "10": eq10, "11": eq11}[number](pair)
    return sp.factor(sp.expand(printed_residual(number, pair) - derived))


@cache
def rescuing_readings(number: str, pair: Pair) -> tuple[sp.Expr, ...]:
    """Values of the undefined x_{ij} (eqs. 9, 10) for which the printed form holds on the model.

    On the model the derived residual vanishes, so the printed one equals
    :func:`misprint_factor`, linear in x_{ij}: its only root is x_i (for b λ_i D_ij ≠ 0).
    """
    return tuple(sp.solve(misprint_factor(number, pair), printed.x_pair[pair]))


def _value(e: sp.Expr, sub: dict) -> sp.Expr:
    return sp.cancel(e.subs(sub))


@cache
def counterexample(number: str) -> dict[str, object]:
    """An exact rational instance of eq. 1: printed eq. ``number`` fails, the corrected holds.

    For eqs. 9–10 the undefined x_{ij} is read as x_i − x_j (by analogy with eq. 7's X_ij).
    """
    corrected = {"9": corrected_eq9, "10": corrected_eq10, "11": corrected_eq11}[number]
    for seed in range(20):
        cfg = rational_configuration(seed)
        sub = cfg.substitution()
        reading = {printed.x_pair[(i, j)]: sub[x[i]] - sub[x[j]] for i, j in PAIRS}
        pr = {p: _value(printed_residual(number, p), {**sub, **reading}) for p in PAIRS}
        cr = {p: _value(_residual(corrected(p)), sub) for p in PAIRS}
        dens = [denominator(p).subs(sub) for p in PAIRS]  # eq. 8 divides by D_ij
        if (
            all(d != 0 for d in dens)
            and all(v != 0 for v in pr.values())
            and all(v == 0 for v in cr.values())
        ):
            out: dict[str, object] = {"seed": seed, "source": f"rational_configuration({seed})"}
            if number in ("9", "10"):
                out["reading"] = "x_{ij} := x_i - x_j (by analogy with X_ij of eq. 7)"
            out["printed_residual"] = {str(p): str(v) for p, v in pr.items()}
            out["corrected_residual"] = {str(p): str(v) for p, v in cr.items()}
            return out
    raise RuntimeError(f"eq. {number}: no counterexample among seeds 0..19")


def _latex_join(eqs: list[sp.Eq]) -> str:
    return _JOIN.join(sp.latex(e) for e in eqs)


def _eq8_verdict() -> Verdict:
    degenerate = degenerate_case()
    ok = all(denominator_on_model(p) == 0 for p in PAIRS) and degenerate["D_12"] == 0
    ok &= all(e == 0 for e in degenerate["eq12"])
    # the stated 0/0 and the stated form of D_ij
    ok &= degenerate["a_numerator"] == 0 and degenerate["b_numerator"] == 0
    ok &= all(is_zero(denominator(p) - (Zd[p] - (lam[p[0]] - lam[p[1]]) * z)) for p in PAIRS)
    ok &= all(
        is_zero(printed.equation("8")[_k(p)][key].rhs - eq8(p)[key])
        for p in PAIRS
        for key in ("a", "b")
    )
    return holds_if_proved(
        "8",
        ok,
        why=(
            "b from f14/f47/f71, a from f25/f58/f82; only where Z_ij − (λ_i − λ_j)z ≠ 0 "
            "(0/0 e.g. if R = I and λ_i = λ_j)"
        ),
        failure="proof failed: printed eq. 8 differs from the solved difference equations",
        proof=(
            "sp.solve of the derived rows 1 and 2 of eq. 6 for b and a; printed − derived "
            "cancels to 0 for all pairs; both share the coefficient D_ij = Z_ij − (λ_i − λ_j)z "
            "(read off eq. 6), so eq. 8 holds where D_ij ≠ 0. On the model D_ij = e₃·(I+R)"
            "(λ_i v_i − λ_j v_j) (cancel); an exact vertical-photo instance with λ_1 = λ_2 has "
            "D_12 = 0 and eq. 8 = 0/0, while eq. 12 still holds there"
        ),
    )


def _erratum_or_unchecked(
    number: str,
    corrected: list[sp.Eq],
    derived: list[sp.Expr],
    why: str,
    proof: str,
    stated_factor: Callable[[Pair], sp.Expr] | None = None,
) -> Verdict:
    corr_ok = all(is_zero(_residual(e) - d) for e, d in zip(corrected, derived, strict=True))
    printed_wrong = all(misprint_factor(number, p) != 0 for p in PAIRS)
    if stated_factor is not None:  # printed − derived is what the proof text says, up to sign
        printed_wrong &= all(
            is_zero(misprint_factor(number, p) - stated_factor(p))
            or is_zero(misprint_factor(number, p) + stated_factor(p))
            for p in PAIRS
        )
    if number in ("9", "10"):
        printed_wrong &= all(rescuing_readings(number, p) == (x[p[0]],) for p in PAIRS)
    if not (corr_ok and printed_wrong):
        # Never call it an erratum (or "holds") without the proof: report and investigate.
        return Verdict(
            number,
            "unchecked",
            printed.latex(number),
            None,
            "proof failed: the expected misprint and its correction were not confirmed",
        )
    return Verdict(
        number,
        "erratum",
        printed.latex(number),
        _latex_join(corrected),
        why,
        proof=proof,
        counterexample=counterexample(number),
    )


def _eq9_verdict() -> Verdict:
    return _erratum_or_unchecked(
        "9",
        [corrected_eq9(p) for p in PAIRS],
        [eq9(p).residual() for p in PAIRS],
        "x_{ij} (never defined) must be x_i: b's coefficient in f36 is λ_i x_i + X_ij − λ_j x_j",
        proof=(
            "corrected − derived (row 3 of eq. 6) expands to 0; printed − derived factors as "
            "−b λ_i (x_{ij} − x_i), so on the model the printed form holds only for "
            "x_{ij} = x_i (sp.solve), i.e. no data-independent reading rescues it"
        ),
        stated_factor=lambda p: -b * lam[p[0]] * (printed.x_pair[p] - x[p[0]]),
    )


def _eq10_verdict() -> Verdict:
    return _erratum_or_unchecked(
        "10",
        [corrected_eq10(p) for p in PAIRS],
        [eq10(p) for p in PAIRS],
        "x_{ij} (undefined) must be x_i, carried over from eq. 9's b-coefficient",
        proof=(
            "corrected − derived (D_ij · eq. 9 with eq. 8 substituted, cancelled) expands to 0; "
            "printed − derived factors as λ_i (x_{ij} − x_i) · (numerator of −b D_ij), whose "
            "only root in x_{ij} is x_i (sp.solve)"
        ),
    )


def _eq11_verdict() -> Verdict:
    return _erratum_or_unchecked(
        "11",
        [corrected_eq11(p) for p in PAIRS],
        [eq11(p) for p in PAIRS],
        "(y_i − λ_j)² z² must be (λ_i − λ_j)² z²: λ_i v_i − λ_j v_j has third entry −(λ_i − λ_j)z",
        proof=(
            "corrected − derived (eq. 10 expanded, c cancels) expands to 0; printed − derived "
            "factors as z² (y_i − λ_i)(y_i + λ_i − 2λ_j), nonzero in general"
        ),
        stated_factor=lambda p: (
            z**2 * (y[p[0]] - lam[p[0]]) * (y[p[0]] + lam[p[0]] - 2 * lam[p[1]])
        ),
    )


@cache
def eq12_consistency() -> dict[str, bool]:
    """Checks behind eq. 12's verdict (see :func:`verdicts`)."""
    derived = scale_factor_system()
    return {
        "printed_equals_derived": all(
            is_zero(printed_residual("12", p) - d) for p, d in zip(PAIRS, derived, strict=True)
        ),
        "equals_corrected_eq11": all(
            is_zero(_residual(corrected_eq11(p)) - printed_residual("12", p)) for p in PAIRS
        ),
        "differs_from_printed_eq11": all(
            not is_zero(printed_residual("11", p) - printed_residual("12", p)) for p in PAIRS
        ),
        "holds_on_model": all(e == 0 for e in model_geometry_identities()),
        "grunert": cosine_form_matches_eq12(),
    }


def _eq12_verdict() -> Verdict:
    checks = eq12_consistency()
    ok = all(checks.values())  # (every fact the proof text states)
    return holds_if_proved(
        "12",
        ok,
        why="homogeneous quadratic in λ; the law of cosines (Grunert 1841) for triangles O P_i P_j",
        failure="proof failed: printed eq. 12 differs from the derived system (investigate)",
        proof=(
            "expansion: printed − derived (eq. 11 as λ-polynomial) = 0 for all pairs; modulo "
            "eq. 1 the λ-quadratic form equals |P_i − P_j|² (RᵀR = I; cancel); it is the "
            "expansion of the corrected eq. 11, not of the printed one; with s_i = λ_i|v_i| "
            "and cos γ_ij = v_i·v_j/(|v_i||v_j|) it is s_i² + s_j² − 2 s_i s_j cos γ_ij = d_ij²"
        ),
    )


@cache
def _verdicts() -> tuple[Verdict, ...]:
    return (_eq8_verdict(), _eq9_verdict(), _eq10_verdict(), _eq11_verdict(), _eq12_verdict())


def verdicts() -> list[Verdict]:
    """Verdicts for eqs. 8–12, computed by sympy (cached)."""
    return list(_verdicts())
