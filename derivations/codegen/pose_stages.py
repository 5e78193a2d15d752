"""The derived expressions of the pose stages: the orthonormalisation of the aligned R, and
the numpy-only Cayley route (normal equations of eqs. 13–15, their solve, eq. 16 per point)."""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations import alignment
from derivations import symbols as s
from derivations.cayley import rotation_matrix as cayley_rotation_matrix
from derivations.codegen.names import NM, NV
from derivations.exact import is_zero

#: Placeholders of E = R Rᵀ − I (symmetric: e_ij for i ≤ j) and of P = E R.
DEFECT = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"e{min(i, j) + 1}{max(i, j) + 1}"))
PRODUCT = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"p{i + 1}{j + 1}"))


@cache
def orthonormalisation() -> tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], sp.Matrix, sp.Expr]:
    """One Newton–Schulz step R ← R − E R / 2, E = R Rᵀ − I, and the defect Σ_{i≤j} |E_ij|.

    In the entries :data:`derivations.alignment.ROT` of R (row-major). Returns ``(steps, R',
    defect)``: ``steps`` names the six entries of E and the nine of P = E R in the order they
    are evaluated (sums of products, not expanded: the step moves R by O(E), and E is formed
    once), R' = R − P/2 and the defect in those names. R' is checked to equal
    :func:`derivations.alignment.orthonormalisation` after substitution, exactly.
    """
    rot = alignment.ROT
    e = rot * rot.T - sp.eye(3)
    if e != e.T:
        raise RuntimeError("R R^T - I is not symmetric")
    steps = [(DEFECT[i, j], e[i, j]) for i in range(3) for j in range(i, 3)]
    p = DEFECT * rot
    steps += [(PRODUCT[i, j], p[i, j]) for i in range(3) for j in range(3)]
    step = rot - PRODUCT / 2
    full = step.xreplace(dict(zip(PRODUCT, p, strict=True))).xreplace(dict(steps[:6]))
    if not is_zero(full - alignment.orthonormalisation()):
        raise RuntimeError("the Newton-Schulz step differs from derivations.alignment")
    defect = sum(sp.Abs(DEFECT[i, j]) for i in range(3) for j in range(i, 3))
    return tuple(steps), step, defect


@cache
def normal_equations() -> tuple[sp.Matrix, sp.Matrix]:
    """Normal matrix N = AᵀA and vector n = Aᵀl of eq. 13 (eqs. 14–15).

    (l, A) is :func:`derivations.rotation_parameters.observation_equations` (derived from eq. 6).
    The products are kept unexpanded (sums of products of the nine rows, eq. 14's own form)
    so that CSE shares the rows; they are checked to expand to
    :func:`~derivations.rotation_parameters.normal_matrix` and ``normal_vector`` exactly.
    """
    from derivations import rotation_parameters as rp

    lhs, A = rp.observation_equations()
    A = A.applyfunc(sp.factor)
    lhs = lhs.applyfunc(sp.factor)
    n_mat = A.T * A
    n_vec = A.T * lhs
    if not is_zero(n_mat - rp.normal_matrix()):
        raise RuntimeError("normal matrix differs from derivations.rotation_parameters")
    if not is_zero(n_vec - rp.normal_vector()):
        raise RuntimeError("normal vector differs from derivations.rotation_parameters")
    return n_mat, n_vec


@cache
def cayley_solve() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """(a, b, c) = N⁻¹ m for a symmetric N by the adjugate, and det N.

    Generic 3×3 linear algebra. det N relative to the cube of the data scale is the caller's
    conditioning indicator: N becomes singular at a rotation of 180° (the caller's remedy),
    where the adjugate solution is meaningless even when it is finite.
    """
    n = sp.Matrix(
        [
            [NM["11"], NM["12"], NM["13"]],
            [NM["12"], NM["22"], NM["23"]],
            [NM["13"], NM["23"], NM["33"]],
        ]
    )
    m = sp.Matrix([NV["1"], NV["2"], NV["3"]])
    det = sp.expand(n.det())
    sol = n.adjugate() * m
    return (*(sp.expand(e) / det for e in sol), det)


@cache
def projection_centre(i: int) -> sp.Matrix:
    """Eq. 16 for point i, X0 = X_i − λ_i R(a, b, c) v_i, in the form the kernel evaluates.

    :func:`derivations.projection_centre.centre_from_point` (eq. 1 solved for the centre) is a
    single rational function; written with the entries of R(a, b, c) it shares them with the
    rotation output (CSE). The two forms are checked equal (difference cancels to zero).
    """
    from derivations.projection_centre import centre_from_point

    form = s.object_point(i) - s.lam[i] * cayley_rotation_matrix() * s.image_vector(i)
    if not is_zero(form - centre_from_point(i)):
        raise RuntimeError(f"eq. 16 for point {i} differs from derivations.projection_centre")
    return form
