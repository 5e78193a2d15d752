"""Collinearity and the elimination of the projection centre (eqs. 1, 4, 5, 6, 7).

Every expression here is computed from eq. 1 and the Cayley form of R (eqs. 2–3); the printed
forms come from :mod:`derivations.printed` and are only compared, never used to derive.
:func:`verdicts` checks eqs. 1, 4, 5, 6 and 7 against these derivations.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations import printed
from derivations.cayley import rotation_matrix
from derivations.exact import is_zero
from derivations.symbols import (
    DIFFERENCES,
    PAIRS,
    X,
    Xd,
    Y,
    Yd,
    Z,
    Zd,
    centre,
    image_vector,
    lam,
    object_point,
    skew,
    x,
    y,
)
from derivations.verdicts import Verdict, holds_if_proved


def collinearity(i: int) -> sp.Matrix:
    """Eq. 1 for point i as a residual: X_i − X_0 − λ_i R (x_i, y_i, −z)ᵀ (zero on the model)."""
    return object_point(i) - centre() - lam[i] * rotation_matrix() * image_vector(i)


@cache
def left_multiplier_identity() -> sp.Matrix:
    """(I − S) R − (I + S), which must vanish for eq. 4 to follow from eq. 1."""
    eye, s = sp.eye(3), skew()
    return ((eye - s) * rotation_matrix() - (eye + s)).applyfunc(sp.simplify)


def multiplied(i: int) -> sp.Matrix:
    """Eq. 4 for point i as the residual ``(I−S)X_0 + λ_i (I+S) v_i − (I−S) X_i``.

    Computed as −(I − S) times the residual of eq. 1; the rotation's denominators
    cancel because (I − S) R = I + S (:func:`left_multiplier_identity`). The overall
    sign is the one of the paper's f_k in eq. 5.
    """
    eye, s = sp.eye(3), skew()
    return (-(eye - s) * collinearity(i)).applyfunc(lambda e: sp.expand(sp.cancel(e)))


@cache
def nine_equations() -> tuple[sp.Expr, ...]:
    """f1 … f9 of eq. 5: the three rows of eq. 4 for points 1, 2, 3, in that order."""
    return tuple(f for i in (1, 2, 3) for f in multiplied(i))


def _to_differences(expr: sp.Expr, pair: tuple[int, int]) -> sp.Expr:
    """Rewrite object coordinates of pair (i, j) with eq. 7's X_ij = X_i − X_j."""
    i, j = pair
    return sp.expand(
        expr.subs({X[i]: X[j] + Xd[pair], Y[i]: Y[j] + Yd[pair], Z[i]: Z[j] + Zd[pair]})
    )


@cache
def difference_equations() -> dict[tuple[int, int], tuple[sp.Expr, sp.Expr, sp.Expr]]:
    """Eq. 6: for each pair (i, j) of eq. 7, the three differences f(i) − f(j) of eq. 5.

    Keyed by pair ((1, 2) → f14, f25, f36; (2, 3) → f47, f58, f69; (3, 1) → f71, f82, f93),
    written with the difference symbols X_ij, Y_ij, Z_ij. The projection centre is gone.
    """
    f = nine_equations()
    out = {}
    for i, j in PAIRS:
        rows = tuple(
            _to_differences(f[3 * (i - 1) + k] - f[3 * (j - 1) + k], (i, j)) for k in range(3)
        )
        out[(i, j)] = rows
    return out


def _point_substitution(i: int) -> dict[sp.Symbol, sp.Symbol]:
    """The generic point p of the printed eqs. 1 and 4 → point i."""
    p = printed.P_INDEX
    return {p["X"]: X[i], p["Y"]: Y[i], p["Z"]: Z[i], p["x"]: x[i], p["y"]: y[i], p["lam"]: lam[i]}


def printed_eq1_residual(i: int) -> sp.Matrix:
    """The printed eq. 1 for point i with R := (I − S)⁻¹(I + S), as lhs − rhs."""
    e = printed.equation("1")
    res = (e.lhs - e.rhs).subs(printed.R, rotation_matrix()).subs(_point_substitution(i))
    return sp.Matrix(res.as_explicit())


@cache
def orthogonality_residual() -> sp.Matrix:
    """RᵀR − I for the Cayley rotation (zero: R is orthogonal, so eq. 1 preserves lengths)."""
    rot = rotation_matrix()
    return (rot.T * rot - sp.eye(3)).applyfunc(sp.cancel)


def luhmann_form(i: int, rotation: sp.Matrix | None = None) -> tuple[sp.Expr, sp.Expr]:
    """The classical collinearity equations obtained from eq. 1 by eliminating λ_i.

    With Δ = P_i − O and q = Rᵀ Δ, eq. 1 says q = λ_i (x_i, y_i, −z), hence
    x_i = −z q₁/q₃ and y_i = −z q₂/q₃ — Luhmann's form (r_kl entries of R, columns
    dotted with Δ). Returned as the two right-hand sides in X_i, Y_i, Z_i, X_0, Y_0, Z_0.
    ``rotation`` defaults to the Cayley R; pass a generic matrix of symbols r_kl to see
    Luhmann's textbook form.
    """
    rot = rotation_matrix() if rotation is None else rotation
    q = rot.T * (object_point(i) - centre())
    zc = -image_vector(i)[2]  # the camera constant z (the third entry of v_i is −z)
    return -zc * q[0] / q[2], -zc * q[1] / q[2]


@cache
def luhmann_residuals() -> tuple[sp.Expr, ...]:
    """x_i − (Luhmann x) and y_i − (Luhmann y) after substituting eq. 1 for P_i: all zero."""
    out = []
    for i in (1, 2, 3):
        model = centre() + lam[i] * rotation_matrix() * image_vector(i)
        sub = dict(zip((X[i], Y[i], Z[i]), model, strict=True))
        lx, ly = luhmann_form(i)
        # rational functions: cancel is an exact normal form (zero iff identically zero)
        out += [sp.cancel(x[i] - lx.subs(sub)), sp.cancel(y[i] - ly.subs(sub))]
    return tuple(out)


def _eq1() -> Verdict:
    same = all(is_zero(printed_eq1_residual(i) - collinearity(i)) for i in (1, 2, 3))
    ortho = is_zero(orthogonality_residual())
    luhmann = all(r == 0 for r in luhmann_residuals())
    ok = same and ortho and luhmann
    return holds_if_proved(
        "1",
        ok,
        why="the model (a definition): Luhmann's collinearity equation in vector form",
        failure="proof failed: printed eq. 1 does not reproduce the model (investigate)",
        proof=(
            "definition. Printed eq. 1 with p→i and R := (I−S)⁻¹(I+S) minus collinearity(i) "
            "cancels/expands to 0 (i = 1, 2, 3); RᵀR − I cancels to 0; eliminating λ_i "
            "(q = Rᵀ(P_i − O) = λ_i v_i) gives x_i = −z q₁/q₃, y_i = −z q₂/q₃ (Luhmann's "
            "collinearity equations), proven by substituting eq. 1 and cancelling to 0. "
            "Consistency with eq. 4: see eq. 4."
        ),
    )


def _eq4() -> Verdict:
    e4 = printed.equation("4")
    eq = e4.equation()
    ident = is_zero(left_multiplier_identity())
    same = all(
        is_zero((eq.lhs - eq.rhs).subs(_point_substitution(i)) + multiplied(i)) for i in (1, 2, 3)
    )
    ok = ident and same
    return holds_if_proved(
        "4",
        ok,
        why="(I − S) times eq. 1; the inverse cancels since (I − S)R = I + S",
        failure="proof failed: printed eq. 4 is not (I − S) times eq. 1 (investigate)",
        proof=(
            "equality modulo eq. 1 (and eqs. 2–3): (I−S)R − (I+S) simplifies to 0; printed "
            "eq. 4 (lhs − rhs, p→i) equals −multiplied(i) = (I−S)·(eq. 1 residual) by "
            "expansion, i = 1, 2, 3"
        ),
    )


def _eq5() -> Verdict:
    derived = nine_equations()
    ok = all(
        e.rhs == 0 and is_zero(e.lhs - f)
        for e, f in zip(printed.equation("5"), derived, strict=True)
    )
    return holds_if_proved(
        "5",
        ok,
        why="eq. 4 written out for points 1, 2, 3 (rows x, y, z)",
        failure="proof failed: a printed f_k differs from eq. 4 (investigate)",
        proof="expansion: printed f_k − derived f_k = 0 for k = 1 … 9 (derived from eq. 4)",
    )


def _eq6() -> Verdict:
    derived = [f for pair in PAIRS for f in difference_equations()[pair]]
    ok = all(
        e.rhs == 0 and is_zero(e.lhs - f)
        for e, f in zip(printed.equation("6"), derived, strict=True)
    )
    return holds_if_proved(
        "6",
        ok,
        why="differences of matching rows of eq. 5; X_0, Y_0, Z_0 cancel",
        failure="proof failed: a printed f_kl differs from f(i) − f(j) (investigate)",
        proof=(
            "expansion: printed f14 … f93 minus f(i) − f(j) of the derived eq. 5, rewritten "
            "with eq. 7, is 0 for all nine; the derived differences contain no X_0, Y_0, Z_0"
        ),
    )


@cache
def _eq7_consistent() -> bool:
    eqs = printed.equation("7")
    as_printed = {e.lhs: e.rhs for e in eqs}
    # j = mod(i, 3) + 1 spelled out, independently of symbols.PAIRS (which the rest uses)
    pairs_ok = PAIRS == ((1, 2), (2, 3), (3, 1))
    same_map = all(is_zero(as_printed[k] - v) for k, v in DIFFERENCES.items())
    f = nine_equations()
    # Used consistently: undoing eq. 7 in eq. 6 gives back the raw differences of eq. 5.
    use_ok = all(
        is_zero(g.subs(as_printed) - (f[3 * (i - 1) + k] - f[3 * (j - 1) + k]))
        for i, j in PAIRS
        for k, g in enumerate(difference_equations()[(i, j)])
    )
    centre_gone = not any(
        s in g.free_symbols
        for rows in difference_equations().values()
        for g in rows
        for s in centre()
    )
    return pairs_ok and len(as_printed) == 9 and same_map and use_ok and centre_gone


def _eq7() -> Verdict:
    ok = _eq7_consistent()
    return holds_if_proved(
        "7",
        ok,
        why="notation (a definition), consistent with its use in eq. 6",
        failure="proof failed: eq. 7 is not the notation eq. 6 uses (investigate)",
        proof=(
            "definition. Printed X_ij = X_i − X_j (etc.) equals symbols.DIFFERENCES; "
            "j = mod(i, 3) + 1 gives the pairs (1,2), (2,3), (3,1); substituting the printed "
            "eq. 7 into the derived eq. 6 gives back f(i) − f(j) of eq. 5 exactly (expansion)"
        ),
    )


@cache
def _verdicts() -> tuple[Verdict, ...]:
    return (_eq1(), _eq4(), _eq5(), _eq6(), _eq7())


def verdicts() -> list[Verdict]:
    """Verdicts for eqs. 1, 4, 5, 6, 7, computed by sympy (cached)."""
    return list(_verdicts())
