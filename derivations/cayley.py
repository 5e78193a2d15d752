"""The Cayley rotation (eqs. 2–3): R = (I − S)⁻¹ (I + S), and what follows from it.

Everything is derived by sympy from eqs. 2–3 (S from :func:`derivations.symbols.skew`):

* :func:`rotation_matrix` — R itself; :func:`explicit_form` — R = N / (1 + a² + b² + c²),
  compared entry by entry with the matrix printed in eq. 16 by
  :func:`compare_with_printed_eq16`.
* :func:`orthogonality_residual`, :func:`determinant_residual` — RᵀR − I and det R − 1,
  both identically zero: R is a proper rotation for every real (a, b, c).
* :func:`inverse_map` — (a, b, c) from R − Rᵀ and tr R, proved to invert eq. 2
  (:func:`inverse_residual`) and to reach every rotation whose quaternion has q₀ ≠ 0
  (:func:`quaternion_residuals`).
* :func:`axis_angle_relation` — (a, b, c) = tan(θ/2) · n from Rodrigues' form; unit
  quaternions: (a, b, c) = (q₁, q₂, q₃)/q₀.
* :func:`half_turn` — why a 180° rotation has no Cayley parameters.
* :func:`verdicts` — eqs. 2 and 3.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp
from sympy.algebras.quaternion import Quaternion

from derivations import printed
from derivations.exact import is_zero
from derivations.symbols import a, b, c, skew
from derivations.verdicts import Verdict, holds_if_proved

#: Axis-angle symbols: unit axis n = (n1, n2, n3), angle θ, and s = sin θ, k = cos θ.
n1, n2, n3 = sp.symbols("n_1 n_2 n_3", real=True)
theta = sp.Symbol("theta", real=True)
sin_t, cos_t = sp.symbols("s_theta c_theta", real=True)
#: Quaternion symbols q = q0 + q1 i + q2 j + q3 k (scalar first).
q0, q1, q2, q3 = sp.symbols("q_0 q_1 q_2 q_3", real=True)

#: The side conditions of the axis-angle form: |n| = 1 and sin² θ + cos² θ = 1.
UNIT_CONSTRAINTS = (n1**2 + n2**2 + n3**2 - 1, sin_t**2 + cos_t**2 - 1)


def _reduce(expr: sp.Expr, constraints: tuple[sp.Expr, ...], gens: tuple[sp.Symbol, ...]):
    """The numerator of ``expr`` reduced modulo ``constraints``.

    The constraints used here (|n|² − 1 and sin² + cos² − 1) have coprime leading terms,
    so they form a Gröbner basis and the remainder is zero exactly when the numerator lies
    in the ideal they generate, i.e. when ``expr`` vanishes wherever the constraints hold
    (and its denominator does not).
    """
    num, _ = sp.fraction(sp.together(expr))
    _, remainder = sp.reduced(sp.expand(num), list(constraints), *gens)
    return sp.expand(remainder)


# --- eq. 2 itself ------------------------------------------------------------------------


@cache
def rotation_matrix() -> sp.Matrix:
    """R = (I − S)⁻¹ (I + S) (eq. 2) with S of eq. 3, simplified entry by entry."""
    eye = sp.eye(3)
    s = skew()
    return ((eye - s).inv() * (eye + s)).applyfunc(sp.factor)


def rotation(a_: sp.Expr, b_: sp.Expr, c_: sp.Expr) -> sp.Matrix:
    """R of eq. 2 at given parameter values (exact for rationals)."""
    return rotation_matrix().subs({a: a_, b: b_, c: c_}, simultaneous=True)


@cache
def det_i_minus_s() -> sp.Expr:
    """det(I − S) = 1 + a² + b² + c² > 0: the inverse in eq. 2 exists for all real a, b, c."""
    return sp.factor((sp.eye(3) - skew()).det())


@cache
def left_multiplier_residual() -> sp.Matrix:
    """(I − S) R − (I + S): zero, the identity by which eq. 4 follows from eq. 1."""
    eye, s = sp.eye(3), skew()
    return ((eye - s) * rotation_matrix() - (eye + s)).applyfunc(sp.simplify)


@cache
def orthogonality_residual() -> sp.Matrix:
    """RᵀR − I, simplified: the zero matrix, so R is orthogonal for every real a, b, c."""
    r = rotation_matrix()
    return (r.T * r - sp.eye(3)).applyfunc(sp.simplify)


@cache
def determinant_residual() -> sp.Expr:
    """det R − 1, simplified: zero, so R is a proper rotation (no reflection)."""
    return sp.simplify(rotation_matrix().det() - 1)


@cache
def explicit_form() -> tuple[sp.Expr, sp.Matrix]:
    """(d, N) with R = N / d, d = det(I − S) = 1 + a² + b² + c², N polynomial (expanded).

    N = d · R is computed by cancelling the common denominator of eq. 2's entries; the
    result is the form in which eq. 16 prints R.
    """
    d = det_i_minus_s()
    numerator = (rotation_matrix() * d).applyfunc(lambda e: sp.expand(sp.cancel(e)))
    if not all(e.is_polynomial(a, b, c) for e in numerator):
        raise AssertionError("d · R is not polynomial: the common denominator is not d")
    return d, numerator


def explicit_display() -> sp.Expr:
    """R as an unevaluated product 1/(1 + a² + b² + c²) · N, for display."""
    d, numerator = explicit_form()
    return sp.MatMul(1 / d, sp.ImmutableMatrix(numerator), evaluate=False)


# --- comparison with the matrix printed in eq. 16 -------------------------------------------


@dataclass(frozen=True)
class MatrixComparison:
    """Entry-by-entry comparison of the derived R with a printed matrix.

    ``residuals[i, j]`` is derived − printed, simplified; ``mismatches`` lists the 1-based
    (row, column) of every non-zero residual.
    """

    derived: sp.Matrix
    printed: sp.Matrix
    residuals: sp.Matrix

    @property
    def mismatches(self) -> list[tuple[int, int]]:
        return [
            (i + 1, j + 1)
            for i in range(self.residuals.rows)
            for j in range(self.residuals.cols)
            if self.residuals[i, j] != 0
        ]

    @property
    def agree(self) -> bool:
        return not self.mismatches


def printed_eq16_rotation() -> sp.Matrix:
    """The rotation matrix printed in eq. 16, including its factor 1/(1 + a² + b² + c²)."""
    return sp.Matrix(printed.equation("16").rotation)


def compare_with_printed_eq16(printed_rotation: sp.Matrix | None = None) -> MatrixComparison:
    """Compare R of eq. 2 with the rotation matrix printed in eq. 16, entry by entry.

    ``printed_rotation`` defaults to :func:`printed_eq16_rotation` (from
    :mod:`derivations.printed`); any other 3×3 matrix can be passed to test the comparison.
    """
    m = printed_eq16_rotation() if printed_rotation is None else sp.Matrix(printed_rotation)
    if m.shape != (3, 3):
        raise ValueError(f"printed_rotation must be 3×3, got {m.shape}")
    derived = rotation_matrix()
    residuals = (derived - m).applyfunc(lambda e: sp.simplify(sp.cancel(e)))
    return MatrixComparison(derived=derived, printed=m, residuals=residuals)


# --- the inverse map R → (a, b, c) ----------------------------------------------------------


def vee(m: sp.Matrix) -> sp.Matrix:
    """The vector (a, b, c) of a skew matrix laid out as in eq. 3 (S[3,2], S[1,3], S[2,1])."""
    return sp.Matrix([m[2, 1], m[0, 2], m[1, 0]])


@cache
def skew_part_relation() -> tuple[sp.Matrix, sp.Expr]:
    """(R − Rᵀ, 1 + tr R) for R of eq. 2, simplified: 4 S / d and 4 / d with d = 1 + a² + b² + c².

    Hence R − Rᵀ = (1 + tr R) · S, the relation the inverse map solves for S.
    """
    r = rotation_matrix()
    return (r - r.T).applyfunc(sp.factor), sp.factor(1 + r.trace())


def inverse_map(m: sp.Matrix) -> sp.Matrix:
    """(a, b, c) = vee(R − Rᵀ) / (1 + tr R) for a rotation matrix R (needs 1 + tr R ≠ 0).

    Solving R − Rᵀ = (1 + tr R) S (:func:`skew_part_relation`) for S; equivalently
    S = (R − I)(R + I)⁻¹, the Cayley transform inverted.
    """
    m = sp.Matrix(m)
    return vee(m - m.T) / (1 + m.trace())


@cache
def skew_part_residual() -> sp.Matrix:
    """(R − Rᵀ) − (1 + tr R) S for R of eq. 2: the zero matrix."""
    diff, one_plus_trace = skew_part_relation()
    return (diff - one_plus_trace * skew()).applyfunc(sp.simplify)


@cache
def inverse_residual() -> sp.Matrix:
    """inverse_map(R(a, b, c)) − (a, b, c): zero, so the inverse map inverts eq. 2."""
    return (inverse_map(rotation_matrix()) - sp.Matrix([a, b, c])).applyfunc(sp.simplify)


@cache
def cayley_transform_residual() -> sp.Matrix:
    """(R − I)(R + I)⁻¹ − S for R of eq. 2: zero (the inverse Cayley transform)."""
    r, eye = rotation_matrix(), sp.eye(3)
    return ((r - eye) * (r + eye).inv() - skew()).applyfunc(sp.simplify)


# --- unit quaternions ---------------------------------------------------------------------


@cache
def quaternion_rotation() -> sp.Matrix:
    """The matrix of v ↦ q v q⁻¹ for q = q0 + q1 i + q2 j + q3 k, from Hamilton products.

    Derived by conjugating the pure quaternion v = (0, v1, v2, v3) and reading off the
    coefficients of v1, v2, v3; q need not be normalised (q⁻¹ = q̄ / |q|²).
    """
    v = sp.symbols("v_1 v_2 v_3", real=True)
    q = Quaternion(q0, q1, q2, q3)
    image = q * Quaternion(0, *v) * q.inverse()
    parts = (image.b, image.c, image.d)
    return sp.Matrix(3, 3, lambda i, j: sp.factor(sp.diff(parts[i], v[j])))


@cache
def quaternion_residuals() -> tuple[sp.Matrix, sp.Matrix]:
    """(R(q1/q0, q2/q0, q3/q0) − R_q, inverse_map(R_q) − (q1, q2, q3)/q0), both zero.

    The first shows (a, b, c) = (q1, q2, q3)/q0 gives the quaternion's rotation; the second
    that the inverse map recovers exactly these parameters from any rotation matrix R_q
    with q0 ≠ 0 — every rotation except the half turns (q0 = 0) has Cayley parameters.
    """
    rq = quaternion_rotation()
    abc = (q1 / q0, q2 / q0, q3 / q0)
    first = (rotation(*abc) - rq).applyfunc(sp.simplify)
    second = (inverse_map(rq) - sp.Matrix(abc)).applyfunc(sp.simplify)
    return first, second


# --- axis-angle (Rodrigues) ------------------------------------------------------------------


def rodrigues(
    s_: sp.Expr = sin_t, c_: sp.Expr = cos_t, axis: tuple[sp.Expr, ...] = (n1, n2, n3)
) -> sp.Matrix:
    """R(n, θ) = I + sin θ K + (1 − cos θ) K², K = S(n) of eq. 3 for the unit axis n.

    ``axis`` defaults to the symbolic n = (n1, n2, n3); a fixed unit vector (a coordinate
    axis: :func:`derivations.classical.elementary_rotation`) gives that axis' rotation.
    """
    k = skew(*axis)
    return sp.eye(3) + s_ * k + (1 - c_) * k * k


@cache
def rodrigues_is_exponential() -> sp.Matrix:
    """dR/dθ − K R for Rodrigues' form, reduced modulo |n| = 1: zero.

    Together with R(0) = I this makes R(n, θ) = exp(θ K): the rotation by θ about n.
    """
    k = skew(n1, n2, n3)
    r = rodrigues(sp.sin(theta), sp.cos(theta))
    residual = (r.diff(theta) - k * r).applyfunc(sp.expand)
    residual = residual.subs({sp.sin(theta): sin_t, sp.cos(theta): cos_t})
    return residual.applyfunc(lambda e: _reduce(e, UNIT_CONSTRAINTS, (n1, n2, n3, sin_t, cos_t)))


@cache
def axis_angle_relation() -> tuple[sp.Matrix, sp.Expr, sp.Matrix]:
    """(inverse_map of Rodrigues' R, half-angle residual, reconstruction residual).

    * inverse_map(R(n, θ)) simplifies (modulo |n| = 1, sin² + cos² = 1) to
      sin θ / (1 + cos θ) · n;
    * sin θ / (1 + cos θ) − tan(θ/2) = 0, so (a, b, c) = tan(θ/2) · n;
    * R(a, b, c) at (a, b, c) = sin θ/(1 + cos θ) · n minus R(n, θ), reduced: zero.
    """
    gens = (n1, n2, n3, sin_t, cos_t)
    r = rodrigues()
    found = inverse_map(r)
    claimed = sp.Matrix([n1, n2, n3]) * sin_t / (1 + cos_t)
    # Check found == claimed modulo the constraints, then return the claimed, simple form.
    if any(
        _reduce(f - g, UNIT_CONSTRAINTS, gens) != 0 for f, g in zip(found, claimed, strict=True)
    ):
        raise AssertionError("inverse map of Rodrigues' form is not sin θ/(1 + cos θ) · n")
    half_angle = sp.simplify(
        (sp.sin(theta) / (1 + sp.cos(theta)) - sp.tan(theta / 2)).rewrite(sp.tan)
    )
    rebuilt = rotation(*claimed) - r
    reconstruction = rebuilt.applyfunc(lambda e: _reduce(e, UNIT_CONSTRAINTS, gens))
    return claimed, half_angle, reconstruction


# --- the half turn --------------------------------------------------------------------------


@dataclass(frozen=True)
class HalfTurn:
    """Why θ = 180° has no Cayley parameters (all fields derived).

    ``det_i_minus_s`` = 1 + a² + b² + c² (never zero: eq. 2 is defined for every a, b, c);
    ``det_i_plus_r_cayley`` = det(I + R(a, b, c)) = 8/(1 + a² + b² + c²) (never zero);
    ``det_i_plus_r_rodrigues`` = det(I + R(n, θ)) = 4(1 + cos θ) (zero at θ = 180°), so no
    half turn equals any R(a, b, c); ``one_plus_trace`` = 1 + tr R = 4/(1 + a² + b² + c²),
    the inverse map's denominator; ``norm_limit`` = lim_{θ→180°⁻} tan(θ/2) = ∞.
    """

    det_i_minus_s: sp.Expr
    det_i_plus_r_cayley: sp.Expr
    det_i_plus_r_rodrigues: sp.Expr
    one_plus_trace: sp.Expr
    norm_limit: sp.Expr


@cache
def half_turn() -> HalfTurn:
    gens = (n1, n2, n3, sin_t, cos_t)
    det_rodrigues = sp.factor(_reduce((sp.eye(3) + rodrigues()).det(), UNIT_CONSTRAINTS, gens))
    return HalfTurn(
        det_i_minus_s=det_i_minus_s(),
        det_i_plus_r_cayley=sp.factor((sp.eye(3) + rotation_matrix()).det()),
        det_i_plus_r_rodrigues=det_rodrigues,
        one_plus_trace=skew_part_relation()[1],
        norm_limit=sp.limit(sp.tan(theta / 2), theta, sp.pi, "-"),
    )


# --- verdicts -------------------------------------------------------------------------------


@cache
def _eq2_verdict() -> Verdict:
    eq2, eq3 = printed.equation("2"), printed.equation("3")
    # The printed eq. 2 with the printed S of eq. 3 put in for the matrix symbol S.
    from_print = sp.Matrix(eq2.rhs.subs(printed.S, eq3.rhs).doit())
    checks = {
        "printed (I−S)⁻¹(I+S) with printed S equals the derived R": is_zero(
            from_print - rotation_matrix()
        ),
        "det(I − S) = 1 + a² + b² + c²": is_zero(det_i_minus_s() - (1 + a**2 + b**2 + c**2)),
        "(I − S) R − (I + S) = 0 (used for eq. 4)": is_zero(left_multiplier_residual()),
        "RᵀR − I = 0": is_zero(orthogonality_residual()),
        "det R − 1 = 0": is_zero(rotation_matrix().det() - 1),
    }
    failed = [k for k, ok in checks.items() if not ok]
    return holds_if_proved(
        "2",
        not failed,
        why=(
            "R = (I−S)⁻¹(I+S) is defined for all real a, b, c (det(I−S) = 1+a²+b²+c² > 0), "
            "is a proper rotation (RᵀR = I, det R = 1) and satisfies (I−S)R = I+S, as eq. 4 uses"
        ),
        failure="failed: " + "; ".join(failed),
        proof="exact zero test (derivations.exact.is_zero: expanded or cancelled to 0) of: "
        + "; ".join(checks),
    )


@cache
def _eq3_verdict() -> Verdict:
    eq3, eq4 = printed.equation("3"), printed.equation("4")
    s_printed = sp.Matrix(eq3.rhs)
    eye = sp.eye(3)
    v = sp.Matrix(sp.symbols("v_1 v_2 v_3", real=True))
    checks = {
        "Sᵀ = −S (skew-symmetric)": is_zero(s_printed.T + s_printed),
        "printed S equals the S used by the derivation": is_zero(s_printed - skew()),
        "I − S equals eq. 4's left matrix": is_zero(eye - s_printed - eq4.left),
        "I − S equals eq. 4's centre matrix": is_zero(eye - s_printed - eq4.centre_factor),
        "I + S equals eq. 4's image matrix": is_zero(eye + s_printed - eq4.image_factor),
        "S v = (a, b, c) × v": is_zero(s_printed * v - sp.Matrix([a, b, c]).cross(v)),
    }
    failed = [k for k, ok in checks.items() if not ok]
    return holds_if_proved(
        "3",
        not failed,
        why=(
            "S is skew-symmetric with S v = (a,b,c) × v; I−S and I+S are exactly the left/centre "
            "and image matrices printed in eq. 4"
        ),
        failure="failed: " + "; ".join(failed),
        proof="sympy expansion to zero of: " + "; ".join(checks),
    )


def verdicts() -> list[Verdict]:
    """Verdicts for eqs. 2 and 3, computed now (cached)."""
    return [_eq2_verdict(), _eq3_verdict()]
