"""Rotation and projection centre for known λ by aligning the triangles of eq. 6.

Eq. 6 (the projection centre eliminated by differences) reads, for the sides of eq. 7,

    X_i − X_j = R (p_i − p_j),    p_i = λ_i v_i  (the camera-frame point, v_i of eq. 1).

Once λ is known (eq. 12), two sides fix R: with D1 = X_1 − X_2, D2 = X_3 − X_1 on the object
side and d1 = p_1 − p_2, d2 = p_3 − p_1 on the camera side, a rotation also maps d1 × d2 to
D1 × D2 (:func:`cross_product_check`), so R A = B for the 3×3 matrices A = [d1 d2 d1×d2] and
B = [D1 D2 D1×D2]. Since R is orthogonal, Rᵀ = A B⁻¹, i.e.

    R = Σ_k m_k d_kᵀ,    m_k the rows of B⁻¹ (the dual basis of D1, D2, D1×D2),

so B⁻¹ — the object side, the same for every solution of a problem — is computed once per
problem (:func:`dual_basis`) and each solution costs one 3×3 product (:func:`rotation`). The
projection centre is eq. 16 averaged over the three points, X0 = X̄ − R p̄ (:func:`centre`).

Why not the paper's eqs. 13–15 in the solver: they need a linear solve per solution, and the
Cayley parameters grow like tan(θ/2) as the rotation angle θ → 180°, where a re-solve in a
flipped object frame is needed (the remedy of ``resection.p3p``'s Cayley route). The alignment
has no such singularity and no solve per solution; its conditioning is that of B (the object
triangle), the geometry's own. Eqs. 13–15 stay derived and checked
(:mod:`derivations.rotation_parameters`) and are the numpy backend's ``ROTATION = "cayley"``.

Proof (:func:`proof`, each step an exact sympy identity; the kernel's R is (A M)ᵀ by its
definition, M the dual basis): (i) M B = I for every B (:func:`dual_basis_check`); (ii) on the
model of eq. 1 (X_ij from ``rotation_parameters.model_substitution``) B = R A — eq. 6 for the
two sides, and for their cross product because a rotation preserves cross products
(:func:`cross_product_check`); (iii) RᵀR = I for the Cayley rotation of eqs. 2–3
(``cayley.orthogonality_residual``), hence Rᵀ B = A, A M = Rᵀ B B⁻¹ = Rᵀ and the kernel
returns R; (iv) :func:`centre` is ``projection_centre.centre_average`` (eq. 16 averaged);
(v) :func:`point_centres` is eq. 16 at each point (``projection_centre.centre_from_point``).
:func:`model_check` evaluates the whole chain at random rational configurations of eq. 1
(exact arithmetic) as an independent check.

Note the direction: Rᵀ maps the object sides onto the camera sides exactly (Rᵀ B = A M B = A
for any λ); R maps the camera sides onto the object sides only up to the orthogonality defect
E = R Rᵀ − I, R d_k = (I + E) D_k. Where λ does not solve eq. 12 exactly, E is what shows it.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations import symbols as s
from derivations.cayley import orthogonality_residual
from derivations.cayley import rotation_matrix as cayley_rotation_matrix
from derivations.configurations import rational_configuration
from derivations.exact import is_zero

#: The two object sides of eq. 7 that span the frame: D1 = X_1 − X_2 (pair 12) and
#: D2 = X_3 − X_1 (pair 31).
SIDES = ((1, 2), (3, 1))
#: Dual-basis entries: row k of B⁻¹ is (q_k1, q_k2, q_k3).
DUAL = tuple(tuple(sp.Symbol(f"q{k}{c}", real=True) for c in (1, 2, 3)) for k in (1, 2, 3))
#: Mean object point X̄ = (X_1 + X_2 + X_3)/3.
MEAN = tuple(sp.Symbol(f"{n}m", real=True) for n in ("X", "Y", "Z"))
#: A rotation's entries r_mn, the input of :func:`centre` (the solver passes the aligned R
#: after its orthonormalisation, so that centre and rotation agree).
ROT = sp.Matrix(3, 3, lambda m, n: sp.Symbol(f"r{m + 1}{n + 1}", real=True))


def object_sides() -> tuple[sp.Matrix, sp.Matrix]:
    """D1 = X_12 and D2 = X_31 as the difference symbols of eq. 7."""
    return tuple(sp.Matrix([s.Xd[p], s.Yd[p], s.Zd[p]]) for p in SIDES)  # type: ignore[return-value]


def object_frame() -> sp.Matrix:
    """B = [D1 D2 D1×D2] (columns)."""
    d1, d2 = object_sides()
    return sp.Matrix.hstack(d1, d2, d1.cross(d2))


@cache
def dual_basis() -> sp.Matrix:
    """B⁻¹, row k the dual vector m_k (m_k · B_l = δ_kl): for B = [b1 b2 b3], the rows of the
    adjugate are b2 × b3, b3 × b1, b1 × b2 and det B = b1 · (b2 × b3); here b3 = D1 × D2, so
    det B = |b3|². Kept in this factored form (not expanded: the expanded |D1 × D2|² cancels
    for a sliver triangle); :func:`dual_basis_check` proves B⁻¹ B = I."""
    b = [object_frame()[:, k] for k in range(3)]
    det = b[2].dot(b[2])
    rows = (b[1].cross(b[2]), b[2].cross(b[0]), b[2])
    return sp.Matrix.vstack(*(r.T / det for r in rows))


def camera_point(i: int) -> sp.Matrix:
    """p_i = λ_i v_i, the object point in the camera frame up to R and X0 (eq. 1)."""
    return s.lam[i] * s.image_vector(i)


def camera_sides() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """d1 = p_1 − p_2, d2 = p_3 − p_1 (the sides of :data:`SIDES`) and d1 × d2."""
    d1 = camera_point(SIDES[0][0]) - camera_point(SIDES[0][1])
    d2 = camera_point(SIDES[1][0]) - camera_point(SIDES[1][1])
    return d1, d2, d1.cross(d2)


def dual_matrix() -> sp.Matrix:
    """The symbolic B⁻¹ the rotation kernel takes as input (rows m_k)."""
    return sp.Matrix(DUAL)


@cache
def rotation() -> sp.Matrix:
    """R = (A M)ᵀ = Σ_k m_k d_kᵀ (Rᵀ = A B⁻¹ with M = B⁻¹), in the dual-basis symbols, λ and
    the image data."""
    return (sp.Matrix.hstack(*camera_sides()) * dual_matrix()).T


@cache
def centre() -> sp.Matrix:
    """X0 = X̄ − R p̄ in the entries :data:`ROT` of R: eq. 16 (X0 = X_i − λ_i R v_i) averaged
    over the three points."""
    pbar = sum((camera_point(i) for i in s.INDICES), sp.zeros(3, 1)) / 3
    return sp.Matrix(MEAN) - ROT * pbar


def orthonormalisation() -> sp.Matrix:
    """The solver's Newton–Schulz step R ← R − E R / 2, E = R Rᵀ − I, in the entries :data:`ROT`
    (hand-written in both drivers, with the defect Σ_{i≤j} |E_ij|; here for its op count)."""
    e = ROT * ROT.T - sp.eye(3)
    return ROT - e * ROT / 2


def point_centres() -> sp.Matrix:
    """Eq. 16 at each point for a rotation R (entries :data:`ROT`): X0_i = X_i − λ_i R v_i,
    stacked (9 × 1, point by point) — the centres whose spread is the backward error."""
    return sp.Matrix.vstack(*(s.object_point(i) - ROT * camera_point(i) for i in s.INDICES))


def dual_basis_check() -> bool:
    """B⁻¹ B = I identically in the object sides."""
    return all(is_zero(e) for e in dual_basis() * object_frame() - sp.eye(3))


def cross_product_check() -> bool:
    """R(u × v) = (Ru) × (Rv) for the Cayley rotation R(a, b, c) of eqs. 2–3 (u, v free)."""
    u = sp.Matrix(sp.symbols("u1:4", real=True))
    v = sp.Matrix(sp.symbols("w1:4", real=True))
    r = cayley_rotation_matrix()
    return all(is_zero(e) for e in r * u.cross(v) - (r * u).cross(r * v))


@cache
def proof() -> dict[str, bool]:
    """The steps (i)–(v) of the module docstring, each an exact identity (see there)."""
    from derivations.projection_centre import centre_average, centre_from_point
    from derivations.rotation_parameters import model_substitution

    r = cayley_rotation_matrix()
    a = sp.Matrix.hstack(*camera_sides())
    on_model = object_frame().xreplace(model_substitution())
    rot = {ROT[m, n]: r[m, n] for m in range(3) for n in range(3)}
    xbar = sum((s.object_point(i) for i in s.INDICES), sp.zeros(3, 1)) / 3
    averaged = centre().xreplace({**rot, **dict(zip(MEAN, xbar, strict=True))})
    per_point = point_centres().xreplace(rot)
    return {
        "(i) M B = I": dual_basis_check(),
        "(ii) B = R A on eq. 1": all(is_zero(e) for e in on_model - r * a),
        "(iii) R^T R = I": all(is_zero(e) for e in orthogonality_residual()),
        "(iv) X0 = eq. 16 averaged": all(is_zero(e) for e in averaged - centre_average()),
        "(v) X0_i = eq. 16 at point i": all(
            is_zero(per_point[3 * (i - 1) + c] - centre_from_point(i)[c])
            for i in s.INDICES
            for c in range(3)
        ),
    }


def model_check(samples: int = 4, seed: int = 0) -> bool:
    """On eq. 1's model at the exact configurations ``rational_configuration(seed + k)``,
    :func:`rotation` and :func:`centre` with B⁻¹ from :func:`dual_basis` return R(a, b, c) and
    X0 exactly (rational arithmetic); a draw with collinear object points is skipped."""
    done, k = 0, 0
    while done < samples:
        config = rational_configuration(seed + k)
        k += 1
        vals = config.substitution()
        if object_frame().subs(vals).det() == 0:  # collinear: no frame
            continue
        vals.update(zip(MEAN, (sum(c) / 3 for c in zip(*config.objects, strict=True)), strict=True))
        dual = dual_basis().subs(vals)
        vals.update({DUAL[m][n]: dual[m, n] for m in range(3) for n in range(3)})
        aligned = rotation().subs(vals)
        vals.update({ROT[m, n]: aligned[m, n] for m in range(3) for n in range(3)})
        if aligned != cayley_rotation_matrix().subs(vals):
            return False
        if list(centre().subs(vals)) != list(config.centre):
            return False
        done += 1
    return True
