"""Three-point space resection (P3P) after Závoti, from the generated solver stages.

Model (eq. 1): object point X_i = X0 + λ_i R (x_i − x0, y_i − y0, −z)ᵀ with R mapping
image-space vectors to object space. The formulas come from :mod:`resection._generated.kernels`
(generated from the derivation); this module holds the generic numerics around them:

1. normalisation — image vectors divided by z, object points centred and scaled to unit
   largest offset (eq. 12 is homogeneous, and the whole problem similarity-invariant, so this
   changes only the conditioning); undone exactly at the end;
2. eq. 12 → Grunert's eliminant, a quartic in v = λ3/λ1 → its real roots
   (:mod:`resection.quartic`; near-real complex pairs kept as candidates) → back-substitution
   for λ1, λ2, λ3 (λ2 from eq. 12 for (1, 2) where Grunert's u(v) is singular);
3. polishing: :data:`NEWTON_STEPS` Newton step on eq. 12 (generated Jacobian); away from a
   double root a last step below :data:`ACCEPT_STEP_TOLERANCE` means converged (quadratic
   convergence), otherwise more steps while the residual is above
   :data:`CONVERGED_TOLERANCE`; candidates whose residual stays above
   :data:`RESIDUAL_TOLERANCE` are rejected;
4. rotation (:data:`ROTATION` = "alignment", the route of the C solver too): eq. 6,
   X_i − X_j = R(λ_i v_i − λ_j v_j), for two sides and their cross product gives R A = B,
   A = [d1 d2 d1×d2] on the camera side, B = [D1 D2 D1×D2] on the object side, hence
   R = Σ_k m_k d_kᵀ with m_k the rows of B⁻¹ (:mod:`derivations.alignment`; B⁻¹ once per
   problem, one 3×3 product per solution, no singularity at 180°). One Newton–Schulz step
   R ← R − (R Rᵀ − I) R / 2 makes it orthogonal to rounding; its defect E = R Rᵀ − I before
   that step is the validity test: Rᵀ maps the object sides onto the camera sides exactly
   (Rᵀ B = A), so R d_k = (I + E) D_k and the pose reproduces the object points to about
   |E| times the object's size; a defect above :data:`ORTHOGONALITY_TOLERANCE` means λ that
   eq. 12 fixes poorly or a near-degenerate object triangle (B⁻¹ large) — then the triad of
   step 6 is used instead;
5. projection centre: eq. 16 averaged over the three points, X0 = X̄ − R p̄ (generated
   ``mean_centre``); on the Cayley route eq. 1 is solved for X0 at each point and the three
   estimates averaged. Their disagreement is the backward error: the angle at which the pose
   reprojects point i is at most |X0_i − X0| / |λ_i v_i| (:func:`_backward`);
6. **backward-stable rotation** where the primary route is ill-conditioned: for known λ eq. 6
   alone fixes R: X_i − X_j = R(λ_i v_i − λ_j v_j) says the object triangle and the
   camera-frame triangle λ_i v_i are congruent, and R maps an orthonormal frame of one onto
   the same frame of the other (:func:`_triad`; side 12, the height of point 3 over it,
   their cross product; orthogonal by construction). A candidate whose backward error stays
   above :data:`BACKWARD_LIMIT` is rejected — never a silently bad pose (near-degenerate
   slivers: side lengths satisfying eq. 12 to rounding fix the height of a sliver triangle
   only to √ε, so such λ can be rejected);

The paper's route (``ROTATION = "cayley"``, numpy backend only; notebook 06 compares the two):
the normal equations of eq. 13 solved for the Cayley parameters (a, b, c),
R = (I − S)⁻¹(I + S). **180° remedy**: (a, b, c) = tan(θ/2)·n is ill-conditioned as the
rotation angle θ → 180° (the normal matrix becomes singular along the axis). For each of
the four sign matrices Q ∈ {I, diag(1,−1,−1), diag(−1,1,−1), diag(−1,−1,1)} the object
frame X ↦ Q X is an exact change of coordinates with rotation Q R. Since Σ_k Q_k = 0,
Σ_k trace(Q_k R) = 0, so some Q_k R has trace ≥ 0, i.e. angle ≤ 120° and
|(a, b, c)| ≤ tan 60° = √3. From the first solve (Q = I): trace(Q_k R) = −1 + 4 s_k²/(1+|s|²)
for the Cayley vector s, so when |s|² > 3 the object frame is re-solved with Q_k,
k = argmax |s_k|. Where the first normal matrix is (nearly) singular — κ = 27 det N/(tr N)³
below :data:`KAPPA_LIMIT`, or a non-finite solve; at an exact half turn s itself is then
meaningless — all three Q_k are solved and the best-conditioned is kept. R = Q_k R' and
X0 = Q_k X0' are undone exactly (sign flips). The normal matrix squares the conditioning of
the rotation problem, so where the backward error exceeds :data:`BACKWARD_TOLERANCE` the
triad of step 6 is tried and kept if its backward error is smaller.

7. condition (:func:`p3p` only): ``Pose.condition`` = 1/σ_min(J), J the 6×6 Jacobian of the
   six image tangents (x/z, y/z) with respect to a rotation increment (rad) and the centre
   increment in units of the mean range, at the solution (:func:`condition`, from the
   generated collinearity kernel of eq. 1). It is infinite on the danger cylinder (a double
   root of eq. 12) and for collinear points; relative image errors η move the pose by about
   ``condition · η`` (first order).

Where the back-substitution of λ2 fails (0/0: two solutions share the root v, e.g. points at
equal depth) or is ill-conditioned (two roots v closer than :data:`TWIN`, relative: a
near-double root), both positive roots of eq. 12 for (1, 2) become candidates (at a
near-double root: the back-substituted λ2 and the root farther from it). A *finite*
negative λ2 that satisfies eq. 12 is a real solution of eq. 12 behind the camera and is
dropped at once (restarting it from eq. 12 for (1, 2) would cost up to
:data:`EXTRA_NEWTON_STEPS` Newton steps and find nothing new). Two solutions close to one
double root can both be missed from these starts (Newton reaches one of them twice): every
converged near candidate also gives a start at the second root along the null direction of
the λ-Jacobian (:func:`_second_root`). Solutions are
those with every λ_i > 0; duplicates (a double root found twice) are removed.
Order: increasing λ1 (the scale factor of the first point, i.e. its distance along the ray
divided by |v_1|).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import _validation, compiled
from resection._generated import kernels as k
from resection._validation import finite_array, real_array
from resection.classical import collinearity
from resection.pose import Pose
from resection.quartic import quartic_roots

Array = NDArray[np.float64]

NEWTON_STEPS = 1
#: Further Newton steps, only for candidates whose relative residual of eq. 12 is still above
#: CONVERGED_TOLERANCE (near a double root Newton converges linearly, and a small residual
#: hides a large error: the residual is quadratic in the error there).
EXTRA_NEWTON_STEPS = 20
CONVERGED_TOLERANCE = 1e-13
#: Near a double root (twin roots, see :data:`TWIN`) a candidate is converged only when, in
#: addition, the Newton step is below this relative to λ (1-norms).
STEP_TOLERANCE = 1e-14
#: A candidate is a solution only if its relative residual of eq. 12 is below this.
RESIDUAL_TOLERANCE = 1e-8
#: Away from a double root, a candidate whose last mandatory Newton step is below this
#: relative to λ (1-norms) is converged without a residual test: Newton converges
#: quadratically there, so the error after the step is of the order of its square.
ACCEPT_STEP_TOLERANCE = 1e-9
#: Rotation route: "alignment" (eq. 6 aligned, :mod:`derivations.alignment`; the C solver's
#: route) or "cayley" (the paper's eqs. 13–15 with the 180° remedy; numpy backend only).
ROTATION = "alignment"
ROTATIONS = ("alignment", "cayley")
#: An aligned R whose orthogonality defect Σ_{i≤j} |(R Rᵀ − I)_ij| exceeds this is replaced by the
#: triad of eq. 6 (:func:`_triad`), kept only if its backward error is below BACKWARD_LIMIT.
ORTHOGONALITY_TOLERANCE = 1e-12
#: Cayley route: backward error (rad, see :func:`_backward`) above which the rotation of
#: eq. 13 is replaced by the triad of eq. 6 (:func:`_triad`) where that agrees better.
BACKWARD_TOLERANCE = 1e-12
#: A candidate whose backward error stays above this (rad) is rejected: every returned pose
#: reprojects onto the input (the rest is the input's own rounding at large offsets).
BACKWARD_LIMIT = 1e-10
DUPLICATE_TOLERANCE = 1e-9
#: λ_min / λ_max below which a point counts as AT the projection centre (not imaged).
MIN_SCALE_RATIO = 1e-7
#: Roots v of the eliminant closer than this (relative) count as a near-double root.
TWIN = 1e-4
#: Rays closer than this angle (rad, 16 ulps) are numerically parallel: p3p rejects them.
PARALLEL = 16 * np.finfo(float).eps
#: Cayley route: |(a, b, c)|² above which the object frame is re-solved (angle > 120°).
CAYLEY_LIMIT = 3.0
#: Cayley route: switch for the 180° remedy (off only to demonstrate what it fixes).
HALF_TURN_REMEDY = True
#: κ = 27 det N / (tr N)³ of the normal matrix below which all three Q_k frames are tried and
#: the best-conditioned one is kept.
KAPPA_LIMIT = 1e-6
#: N counts as vanishing (κ := 0) where tr N ≤ VANISHING · (d12 + d23 + d31): in a frame where
#: Q R is a half turn about the normal of the image-vector plane, all w_ij vanish.
VANISHING = 1e-6
#: Sign matrices Q_1..Q_3 (diagonals); Q_0 = I.
SIGNS = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])

PAIRS = ((0, 1), (1, 2), (2, 0))  # eq. 7: (1,2), (2,3), (3,1)
FB = k.FALLBACK_INDEX  # the scale factor with a fallback (see _better_fallback)


@dataclass(frozen=True)
class P3PBatch:
    """Result of :func:`p3p_batch` for N problems (up to four solutions each).

    ``rotation`` (N, 4, 3, 3), ``centre`` (N, 4, 3), ``scales`` (N, 4, 3), ``valid`` (N, 4).
    Valid solutions come first in each row, by increasing λ1; invalid slots hold zeros.
    """

    rotation: Array
    centre: Array
    scales: Array
    valid: NDArray[np.bool_]

    @property
    def count(self) -> NDArray[np.int64]:
        """Number of valid solutions per problem."""
        return self.valid.sum(axis=1)


# ------------------------------------------------------------------------------- validation


def _per_problem(value: ArrayLike, name: str, n: int, tail: tuple[int, ...]) -> Array:
    arr = real_array(value, name)
    if arr.shape == tail:
        arr = np.broadcast_to(arr, (n, *tail))
    return finite_array(arr, name, (n, *tail))


# ---------------------------------------------------------------------------------- solver


#: Candidate slots per problem: four quartic roots (0–3), a second candidate for each where the
#: back-substitution's fallback has two positive roots (4–7), and the second-root start of each
#: converged near candidate (8–15).
SLOTS = 16

#: Problems per vectorised block (keeps the temporaries in cache).
BLOCK = 4096


def _solve(image: Array, objects: Array, z: Array) -> P3PBatch:
    """Solve in blocks of :data:`BLOCK` problems (see :func:`_solve_block`)."""
    if ROTATION not in ROTATIONS:
        raise ValueError(f"ROTATION: {ROTATION!r} is not one of {ROTATIONS}")
    n = image.shape[0]
    out = P3PBatch(
        np.zeros((n, 4, 3, 3)),
        np.zeros((n, 4, 3)),
        np.zeros((n, 4, 3)),
        np.zeros((n, 4), dtype=bool),
    )
    for i in range(0, n, BLOCK):
        j = min(i + BLOCK, n)
        _solve_block(
            image[i:j],
            objects[i:j],
            z[i:j],
            P3PBatch(out.rotation[i:j], out.centre[i:j], out.scales[i:j], out.valid[i:j]),
        )
    return out


def _all_finite(*arrays: Array) -> NDArray[np.bool_]:
    ok = np.isfinite(arrays[0])
    for a in arrays[1:]:
        ok &= np.isfinite(a)
    return ok


def residual(gs: list[Array], l1: Array, l2: Array, l3: Array) -> Array:
    """Largest relative residual |F_ij| / d_ij of eq. 12 (gs: Gram entries and distances)."""
    f12, f23, f31 = k.scale_residual(*gs, l1, l2, l3)
    return np.maximum(np.maximum(np.abs(f12) / gs[6], np.abs(f23) / gs[7]), np.abs(f31) / gs[8])


def _better_fallback(gs: list[Array], lams: list[Array], res: Array) -> tuple[Array, Array]:
    """The fallback factor λ_k (k = ``FALLBACK_INDEX``) from λ1 by eq. 12, where that helps.

    The eliminant's back-substitution takes λ_k from a linear equation whose coefficient can
    vanish at the root (Grunert's singularity); eq. 12 for the pair (1, k) gives it from λ1
    as a quadratic instead. Returns (λ_k, residual) per entry: the positive root with the
    smaller residual if that is below ``res``, else the given λ_k and ``res``.
    """
    mid, rad2 = k.fallback_scale(*gs, lams[0])
    root = np.sqrt(np.maximum(rad2, 0.0))
    best = lams[FB]
    for cand in (mid - root, mid + root):
        trial = list(lams)
        trial[FB] = cand
        r_b = residual(gs, *trial)
        better = (r_b < res) & (cand > 0)  # only a positive scale factor is physical
        best = np.where(better, cand, best)
        res = np.where(better, r_b, res)
    return best, res


def _second_root(gs: list[Array], lams: list[Array]) -> tuple[list[Array], Array]:
    """Start for a second solution of eq. 12 near the solution λ, and where it exists.

    F is quadratic: F(λ + δ) = F(λ) + J δ + Q(δ), Q(δ) = F(δ) + d (the quadratic part), so the
    columns of J are (F(λ + h e_k) − F(λ) − Q(h e_k)) / h, all from the generated residual
    kernel. A second solution λ + δ has J δ + Q(δ) = 0; near a double root J is nearly
    singular and δ ≈ t n along its null direction n (a cross product of two rows of J, the pair
    with the largest one) with t = −uᵀJn / uᵀQ(n), u the left null direction (columns).
    """
    h = np.abs(lams[0]) + np.abs(lams[1]) + np.abs(lams[2])
    g0 = [*gs[:6], *(np.zeros_like(v) for v in gs[6:9])]  # d = 0: the quadratic part Q

    def q(vec):
        return np.stack(k.scale_residual(*g0, *vec), axis=-1)

    base = np.stack(k.scale_residual(*gs, *lams), axis=-1)
    cols = []
    for c in range(3):
        step = [v + (h if i == c else 0.0) for i, v in enumerate(lams)]
        e = [h if i == c else np.zeros_like(h) for i in range(3)]
        cols.append((np.stack(k.scale_residual(*gs, *step), axis=-1) - base - q(e)) / h[:, None])
    jac = np.stack(cols, axis=-1)  # (m, 3, 3): rows F_ij, columns λ_k

    def null(rows):  # (m, 3, 3) → the largest cross product of two of the three rows, unit
        cands = np.stack([np.cross(rows[:, a], rows[:, b]) for a, b in ((0, 1), (1, 2), (2, 0))], 1)
        size = np.linalg.norm(cands, axis=-1)
        best = np.take_along_axis(cands, size.argmax(axis=1)[:, None, None], 1)[:, 0]
        return best / np.maximum(size.max(axis=1), np.finfo(float).tiny)[:, None]

    n_vec = null(jac)
    u_vec = null(np.swapaxes(jac, 1, 2))
    jn = np.einsum("mi,mij,mj->m", u_vec, jac, n_vec)
    qn = np.einsum("mi,mi->m", u_vec, q(list(n_vec.T)))
    with np.errstate(all="ignore"):
        t = -jn / qn
    start = [v + t * n_vec[:, i] for i, v in enumerate(lams)]
    ok = np.isfinite(t) & (t != 0) & _all_finite(*start)
    return [np.where(ok, v, 1.0) for v in start], ok


def _negligible(
    step: tuple[Array, ...], lams: tuple[Array, ...] | list[Array], tol: float = STEP_TOLERANCE
) -> Array:
    """Newton steps below ``tol`` relative to λ (1-norms, as in C)."""
    size = np.abs(lams[0]) + np.abs(lams[1]) + np.abs(lams[2])
    return np.abs(step[0]) + np.abs(step[1]) + np.abs(step[2]) <= tol * size


def _backward(cen: list[Array], ranges: list[Array]) -> tuple[list[Array], Array]:
    """Mean centre and backward error: max_i |X0_i − X0| / |λ_i v_i| (rad), an upper bound of
    the angle at which the pose (R, mean X0) reprojects point i (eq. 16 per point)."""
    mean = [(cen[c] + cen[3 + c] + cen[6 + c]) * (1.0 / 3.0) for c in range(3)]  # (as in C)
    err = np.zeros_like(mean[0])
    for i in range(3):
        d = [cen[3 * i + c] - mean[c] for c in range(3)]
        err = np.maximum(err, np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / ranges[i])
    return mean, err


def _orthonormalise(r: list[Array]) -> tuple[list[Array], Array]:
    """One Newton–Schulz step towards the nearest rotation, R ← R − E R / 2 with
    E = R Rᵀ − I (the defect becomes O(E²), i.e. rounding), and the defect
    Σ_{i≤j} |E_ij| of the R given (NaN where R is not finite). R row-major as 9 arrays, as in C."""
    e = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for c in range(i, 3):
            g = r[3 * i] * r[3 * c] + r[3 * i + 1] * r[3 * c + 1] + r[3 * i + 2] * r[3 * c + 2]
            e[i][c] = e[c][i] = g - (1.0 if i == c else 0.0)
    out = [
        r[3 * i + c] - 0.5 * (e[i][0] * r[c] + e[i][1] * r[3 + c] + e[i][2] * r[6 + c])
        for i in range(3)
        for c in range(3)
    ]
    defect = (
        np.abs(e[0][0]) + np.abs(e[1][1]) + np.abs(e[2][2])
        + np.abs(e[0][1]) + np.abs(e[0][2]) + np.abs(e[1][2])
    )  # fmt: skip
    return out, defect


def _unit(v: list[Array]) -> list[Array]:
    norm = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return [c / norm for c in v]


def _cross(a: list[Array], b: list[Array]) -> list[Array]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _triad(obj: Array, im: list[Array], lam: tuple[Array, Array, Array]):
    """R and the per-point centres for known λ from eq. 6, without the normal equations.

    Eq. 6: X_i − X_j = R (λ_i v_i − λ_j v_j). The object triangle and the camera-frame
    triangle p_i = λ_i v_i are congruent, and R maps the orthonormal frame built from two of
    its sides (e1 ∥ side 12, e2 ∥ the height of point 3 over it, Gram–Schmidt twice so that
    it stays orthogonal to rounding even for a sliver, e3 = e1 × e2) of one onto the other:
    R = Σ_k E_k e_kᵀ. Backward stable: the poorly determined rotation about a near-degenerate
    side moves the points only by rounding, unlike the squared conditioning of eq. 13.
    Returns (R row-major as 9 arrays, centres X_i − λ_i R v_i as 9 arrays); obj (m, 3, 3).
    """
    p = [[lam[i] * im[2 * i], lam[i] * im[2 * i + 1], -lam[i]] for i in range(3)]
    x = [[obj[:, i, c] for c in range(3)] for i in range(3)]

    def frame(pts):
        e1 = _unit([pts[0][c] - pts[1][c] for c in range(3)])
        h = [pts[2][c] - pts[0][c] for c in range(3)]
        for _ in range(2):  # the height of point 3 over side 12; twice: orthogonal to rounding
            t = h[0] * e1[0] + h[1] * e1[1] + h[2] * e1[2]
            h = [h[c] - t * e1[c] for c in range(3)]
        e2 = _unit(h)
        return e1, e2, _cross(e1, e2)

    big, small = frame(x), frame(p)
    r = [
        big[0][row] * small[0][col] + big[1][row] * small[1][col] + big[2][row] * small[2][col]
        for row in range(3)
        for col in range(3)
    ]
    return r, _centres(obj, im, lam, r)


def _centres(obj: Array, im: list[Array], lam: tuple[Array, ...], r: list[Array]) -> list[Array]:
    """Per-point centres X0_i = X_i − λ_i R v_i of eq. 16 (9 arrays, the generated kernel)."""
    pts = [obj[:, i, c] for i in range(3) for c in range(3)]
    return list(k.point_centres(*r, *lam, *im, np.ones_like(lam[0]), *pts))


def _solve_block(image: Array, objects: Array, z: Array, out: P3PBatch) -> None:
    """Core solver on validated arrays, written into ``out`` (zeros on entry).

    image (N,3,2) reduced image coordinates, objects (N,3,3), z (N,).
    """
    n = image.shape[0]
    with np.errstate(all="ignore"):  # (overflowing rows are caught by ok_problem)
        inv_z = 1.0 / z  # one reciprocal, as in C
        img = image * inv_z[:, None, None]  # image vectors (x/z, y/z, −1): z = 1 below
        # each third first, as in C: no overflow at 1e308
        centroid = (objects * (1.0 / 3.0)).sum(axis=1)
        centred = objects - centroid[:, None]
        # unit largest offset (no squares: none overflow at 1e200 or underflow at 1e-200)
        scale = np.abs(centred).max(axis=(1, 2))
        ok_problem = (scale > 0) & np.isfinite(scale)
        scale = np.where(ok_problem, scale, 1.0)
        obj = centred * (1.0 / scale)[:, None, None]  # one reciprocal, as in C
        # per-candidate columns are gathered once from these (component arrays, no stacking)
        im_cols = [img[:, i, c] for i in range(3) for c in range(2)]
        diff_cols = [obj[:, i, c] - obj[:, j, c] for i, j in PAIRS for c in range(3)]  # eq. 7
    one = np.ones(n)

    with np.errstate(all="ignore"):
        gd = k.scale_system(*im_cols, one, *diff_cols)
        u, ok = quartic_roots(*k.eliminant(*gd))
        ok &= (u > 0) & ok_problem[:, None]
        # near-double roots (two solutions sharing v, e.g. λ1 = λ3): the linear
        # back-substitution of the fallback factor is 0/0 there; treated as failed below
        du = np.abs(u[:, :, None] - u[:, None, :])
        twin = (du <= TWIN * np.abs(u)[:, :, None]) & ok[:, None, :] & ~np.eye(4, dtype=bool)
        twin = twin.any(axis=-1) & ok
        prob, slot = np.nonzero(ok)
        g = [v[prob] for v in gd]
        lams = list(k.back_substitution(*g, u[prob, slot]))
        other = 3 - FB  # the factor given by the root itself (with λ1)
        alive = _all_finite(lams[0], lams[other]) & (lams[0] > 0) & (lams[other] > 0)
        lams[0], lams[other] = (np.where(alive, lams[i], 1.0) for i in (0, other))
        # a negative factor that satisfies eq. 12 is a real but non-physical solution: dropped
        # (the fallback below would restart Newton from a point that is no solution)
        neg = np.nonzero(alive & np.isfinite(lams[FB]) & ~(lams[FB] > 0) & ~twin[prob, slot])[0]
        if neg.size:
            solved = residual([v[neg] for v in g], *(v[neg] for v in lams)) <= RESIDUAL_TOLERANCE
            alive[neg[solved]] = False
        bad = np.nonzero((~(np.isfinite(lams[FB]) & (lams[FB] > 0)) | twin[prob, slot]) & alive)[0]
        if bad.size:
            # the back-substitution failed (0/0 where two solutions share the root, e.g. two
            # points at equal depth): λ_k from eq. 12 for its pair with λ1, and when both roots
            # are positive, both become candidates (the second in slot + 4)
            gb = [v[bad] for v in g]
            mid, rad2 = k.fallback_scale(*gb, lams[0][bad])
            root = np.sqrt(np.maximum(rad2, 0.0))
            lo, hi = mid - root, mid + root
            lams[FB] = lams[FB].copy()
            cur = lams[FB][bad]
            failed = ~(np.isfinite(cur) & (cur > 0))
            # a failed back-substitution is replaced; at a near-double root it is kept and
            # the root farther from it is added
            lams[FB][bad] = np.where(failed, np.where(lo > 0, lo, hi), cur)
            far = np.where(np.abs(hi - cur) >= np.abs(lo - cur), hi, lo)
            value = np.where(failed, hi, far)
            pick = np.where(failed, (lo > 0) & (hi > 0), value > 0) & (root > 0)
            two = bad[pick]
            if two.size:
                prob = np.concatenate([prob, prob[two]])
                slot = np.concatenate([slot, slot[two] + 4])
                g = [np.concatenate([v, v[two]]) for v in g]
                extra = [v[two].copy() for v in lams]
                extra[FB] = value[pick]
                lams = [np.concatenate([v, e]) for v, e in zip(lams, extra, strict=True)]
                alive = np.concatenate([alive, alive[two]])

        def polish(g, l1, l2, l3, near, alive):
            """Newton on eq. 12 from (l1, l2, l3): (λ1, λ2, λ3, residual; 0 if accepted)."""
            start = (l1, l2, l3)
            settled = ~near
            for _ in range(NEWTON_STEPS):
                s1, s2, s3 = k.newton_step(*g, l1, l2, l3)
                fine = _all_finite(s1, s2, s3)
                l1, l2, l3 = (np.where(fine, v - dv, v) for v, dv in ((l1, s1), (l2, s2), (l3, s3)))
                settled = ~near | _negligible((s1, s2, s3), (l1, l2, l3))
            # away from a double root a negligible last step means converged (quadratic
            # convergence; see ACCEPT_STEP_TOLERANCE): no residual test, as in C
            accepted = ~near & _negligible((s1, s2, s3), (l1, l2, l3), ACCEPT_STEP_TOLERANCE)

            res = residual(g, l1, l2, l3)
            slow = np.nonzero(alive & ~accepted & ~((res <= CONVERGED_TOLERANCE) & settled))[0]
            if slow.size:  # poor starts, near-double roots: more steps for those only
                gs = [v[slow] for v in g]
                s_l = [l1[slow], l2[slow], l3[slow]]
                r_s = res[slow]
                # the back-substitution of the fallback factor λ_k is ill-conditioned where its
                # denominator vanishes: restart from the other two start values and the better
                # root λ_k of eq. 12 for its pair with λ1, if that is better
                b = [v[slow] for v in start]
                b[FB] = s_l[FB]
                b[FB], r_b = _better_fallback(gs, b, r_s)
                better = r_b < r_s
                s_l = [np.where(better, new, old) for new, old in zip(b, s_l, strict=True)]
                r_s = np.where(better, r_b, r_s)
                near_s, set_s = near[slow], settled[slow]
                act = np.arange(slow.size)  # the active set shrinks as candidates converge
                for _ in range(EXTRA_NEWTON_STEPS):
                    act = act[~((r_s[act] <= CONVERGED_TOLERANCE) & set_s[act])]
                    if act.size == 0:
                        break
                    ga = [v[act] for v in gs]
                    la = [v[act] for v in s_l]
                    s1, s2, s3 = k.newton_step(*ga, *la)
                    fine = _all_finite(s1, s2, s3)
                    la = [np.where(fine, v - dv, v) for v, dv in zip(la, (s1, s2, s3), strict=True)]
                    for v, nv in zip(s_l, la, strict=True):
                        v[act] = nv
                    set_s[act] = ~near_s[act] | _negligible((s1, s2, s3), la)
                    r_s[act] = residual(ga, *la)
                l1[slow], l2[slow], l3[slow] = s_l
                res[slow] = r_s
            return l1, l2, l3, np.where(accepted, 0.0, res)

        def physical(l1, l2, l3, res, alive):
            """Converged, finite, positive, and no object point (nearly) at the centre."""
            alive = alive & (res <= RESIDUAL_TOLERANCE)
            alive &= _all_finite(l1, l2, l3) & (l1 > 0) & (l2 > 0) & (l3 > 0)
            # an object point (nearly) at the projection centre is not imaged: not a solution
            return alive & (
                np.minimum(np.minimum(l1, l2), l3)
                > MIN_SCALE_RATIO * np.maximum(np.maximum(l1, l2), l3)
            )

        l1, l2, l3 = lams
        # near a double root (twin roots, and the second candidates of the fallback) a small
        # residual hides a large error, the residual being quadratic in it there: such
        # candidates are converged only once the Newton step is negligible as well
        near = (slot >= 4) | twin[prob, slot % 4]  # (slot + 4: a fallback's second root)
        l1, l2, l3, res = polish(g, l1, l2, l3, near, alive)
        alive = physical(l1, l2, l3, res, alive)
        # two solutions close to one double root (their λ differ by ~√ε of the root) can both
        # be missed by Newton from the twin starts, which then reach one of them twice: from a
        # converged near candidate also start at the second root along J's null direction
        # (see _second_root), slot + 8; duplicates are removed at the end
        mir = np.nonzero(alive & near)[0]
        if mir.size:
            gm = [v[mir] for v in g]
            lm, ok_m = _second_root(gm, [l1[mir], l2[mir], l3[mir]])
            m1, m2, m3, res_m = polish(gm, *lm, np.ones(mir.size, bool), ok_m)
            ok_m = physical(m1, m2, m3, res_m, ok_m)
            prob, slot = np.concatenate([prob, prob[mir]]), np.concatenate([slot, slot[mir] + 8])
            l1, l2, l3 = (np.concatenate(pair) for pair in ((l1, m1), (l2, m2), (l3, m3)))
            alive = np.concatenate([alive, ok_m])
        # only the surviving candidates go on to the rotation
        keep = np.nonzero(alive)[0]
        prob, slot, l1, l2, l3 = prob[keep], slot[keep], l1[keep], l2[keep], l3[keep]
        m = keep.size
        alive = np.ones(m, dtype=bool)

        im = [v[prob] for v in im_cols]
        dc = [v[prob] for v in diff_cols]
        onem = np.ones(m)

        if ROTATION == "alignment":
            # R and X0 by aligning the triangles of eq. 6 (derivations.alignment): B⁻¹ of the
            # object sides D1 = X12, D2 = X31 and the mean object point once per problem
            dual = k.object_dual_basis(*diff_cols[0:3], *diff_cols[6:9])
            omean = [
                (obj[:, 0, c_] + obj[:, 1, c_] + obj[:, 2, c_]) * (1.0 / 3.0) for c_ in range(3)
            ]
            r = list(k.alignment(*(v[prob] for v in dual), l1, l2, l3, *im, onem))
            r, defect = _orthonormalise(r)
            mean = list(k.mean_centre(*r, *(v[prob] for v in omean), l1, l2, l3, *im, onem))
            # Rᵀ maps the object sides onto the camera sides exactly, so R d_k = (I + E) D_k:
            # a large defect E means λ that eq. 12 fixes poorly or a near-degenerate object
            # triangle; one step does not make such an R a rotation, and its centres agree
            # whether it is one or not: the triad of eq. 6 instead (orthogonal by
            # construction), kept only if it reprojects (_backward)
            fix = np.nonzero(~(defect <= ORTHOGONALITY_TOLERANCE))[0]
            if fix.size:
                o_f, im_f = obj[prob[fix]], [v[fix] for v in im]
                lam_f = (l1[fix], l2[fix], l3[fix])
                ranges = [
                    lam_f[i] * np.sqrt(im_f[2 * i] ** 2 + im_f[2 * i + 1] ** 2 + 1.0)
                    for i in range(3)
                ]
                r_t, cen_t = _triad(o_f, im_f, lam_f)
                mean_t, dev_t = _backward(cen_t, ranges)
                for old, new in zip(r + mean, r_t + mean_t, strict=True):
                    old[fix] = new
                alive[fix] &= dev_t <= BACKWARD_LIMIT
        else:  # the paper's route, eqs. 13–15, with the 180° remedy
            dsum = (gd[6] + gd[7] + gd[8])[prob]  # data scale of N (sum of squared distances)

            def cayley(q1, q2, q3, rows=None):
                sel = (lambda v: v) if rows is None else (lambda v: v[rows])
                flipped = [sel(d) * q for d, q in zip(dc, (q1, q2, q3) * 3, strict=True)]
                lam = (sel(l1), sel(l2), sel(l3))
                nm = k.normal_equations(*map(sel, im), sel(onem), *flipped, *lam)
                a_, b_, c_, det = k.cayley_parameters(*nm)
                # conditioning: κ = 27 det N / (tr N)³ ∈ [0, 1], and 0 where N itself vanishes
                # relative to the data scale (then κ is rounding noise)
                tr = nm[0] + nm[3] + nm[5]
                kappa = np.where(tr > VANISHING * sel(dsum), 27.0 * det / (tr * tr * tr), 0.0)
                return a_, b_, c_, kappa

            a, b, c, kappa = cayley(1.0, 1.0, 1.0)  # first solve in the given object frame
            lost = (~(kappa >= KAPPA_LIMIT) | ~_all_finite(a, b, c)) & HALF_TURN_REMEDY
            redo = ~(a * a + b * b + c * c <= CAYLEY_LIMIT) & ~lost & HALF_TURN_REMEDY
            aa, bb, cc = np.abs(a), np.abs(b), np.abs(c)
            which = np.where(
                redo, np.where((aa >= bb) & (aa >= cc), 1, np.where(bb >= cc, 2, 3)), 0
            )
            if np.any(redo):  # 180° remedy: re-solve those in the frame Q_k X
                ri = np.nonzero(redo)[0]
                q = SIGNS[which[ri]]
                ar, br, cr, _ = cayley(q[:, 0], q[:, 1], q[:, 2], rows=ri)
                a, b, c = a.copy(), b.copy(), c.copy()
                a[ri], b[ri], c[ri] = ar, br, cr
            if np.any(lost):  # (nearly) singular normal matrix: every Q_k, best-conditioned wins
                li = np.nonzero(lost)[0]
                best = np.full(li.size, -1.0)
                al, bl, cl, wl = a[li], b[li], c[li], which[li]
                for kk in (1, 2, 3):
                    ak, bk, ck, kap = cayley(*SIGNS[kk], rows=li)
                    better = (kap > best) & _all_finite(ak, bk, ck)
                    best = np.where(better, kap, best)
                    al, bl, cl = (
                        np.where(better, n_, o_) for n_, o_ in ((ak, al), (bk, bl), (ck, cl))
                    )
                    wl = np.where(better, kk, wl)
                a, b, c, which = a.copy(), b.copy(), c.copy(), which.copy()
                a[li], b[li], c[li], which[li] = al, bl, cl, wl
            fin = _all_finite(a, b, c)
            alive &= fin
            a, b, c = (np.where(fin, v, 0.0) for v in (a, b, c))
            q = SIGNS[which]
            # R' and the per-point centres in the frame Q X (eq. 16), then undone:
            # R = Q R', X0 = Q X0'
            pts = [obj[prob, i, c_] * q[:, c_] for i in range(3) for c_ in range(3)]
            po = k.pose(a, b, c, l1, l2, l3, *pts, *im, onem)
            r = [po[3 * row + col] * q[:, row] for row in range(3) for col in range(3)]
            cen = [po[9 + 3 * i + c_] * q[:, c_] for i in range(3) for c_ in range(3)]
            ranges = [
                lam * np.sqrt(im[2 * i] ** 2 + im[2 * i + 1] ** 2 + 1.0)
                for i, lam in enumerate((l1, l2, l3))
            ]  # |λ_i v_i|
            mean, dev = _backward(cen, ranges)
            # backward-error check: for an exact pose the three per-point centres of eq. 16 agree
            # to rounding; where they do not (ill-conditioned normal matrix of eq. 13, e.g.
            # near-collinear points), R is re-derived from eq. 6 by the triad (see _triad)
            fix = np.nonzero(~(dev <= BACKWARD_TOLERANCE) & alive)[0]
            if fix.size:
                r_t, cen_t = _triad(
                    obj[prob[fix]], [v[fix] for v in im], (l1[fix], l2[fix], l3[fix])
                )
                mean_t, dev_t = _backward(cen_t, [v[fix] for v in ranges])
                better = dev_t < dev[fix]
                rows = fix[better]
                for old, new in zip(r + mean, r_t + mean_t, strict=True):
                    old[rows] = new[better]
                dev[rows] = dev_t[better]
            alive &= dev <= BACKWARD_LIMIT
        alive &= _all_finite(*r, *mean)

    # scatter: scale factors per slot, duplicates removed, then rank by λ1 (stable in slot)
    p, sl = prob[alive], slot[alive]
    factor = scale[p] * inv_z[p]  # (as in C: λ · (scale · 1/z))
    lam_norm = np.stack([l1[alive], l2[alive], l3[alive]], axis=-1)  # normalised: no overflow
    lam_out = lam_norm * factor[:, None]
    lam_slots = np.zeros((n, SLOTS, 3))
    lam_slots[p, sl] = lam_norm
    valid_all = np.zeros((n, SLOTS), dtype=bool)
    valid_all[p, sl] = True
    # the occupied slots of each problem first, in slot order (stable): the pairwise stages
    # below then cost (most occupied)², not SLOTS²
    order = np.argsort(~valid_all, axis=1, kind="stable")
    slots = max(int(valid_all.sum(axis=1).max(initial=0)), 1)
    order = order[:, :slots]
    rows = np.arange(n)[:, None]
    lam_slots, valid = lam_slots[rows, order], valid_all[rows, order]
    multi = np.nonzero(valid.sum(axis=1) >= 2)[0]  # only there can duplicates occur
    if multi.size:
        ls, vm = lam_slots[multi], valid[multi]
        size2 = np.sum(ls * ls, axis=-1)
        diff = ls[:, :, None, :] - ls[:, None, :, :]
        gap2 = np.sum(diff * diff, axis=-1)  # (m, slots, slots)
        # |gap|² ≤ 2 tol² (|λ|² + |λ'|²): the relative test without square roots (as in C)
        same = gap2 <= 2.0 * DUPLICATE_TOLERANCE**2 * (size2[:, :, None] + size2[:, None, :])
        for i in range(slots - 1):  # slot j goes if it repeats an earlier slot that stays
            vm[:, i + 1 :] &= ~(same[:, i, i + 1 :] & vm[:, i : i + 1])
        valid[multi] = vm
    key = np.where(valid, lam_slots[..., 0], np.inf)
    idx = np.arange(slots)
    before = (key[:, None, :] < key[:, :, None]) | (
        (key[:, None, :] == key[:, :, None]) & (idx[None, :] < idx[:, None])
    )
    # back to slot numbering: rank (position among the problem's solutions) and validity
    rank = np.zeros((n, SLOTS), dtype=np.int64)
    rank[rows, order] = before.sum(axis=-1)
    valid_all[rows, order] = valid
    valid = valid_all
    keep = valid[p, sl] & (rank[p, sl] < 4)  # P3P has at most four solutions
    p, rk = p[keep], rank[p[keep], sl[keep]]
    sel = np.nonzero(alive)[0][keep]
    out.rotation[p, rk] = np.stack([v[sel] for v in r], axis=-1).reshape(-1, 3, 3)
    out.centre[p, rk] = centroid[p] + scale[p, None] * np.stack([v[sel] for v in mean], axis=-1)
    out.scales[p, rk] = lam_out[keep]
    out.valid[p, rk] = True


# ------------------------------------------------------------------------------------- API

#: Solver backends: the generated C solver compiled at install time (:mod:`resection.compiled`)
#: or the generated numpy kernels with the driver above; "auto" takes the compiled one where
#: it is available. Both run the same algorithm (tests/test_compiled.py compares them).
BACKENDS = ("auto", "compiled", "numpy")


def resolve_backend(name: str = "auto") -> str:
    """The backend ``name`` resolves to ("compiled" or "numpy").

    ``ValueError`` for an unknown name; ``RuntimeError`` (with the reason) where "compiled"
    is asked for but not available (no C compiler at install, or a stale build).
    """
    if name not in BACKENDS:
        raise ValueError(f"backend: must be one of {', '.join(BACKENDS)}, not {name!r}")
    if name == "numpy":
        return "numpy"
    if compiled.available():
        return "compiled"
    if name == "compiled":
        raise RuntimeError(f"backend: the compiled solver is not available: {compiled.reason()}")
    return "numpy"


def _solve_with(name: str, image: Array, objects: Array, z: Array, threads: int = 1) -> P3PBatch:
    """Validated, reduced input solved by the backend ``name`` (see :func:`resolve_backend`)."""
    threads = _validation.threads(threads)
    if resolve_backend(name) == "compiled":
        rotation, centre, valid, scales = compiled.solve_batch(
            image, objects, z, scales=True, threads=threads
        )
        return P3PBatch(rotation, centre, scales, valid)
    if threads > 1:
        raise ValueError("threads: the numpy backend runs in one thread (use the compiled one)")
    return _solve(image, objects, z)


def p3p_batch(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: ArrayLike,
    principal_point: ArrayLike = (0.0, 0.0),
    *,
    backend: str = "auto",
    threads: int = 1,
) -> P3PBatch:
    """Solve N P3P problems at once.

    ``image_points`` (N, 3, 2), ``object_points`` (N, 3, 3), ``camera_constant`` scalar or
    (N,), ``principal_point`` (2,) or (N, 2). Returns a :class:`P3PBatch`. A degenerate
    problem (e.g. coincident object points) simply has no valid solution. ``backend``:
    "auto" (default: the compiled C solver where it is built, else numpy), "compiled" or
    "numpy" (the vectorised generated kernels; the switches of this module, such as
    :data:`ROTATION` and :data:`HALF_TURN_REMEDY`, act on this one only). ``threads`` > 1
    (compiled backend only) splits the batch into that many parts solved in parallel (the C
    loop releases the GIL); the results are the same bit for bit.
    """
    image = finite_array(image_points, "image_points", (None, 3, 2))
    n = image.shape[0]
    objects = finite_array(object_points, "object_points", (n, 3, 3))
    z = _per_problem(camera_constant, "camera_constant", n, ())
    if np.any(z <= 0):
        raise ValueError("camera_constant: must be positive")
    pp = _per_problem(principal_point, "principal_point", n, (2,))
    reduced = image - pp[:, None, :] if pp.any() else image  # (no copy for x0 = y0 = 0)
    res = _solve_with(backend, reduced, objects, z, threads)
    return _validation.screened(res, reduced, objects, z)


def _check_distinct(points: Array, name: str, what: str, z: float = 1.0) -> None:
    """Coincident points; collinear object points and (numerically) parallel rays, both by
    scale-invariant tests (unit vectors: no underflow at 1e-100, no overflow at 1e200).
    Plain floats: for three points numpy's per-call overhead would dominate."""
    p = points.tolist()
    for i, j in PAIRS:
        if p[i] == p[j]:
            raise ValueError(f"{name}: points {i + 1} and {j + 1} coincide")
    if what == "object":
        d = [_unit_floats([a - b for a, b in zip(p[k], p[0], strict=True)]) for k in (1, 2)]
        if _sine(d[0], d[1]) <= 1e-12:
            raise ValueError(f"{name}: the three points are collinear (degenerate P3P)")
    else:  # rays (x, y, −z) closer than PARALLEL rad cannot be told apart in float64
        v = [_unit_floats([x / z, y / z, -1.0]) for x, y in p]
        for i, j in PAIRS:
            if _sine(v[i], v[j]) <= PARALLEL:
                raise ValueError(f"{name}: the rays of points {i + 1} and {j + 1} are parallel")


def _unit_floats(v: list[float]) -> list[float]:
    """v / |v|, pre-scaled by its largest component (no overflow or underflow); v ≠ 0."""
    big = max(abs(t) for t in v)
    v = [t / big for t in v]
    norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) ** 0.5
    return [t / norm for t in v]


def _sine(a: list[float], b: list[float]) -> float:
    """|a × b| for unit vectors a, b (the sine of their angle)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return (c0 * c0 + c1 * c1 + c2 * c2) ** 0.5


def condition(rotation: Array, centre: Array, objects: Array, z: float) -> float:
    """1/σ_min(J) at the pose (R, X0): J (6×6) holds the derivatives of the image tangents
    (x/z, y/z) of the three points with respect to a rotation increment (rad) and the centre
    increment in units of the mean range d (eq. 1, generated collinearity kernel in the
    camera frame, where the ω-φ-κ increments at zero are the rotation increments).

    To first order a relative perturbation η of the data moves the pose by ``condition · η``
    (max |ΔR|, |ΔX0|/d). ``inf`` where J is singular: on the danger cylinder (where two
    solutions merge, a double root of eq. 12) and for collinear object points.
    """
    local = (objects - centre) @ rotation
    local = local / np.abs(local).max()  # J is scale-invariant; no overflow at 1e200
    zero = np.zeros(3)
    _, _, jac = collinearity(local, zero, zero, z)
    d = float(np.mean(np.linalg.norm(local, axis=1)))
    j = jac.reshape(-1, 6) / z
    j[:, :3] *= d
    if not np.all(np.isfinite(j)):
        return float("inf")
    smallest = float(np.linalg.svd(j, compute_uv=False)[-1])
    return 1.0 / smallest if smallest > 0 else float("inf")


def p3p(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: float,
    principal_point: ArrayLike = (0.0, 0.0),
    *,
    backend: str = "auto",
) -> list[Pose]:
    """Every physically valid pose (all λ > 0) of one P3P problem, by increasing λ1.

    ``image_points`` (3, 2) image coordinates, ``object_points`` (3, 3), ``camera_constant``
    z > 0, ``principal_point`` (x0, y0). Convention of eq. 1 (see the module docstring).
    Raises ``ValueError`` naming the argument for bad shapes, non-finite values, z ≤ 0,
    coincident points, numerically parallel rays or collinear object points.
    Each pose carries ``condition`` (:func:`condition`, computed on first access): the pose
    is determined by the data to about ``condition`` × the data's relative precision.
    ``backend`` as in :func:`p3p_batch`.
    """
    image = finite_array(image_points, "image_points", (3, 2))
    objects = finite_array(object_points, "object_points", (3, 3))
    z = finite_array(camera_constant, "camera_constant", ())
    if z <= 0:
        raise ValueError("camera_constant: must be positive")
    pp = finite_array(principal_point, "principal_point", (2,))
    _check_distinct(image - pp, "image_points", "image", float(z))
    _check_distinct(objects, "object_points", "object")
    res = _solve_with(backend, (image - pp)[None], objects[None], z.reshape(1))
    res = _validation.screened(res, (image - pp)[None], objects[None], z.reshape(1), refuse=True)
    _validation.warn_point_at_centre(
        image - pp, objects, z, MIN_SCALE_RATIO, res.scales[0, res.valid[0]]
    )
    # for Pose.condition, computed when asked for: a private copy (finite_array may hand back
    # the caller's own array, which the caller may overwrite before asking)
    kept = objects.copy()
    kept.setflags(write=False)
    return [
        Pose(
            res.rotation[0, j].copy(),
            res.centre[0, j].copy(),
            tuple(float(v) for v in res.scales[0, j]),
            (kept, float(z)),
        )
        for j in range(4)
        if res.valid[0, j]
    ]
