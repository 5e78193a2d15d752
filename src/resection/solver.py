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
4. rotation (``P3POptions.rotation`` = "alignment", the default and the C solver's route):
   eq. 6, X_i − X_j = R(λ_i v_i − λ_j v_j), for two sides and their cross product gives R A = B,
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

The paper's route (``P3POptions(rotation="cayley")``, numpy backend only; notebook 06 compares
the two): the normal equations of eq. 13 solved for the Cayley parameters (a, b, c),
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
the rotation problem, so where the backward error exceeds ``P3POptions.backward_tolerance`` the
triad of step 6 is tried and kept if its backward error is smaller.

7. condition (:func:`p3p` only): ``Pose.condition`` = 1/σ_min(J), J the 6×6 Jacobian of the
   six image tangents (x/z, y/z) with respect to a rotation increment (rad) and the centre
   increment in units of the mean range, at the solution
   (:func:`resection.condition.condition`, from the generated collinearity kernel of eq. 1).
   It is infinite on the danger cylinder (a double root of eq. 12) and for collinear points;
   relative image errors η move the pose by about ``condition · η`` (first order).

The driver runs these as stages, one function each, under the same names as the C driver's:
:func:`_normalise` (1), :func:`_candidates` (2), :func:`_polish` (3), :func:`_rotation` (4–6)
and :func:`_collect` (duplicates removed, solutions ranked, normalisation undone).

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

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import _validation, compiled, compiled_refine, single
from resection._generated import kernels as k
from resection._generated.constants import (  # shared with the C driver
    ACCEPT_STEP_TOLERANCE,
    BACKWARD_LIMIT,
    CONVERGED_TOLERANCE,
    DUPLICATE_TOLERANCE,
    EXTRA_NEWTON_STEPS,
    MIN_SCALE_RATIO,
    NEWTON_STEPS,
    ORTHOGONALITY_TOLERANCE,
    RESIDUAL_TOLERANCE,
    RESOLUTION,
    STEP_TOLERANCE,
    TWIN,
)
from resection._validation import finite_array, real_array
from resection.camera import Camera, solver_input
from resection.options import DEFAULT, P3POptions, resolve
from resection.pose import Pose
from resection.quartic import quartic_roots
from resection.single import PARALLEL

Array = NDArray[np.float64]

#: Cayley route: |(a, b, c)|² above which the object frame is re-solved (angle > 120°).
CAYLEY_LIMIT = 3.0
#: κ = 27 det N / (tr N)³ of the normal matrix below which all three Q_k frames are tried and
#: the best-conditioned one is kept.
KAPPA_LIMIT = 1e-6
#: N counts as vanishing (κ := 0) where tr N ≤ VANISHING · (d12 + d23 + d31): in a frame where
#: Q R is a half turn about the normal of the image-vector plane, all w_ij vanish.
VANISHING = 1e-6
#: Sign matrices Q_1..Q_3 (diagonals); Q_0 = I.
SIGNS = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])

PAIRS = ((0, 1), (1, 2), (2, 0))  # eq. 7: (1,2), (2,3), (3,1)
#: A candidate's eq. 12 data: the 9 Gram entries and distances, then the image coordinates,
#: z and the image differences of eq. 11's form (:func:`_difference_inputs`).
GRAM = 9
FB = k.FALLBACK_INDEX  # the scale factor with a fallback (see _better_fallback)


@dataclass(frozen=True)
class P3PBatch:
    """Result of :func:`p3p_batch` for N problems (up to four solutions each).

    ``rotation`` (N, 4, 3, 3), ``centre`` (N, 4, 3), ``scales`` (N, 4, 3), ``valid`` (N, 4).
    Valid solutions come first in each row, by increasing λ1; invalid slots hold zeros.
    :attr:`point_at_centre` reports the poses not returned because a point is at the centre.
    """

    rotation: Array
    centre: Array
    scales: Array
    valid: NDArray[np.bool_]
    #: the reduced image points, object points and camera constants solved (from p3p_batch)
    problem: tuple[Array, Array, Array] | None = field(default=None, repr=False, compare=False)

    @cached_property
    def point_at_centre(self) -> NDArray[np.bool_] | None:
        """(N, 3) for a batch from :func:`p3p_batch` (else ``None``; computed on first
        access): problem n has a pose with point k within ``MIN_SCALE_RATIO`` of the
        projection centre (λ_k/λ_max below it), which is not among its solutions —
        :func:`resection.p3p` warns with ``PointAtCentreWarning`` instead."""
        if self.problem is None:
            return None
        image, objects, z = self.problem
        where = compiled_refine if compiled_refine.available() else _validation  # (same tests)
        found = where.points_at_centre(image, objects, z, MIN_SCALE_RATIO, self.scales, self.valid)
        return found & ~degenerate(image, objects, z)[:, None]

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


def _all_finite(*arrays: Array) -> NDArray[np.bool_]:
    ok = np.isfinite(arrays[0])
    for a in arrays[1:]:
        ok &= np.isfinite(a)
    return ok


def _difference_inputs(gs: list[Array]) -> list[Array]:
    """The inputs of eq. 12 in eq. 11's form (image, z, image differences, distances) from a
    candidate's data list (the :data:`GRAM` Gram entries and distances, then eq. 11's)."""
    return [*gs[GRAM:], *gs[6:9]]


def residual(gs: list[Array], l1: Array, l2: Array, l3: Array) -> Array:
    """Largest relative residual |F_ij| / d_ij of eq. 12, evaluated in eq. 11's form
    (accurate for nearly parallel rays); gs: see :func:`_difference_inputs`."""
    f12, f23, f31 = k.side_residual(*_difference_inputs(gs), l1, l2, l3)
    return np.maximum(np.maximum(np.abs(f12) / gs[6], np.abs(f23) / gs[7]), np.abs(f31) / gs[8])


def _better_fallback(gs: list[Array], lams: list[Array], res: Array) -> tuple[Array, Array]:
    """The fallback factor λ_k (k = ``FALLBACK_INDEX``) from λ1 by eq. 12, where that helps.

    The eliminant's back-substitution takes λ_k from a linear equation whose coefficient can
    vanish at the root (Grunert's singularity); eq. 12 for the pair (1, k) gives it from λ1
    as a quadratic instead. Returns (λ_k, residual) per entry: the positive root with the
    smaller residual if that is below ``res``, else the given λ_k and ``res``.
    """
    mid, rad2 = k.fallback_scale(*gs[:GRAM], lams[0])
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

    F is quadratic: F(λ + δ) = F(λ) + J δ + Q(δ), Q(δ) = F(δ) + d (the quadratic part), J the
    generated Jacobian ``side_jacobian``, Q from the generated residual kernel. A second
    solution λ + δ has J δ + Q(δ) = 0; near a double root J is nearly
    singular and δ ≈ t n along its null direction n (a cross product of two rows of J, the pair
    with the largest one) with t = −uᵀJn / uᵀQ(n), u the left null direction (columns).
    """
    g0 = [*gs[:6], *(np.zeros_like(v) for v in gs[6:9]), *gs[GRAM:]]  # d = 0: the part Q
    q_in = _difference_inputs(g0)

    def q(vec):
        return np.stack(k.side_residual(*q_in, *vec), axis=-1)

    entries = np.broadcast_arrays(*k.side_jacobian(*_difference_inputs(gs), *lams))
    jac = np.stack(entries, axis=-1).reshape(-1, 3, 3)  # (m, 3, 3): rows F_ij, columns λ_k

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
    Σ_{i≤j} |E_ij| of the R given (NaN where R is not finite). R row-major as 9 arrays, as in
    C; the generated kernel ``orthonormalisation``."""
    *out, defect = k.orthonormalisation(*r)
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


@dataclass(frozen=True)
class _Block:
    """A block of problems after :func:`_normalise`: image vectors (x/z, y/z, −1), object
    points centred and scaled to unit largest offset, and eq. 12's coefficients."""

    perm: NDArray[np.int64]  # (n, 3) the caller's index of each point (canonical_order)
    inv_z: Array  # (n,) 1/z
    centroid: Array  # (n, 3) of the object points
    scale: Array  # (n,) their largest offset from it (1 where that is 0 or not finite)
    usable: NDArray[np.bool_]  # (n,) the scale is positive and finite
    obj: Array  # (n, 3, 3) normalised object points
    im: list[Array]  # 6 columns x_i/z, y_i/z
    diff: list[Array]  # 9 columns of the object differences of eq. 7
    gram: list[Array]  # eq. 12: Gram entries, squared distances; then eq. 11's inputs


@dataclass(frozen=True)
class _Candidates:
    """Start values for eq. 12, one per candidate: problem ``prob``, candidate slot ``slot``
    (see :data:`SLOTS`), eq. 12's coefficients ``gram``, ``lams`` (λ1, λ2, λ3), ``alive``,
    and ``near`` (near a double root: converged only once the Newton step is negligible)."""

    prob: NDArray[np.int64]
    slot: NDArray[np.int64]
    gram: list[Array]
    lams: list[Array]
    alive: NDArray[np.bool_]
    near: NDArray[np.bool_]


def _solve(image: Array, objects: Array, z: Array, options: P3POptions = DEFAULT) -> P3PBatch:
    """Solve in blocks of :data:`BLOCK` problems (see :func:`_solve_block`)."""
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
            options,
        )
    return out


def _solve_block(
    image: Array, objects: Array, z: Array, out: P3PBatch, options: P3POptions
) -> None:
    """Core solver on validated arrays, written into ``out`` (zeros on entry): the stages of
    the module docstring. image (N,3,2) reduced image coordinates, objects (N,3,3), z (N,)."""
    with np.errstate(all="ignore"):  # (overflowing rows are caught by _Block.usable)
        blk = _normalise(image, objects, z)
        prob, slot, lams = _polish(_candidates(blk))
        r, mean, alive = _rotation(blk, prob, lams, options)
    _collect(blk, prob, slot, lams, r, mean, alive, out)


def canonical_order(objects: Array) -> NDArray[np.int64]:
    """The order in which the solver takes the points of each problem (N, 3; the caller's
    index of each): it depends on the geometry only, so the solution set does not depend on
    the caller's order.

    Point 2 (the factor the eliminant's back-substitution takes from a linear equation,
    :data:`FB`) is the vertex opposite the longest object side, point 1 the farther of the
    other two from it. That equation's coefficient, λ1 g12 − λ3 g23, vanishes where points 1
    and 3 nearly coincide (two object points close together): with the longest side between
    them it cannot.
    """
    # sides from pre-scaled offsets (no overflow at 1e200); one reciprocal, as in C
    big = np.abs(objects).max(axis=(1, 2))
    o = objects * (1.0 / np.where(big > 0, big, 1.0))[:, None, None]
    side = np.stack(
        [np.sum((o[:, (v + 1) % 3] - o[:, (v + 2) % 3]) ** 2, axis=-1) for v in range(3)], 1
    )  # side[:, v]: opposite vertex v
    apex = np.argmax(side, axis=1)
    nxt, prv = (apex + 1) % 3, (apex + 2) % 3
    rows = np.arange(objects.shape[0])
    # |X_next − X_apex| is the side opposite prev, and vice versa
    first = np.where(side[rows, prv] >= side[rows, nxt], nxt, prv)
    return np.stack([first, apex, 3 - first - apex], axis=1)


def _normalise(image: Array, objects: Array, z: Array) -> _Block:
    """Step 1: the points in :func:`canonical_order`, z = 1, object points centred and scaled
    to unit largest offset, eq. 12's coefficients and the inputs of its eq. 11 form
    (similarity-invariant problem: only the conditioning changes)."""
    perm = canonical_order(objects)
    rows = np.arange(image.shape[0])[:, None]
    image, objects = image[rows, perm], objects[rows, perm]
    inv_z = 1.0 / z  # one reciprocal, as in C
    img = image * inv_z[:, None, None]  # image vectors (x/z, y/z, −1): z = 1 below
    # each third first, as in C: no overflow at 1e308
    centroid = (objects * (1.0 / 3.0)).sum(axis=1)
    centred = objects - centroid[:, None]
    # unit largest offset (no squares: none overflow at 1e200 or underflow at 1e-200)
    scale = np.abs(centred).max(axis=(1, 2))
    usable = (scale > 0) & np.isfinite(scale)
    scale = np.where(usable, scale, 1.0)
    obj = centred * (1.0 / scale)[:, None, None]  # one reciprocal, as in C
    # per-candidate columns are gathered once from these (component arrays, no stacking)
    im = [img[:, i, c] for i in range(3) for c in range(2)]
    diff = [obj[:, i, c] - obj[:, j, c] for i, j in PAIRS for c in range(3)]  # eq. 7
    one = np.ones(image.shape[0])
    gram = list(k.scale_system(*im, one, *diff))
    # eq. 11's form needs the image differences x_i − x_j, y_i − y_j (eq. 7)
    gram += [*im, one, *(img[:, i, c] - img[:, j, c] for i, j in PAIRS for c in range(2))]
    return _Block(perm, inv_z, centroid, scale, usable, obj, im, diff, gram)


def _candidates(blk: _Block) -> _Candidates:
    """Step 2: eq. 12 → Grunert's eliminant → its real roots v → λ by back-substitution; a
    failed or ill-conditioned back-substitution of the fallback factor is replaced by eq. 12
    for its pair with λ1 (:func:`_fallback_candidates`)."""
    u, ok = quartic_roots(*k.eliminant(*blk.gram[:GRAM]))
    ok &= (u > 0) & blk.usable[:, None]
    # near-double roots (two solutions sharing v, e.g. λ1 = λ3): the linear
    # back-substitution of the fallback factor is 0/0 there; treated as failed below
    du = np.abs(u[:, :, None] - u[:, None, :])
    twin = (du <= TWIN * np.abs(u)[:, :, None]) & ok[:, None, :] & ~np.eye(4, dtype=bool)
    twin = twin.any(axis=-1) & ok
    prob, slot = np.nonzero(ok)
    g = [v[prob] for v in blk.gram]
    lams = list(k.back_substitution(*g[:GRAM], u[prob, slot]))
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
        prob, slot, g, lams, alive = _fallback_candidates(prob, slot, g, lams, alive, bad)
    # near a double root (twin roots, and the second candidates of the fallback) a small
    # residual hides a large error, the residual being quadratic in it there
    near = (slot >= 4) | twin[prob, slot % 4]  # (slot + 4: a fallback's second root)
    return _Candidates(prob, slot, g, lams, alive, near)


def _fallback_candidates(prob, slot, g, lams, alive, bad):
    """The fallback factor λ_k of the candidates ``bad`` from eq. 12 for its pair with λ1.

    Where the back-substitution failed (0/0 where two solutions share the root, e.g. two
    points at equal depth) it is replaced, and when both roots are positive both become
    candidates (the second in slot + 4); at a near-double root it is kept and the root
    farther from it is added. Returns (prob, slot, g, lams, alive), extended.
    """
    gb = [v[bad] for v in g]
    mid, rad2 = k.fallback_scale(*gb[:GRAM], lams[0][bad])
    root = np.sqrt(np.maximum(rad2, 0.0))
    lo, hi = mid - root, mid + root
    lams = list(lams)
    lams[FB] = lams[FB].copy()
    cur = lams[FB][bad]
    failed = ~(np.isfinite(cur) & (cur > 0))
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
    return prob, slot, g, lams, alive


def _polish(c: _Candidates) -> tuple[NDArray[np.int64], NDArray[np.int64], list[Array]]:
    """Step 3: Newton on eq. 12 from every candidate (:func:`_newton`), the physical ones kept
    (:func:`_physical`), plus the second root near each converged near candidate.

    Two solutions close to one double root (their λ differ by ~√ε of the root) can both be
    missed by Newton from the twin starts, which then reach one of them twice: from a
    converged near candidate also start at the second root along J's null direction (see
    :func:`_second_root`), slot + 8; duplicates are removed in :func:`_collect`. Returns the
    surviving candidates' (prob, slot, [λ1, λ2, λ3]).
    """
    l1, l2, l3, res = _newton(c.gram, *c.lams, c.near, c.alive)
    alive = _physical(l1, l2, l3, res, c.alive)
    prob, slot = c.prob, c.slot
    mir = np.nonzero(alive & c.near)[0]
    if mir.size:
        gm = [v[mir] for v in c.gram]
        lm, ok_m = _second_root(gm, [l1[mir], l2[mir], l3[mir]])
        m1, m2, m3, res_m = _newton(gm, *lm, np.ones(mir.size, bool), ok_m)
        ok_m = _physical(m1, m2, m3, res_m, ok_m)
        prob, slot = np.concatenate([prob, prob[mir]]), np.concatenate([slot, slot[mir] + 8])
        l1, l2, l3 = (np.concatenate(pair) for pair in ((l1, m1), (l2, m2), (l3, m3)))
        alive = np.concatenate([alive, ok_m])
    # only the surviving candidates go on to the rotation
    keep = np.nonzero(alive)[0]
    return prob[keep], slot[keep], [l1[keep], l2[keep], l3[keep]]


def _newton(g: list[Array], l1: Array, l2: Array, l3: Array, near: Array, alive: Array):
    """Newton on eq. 12 from (l1, l2, l3): (λ1, λ2, λ3, residual; 0 if accepted).

    :data:`NEWTON_STEPS` steps for all; away from a double root a negligible last step means
    converged (quadratic convergence; see :data:`ACCEPT_STEP_TOLERANCE`): no residual test,
    as in C. The rest, if not converged, continue in :func:`_more_steps`.
    """
    start = (l1, l2, l3)
    settled = ~near
    for _ in range(NEWTON_STEPS):
        s1, s2, s3 = k.side_newton_step(*_difference_inputs(g), l1, l2, l3)
        fine = _all_finite(s1, s2, s3)
        l1, l2, l3 = (np.where(fine, v - dv, v) for v, dv in ((l1, s1), (l2, s2), (l3, s3)))
        settled = ~near | _negligible((s1, s2, s3), (l1, l2, l3))
    accepted = ~near & _negligible((s1, s2, s3), (l1, l2, l3), ACCEPT_STEP_TOLERANCE)
    res = residual(g, l1, l2, l3)
    slow = np.nonzero(alive & ~accepted & ~((res <= CONVERGED_TOLERANCE) & settled))[0]
    if slow.size:  # poor starts, near-double roots: more steps for those only
        l1[slow], l2[slow], l3[slow], res[slow] = _more_steps(
            [v[slow] for v in g],
            [v[slow] for v in start],
            [l1[slow], l2[slow], l3[slow]],
            res[slow],
            near[slow],
            settled[slow],
        )
    return l1, l2, l3, np.where(accepted, 0.0, res)


def _more_steps(gs, start, lams, res, near, settled):
    """Up to :data:`EXTRA_NEWTON_STEPS` further Newton steps for the slow candidates, from
    ``lams`` or, where better, a restart (:func:`_better_fallback`): the back-substitution of
    the fallback factor λ_k is ill-conditioned where its denominator vanishes, so restart from
    the other two start values and the better root λ_k of eq. 12 for its pair with λ1.
    Returns (λ1, λ2, λ3, residual)."""
    b = list(start)
    b[FB] = lams[FB]
    b[FB], r_b = _better_fallback(gs, b, res)
    better = r_b < res
    s_l = [np.where(better, new, old) for new, old in zip(b, lams, strict=True)]
    r_s = np.where(better, r_b, res)
    set_s = settled.copy()
    act = np.arange(r_s.size)  # the active set shrinks as candidates converge
    for _ in range(EXTRA_NEWTON_STEPS):
        act = act[~((r_s[act] <= CONVERGED_TOLERANCE) & set_s[act])]
        if act.size == 0:
            break
        ga = [v[act] for v in gs]
        la = [v[act] for v in s_l]
        s1, s2, s3 = k.side_newton_step(*_difference_inputs(ga), *la)
        fine = _all_finite(s1, s2, s3)
        la = [np.where(fine, v - dv, v) for v, dv in zip(la, (s1, s2, s3), strict=True)]
        for v, nv in zip(s_l, la, strict=True):
            v[act] = nv
        set_s[act] = ~near[act] | _negligible((s1, s2, s3), la)
        r_s[act] = residual(ga, *la)
    return (*s_l, r_s)


def _physical(l1: Array, l2: Array, l3: Array, res: Array, alive: Array) -> NDArray[np.bool_]:
    """Converged, finite, positive, and no object point (nearly) at the centre."""
    alive = alive & (res <= RESIDUAL_TOLERANCE)
    alive &= _all_finite(l1, l2, l3) & (l1 > 0) & (l2 > 0) & (l3 > 0)
    # an object point (nearly) at the projection centre is not imaged: not a solution
    return alive & (
        np.minimum(np.minimum(l1, l2), l3) > MIN_SCALE_RATIO * np.maximum(np.maximum(l1, l2), l3)
    )


def _rotation(blk: _Block, prob: Array, lams: list[Array], options: P3POptions):
    """Steps 4–6: R and the mean centre X0 (normalised frame) of every candidate, by the
    route ``options.rotation``. Returns (R row-major as 9 arrays, X0 as 3 arrays, valid)."""
    im = [v[prob] for v in blk.im]
    one = np.ones(prob.size)
    if options.rotation == "alignment":
        r, mean, alive = _aligned(blk, prob, im, one, lams)
    else:
        r, mean, alive = _cayley_route(blk, prob, im, one, lams, options)
    alive &= _all_finite(*r, *mean)
    return r, mean, alive


def _ranges(im: list[Array], lam: list[Array] | tuple[Array, ...]) -> list[Array]:
    """|λ_i v_i| per point (v_i = (x_i/z, y_i/z, −1))."""
    return [lam[i] * np.sqrt(im[2 * i] ** 2 + im[2 * i + 1] ** 2 + 1.0) for i in range(3)]


def _aligned(blk: _Block, prob: Array, im: list[Array], one: Array, lams: list[Array]):
    """Step 4, alignment route: R and X0 by aligning the triangles of eq. 6
    (derivations.alignment), B⁻¹ of the object sides D1 = X12, D2 = X31 and the mean object
    point once per problem; the triad of eq. 6 where the orthogonality defect is large."""
    dual = k.object_dual_basis(*blk.diff[0:3], *blk.diff[6:9])
    omean = [
        (blk.obj[:, 0, c] + blk.obj[:, 1, c] + blk.obj[:, 2, c]) * (1.0 / 3.0) for c in range(3)
    ]
    r = list(k.alignment(*(v[prob] for v in dual), *lams, *im, one))
    r, defect = _orthonormalise(r)
    mean = list(k.mean_centre(*r, *(v[prob] for v in omean), *lams, *im, one))
    alive = np.ones(prob.size, dtype=bool)
    # Rᵀ maps the object sides onto the camera sides exactly, so R d_k = (I + E) D_k: a
    # large defect E means λ that eq. 12 fixes poorly or a near-degenerate object triangle;
    # one step does not make such an R a rotation, and its centres agree whether it is one or
    # not: the triad of eq. 6 instead (orthogonal by construction), kept only if it
    # reprojects (_backward)
    fix = np.nonzero(~(defect <= ORTHOGONALITY_TOLERANCE))[0]
    if fix.size:
        im_f, lam_f = [v[fix] for v in im], tuple(v[fix] for v in lams)
        r_t, cen_t = _triad(blk.obj[prob[fix]], im_f, lam_f)
        mean_t, dev_t = _backward(cen_t, _ranges(im_f, lam_f))
        for old, new in zip(r + mean, r_t + mean_t, strict=True):
            old[fix] = new
        alive[fix] &= dev_t <= BACKWARD_LIMIT
    return r, mean, alive


def _cayley_route(
    blk: _Block, prob: Array, im: list[Array], one: Array, lams: list[Array], opts: P3POptions
):
    """Steps 4–6, the paper's route: eqs. 13–15 in the object frame Q X chosen by the 180°
    remedy (:func:`_half_turn_frames`), the pose by eq. 16 per point, undone (R = Q R',
    X0 = Q X0'), and the triad of eq. 6 where the backward error exceeds
    ``opts.backward_tolerance`` and the triad's is smaller."""
    dsum = (blk.gram[6] + blk.gram[7] + blk.gram[8])[prob]  # data scale of N (squared distances)
    data = (im, one, [v[prob] for v in blk.diff], lams, dsum)
    a, b, c, which = _half_turn_frames(data, opts.half_turn_remedy)
    alive = _all_finite(a, b, c)
    a, b, c = (np.where(alive, v, 0.0) for v in (a, b, c))
    q = SIGNS[which]
    pts = [blk.obj[prob, i, c_] * q[:, c_] for i in range(3) for c_ in range(3)]
    po = k.pose(a, b, c, *lams, *pts, *im, one)
    r = [po[3 * row + col] * q[:, row] for row in range(3) for col in range(3)]
    cen = [po[9 + 3 * i + c_] * q[:, c_] for i in range(3) for c_ in range(3)]
    ranges = _ranges(im, lams)
    mean, dev = _backward(cen, ranges)
    # backward-error check: for an exact pose the three per-point centres of eq. 16 agree to
    # rounding; where they do not (ill-conditioned normal matrix of eq. 13, e.g. near-collinear
    # points), R is re-derived from eq. 6 by the triad (see _triad)
    fix = np.nonzero(~(dev <= opts.backward_tolerance) & alive)[0]
    if fix.size:
        lam_f = tuple(v[fix] for v in lams)
        r_t, cen_t = _triad(blk.obj[prob[fix]], [v[fix] for v in im], lam_f)
        mean_t, dev_t = _backward(cen_t, [v[fix] for v in ranges])
        better = dev_t < dev[fix]
        rows = fix[better]
        for old, new in zip(r + mean, r_t + mean_t, strict=True):
            old[rows] = new[better]
        dev[rows] = dev_t[better]
    return r, mean, alive & (dev <= BACKWARD_LIMIT)


def _cayley_parameters(data, q) -> tuple[Array, Array, Array, Array]:
    """Eqs. 13–15 in the object frame Q X, q = diag Q: (a, b, c) and the conditioning
    κ = 27 det N / (tr N)³ ∈ [0, 1] of the normal matrix N, 0 where N itself vanishes relative
    to the data scale (then κ is rounding noise). ``data`` = (image columns, ones, object
    differences, λ, data scale of N (sum of squared distances))."""
    im, one, dc, lam, dsum = data
    flipped = [d * s for d, s in zip(dc, tuple(q) * 3, strict=True)]
    nm = k.normal_equations(*im, one, *flipped, *lam)
    a, b, c, det = k.cayley_parameters(*nm)
    tr = nm[0] + nm[3] + nm[5]
    kappa = np.where(tr > VANISHING * dsum, 27.0 * det / (tr * tr * tr), 0.0)
    return a, b, c, kappa


def _rows(data, rows: Array):
    """The entries ``rows`` of :func:`_cayley_parameters`'s ``data``."""
    im, one, dc, lam, dsum = data
    pick = [v[rows] for v in im], [v[rows] for v in dc], [v[rows] for v in lam]
    return pick[0], one[rows], pick[1], pick[2], dsum[rows]


def _half_turn_frames(data, remedy: bool):
    """The 180° remedy (module docstring): (a, b, c) and the frame index k of Q_k per
    candidate. Solved in the given frame first; re-solved with Q_k, k = argmax |s_k|, where
    |s|² > :data:`CAYLEY_LIMIT`; all three Q_k tried where N is (nearly) singular
    (:func:`_best_conditioned`). ``remedy`` False: the first solve only."""
    a, b, c, kappa = _cayley_parameters(data, (1.0, 1.0, 1.0))
    lost = (~(kappa >= KAPPA_LIMIT) | ~_all_finite(a, b, c)) & remedy
    redo = ~(a * a + b * b + c * c <= CAYLEY_LIMIT) & ~lost & remedy
    aa, bb, cc = np.abs(a), np.abs(b), np.abs(c)
    which = np.where(redo, np.where((aa >= bb) & (aa >= cc), 1, np.where(bb >= cc, 2, 3)), 0)
    if np.any(redo):  # re-solve those in the frame Q_k X
        ri = np.nonzero(redo)[0]
        q = SIGNS[which[ri]]
        ar, br, cr, _ = _cayley_parameters(_rows(data, ri), (q[:, 0], q[:, 1], q[:, 2]))
        a, b, c = a.copy(), b.copy(), c.copy()
        a[ri], b[ri], c[ri] = ar, br, cr
    if np.any(lost):
        li = np.nonzero(lost)[0]
        a, b, c, which = a.copy(), b.copy(), c.copy(), which.copy()
        a[li], b[li], c[li], which[li] = _best_conditioned(
            _rows(data, li), a[li], b[li], c[li], which[li]
        )
    return a, b, c, which


def _best_conditioned(data, a: Array, b: Array, c: Array, which: Array):
    """(a, b, c, k) of the frame Q_k (k = 1, 2, 3) with the largest κ (a finite solve only);
    the given values where none is finite."""
    best = np.full(a.size, -1.0)
    for kk in (1, 2, 3):
        ak, bk, ck, kap = _cayley_parameters(data, SIGNS[kk])
        better = (kap > best) & _all_finite(ak, bk, ck)
        best = np.where(better, kap, best)
        a, b, c = (np.where(better, n_, o_) for n_, o_ in ((ak, a), (bk, b), (ck, c)))
        which = np.where(better, kk, which)
    return a, b, c, which


def _collect(blk: _Block, prob, slot, lams, r, mean, alive, out: P3PBatch) -> None:
    """Last stage: the valid candidates into ``out``, duplicates removed (:func:`_ranks`), at
    most four per problem by increasing λ1, in the input's units (normalisation undone)."""
    n = blk.scale.shape[0]
    p, sl = prob[alive], slot[alive]
    factor = blk.scale[p] * blk.inv_z[p]  # (as in C: λ · (scale · 1/z))
    lam_norm = np.stack([v[alive] for v in lams], axis=-1)  # normalised: no overflow
    lam_slots = np.zeros((n, SLOTS, 3))
    lam_slots[p, sl] = lam_norm
    valid = np.zeros((n, SLOTS), dtype=bool)
    valid[p, sl] = True
    valid, rank = _ranks(lam_slots, valid, blk)
    keep = valid[p, sl] & (rank[p, sl] < 4)  # P3P has at most four solutions
    p, rk = p[keep], rank[p[keep], sl[keep]]
    sel = np.nonzero(alive)[0][keep]
    out.rotation[p, rk] = np.stack([v[sel] for v in r], axis=-1).reshape(-1, 3, 3)
    centre = np.stack([v[sel] for v in mean], axis=-1)
    out.centre[p, rk] = blk.centroid[p] + blk.scale[p, None] * centre
    back = np.argsort(blk.perm, axis=1)[p]  # the caller's point order
    out.scales[p, rk] = np.take_along_axis((lam_norm * factor[:, None])[keep], back, axis=1)
    out.valid[p, rk] = True


def _ranks(lam_slots: Array, valid_all: NDArray[np.bool_], blk: _Block):
    """(valid, rank) per problem and slot: a slot repeating a valid one (:func:`_unique`) is
    invalid; rank = position among the problem's valid slots by increasing λ of the caller's
    point 1 (stable in slot)."""
    n = lam_slots.shape[0]
    # the occupied slots of each problem first, in slot order (stable): the pairwise stages
    # below then cost (most occupied)², not SLOTS²
    order = np.argsort(~valid_all, axis=1, kind="stable")
    slots = max(int(valid_all.sum(axis=1).max(initial=0)), 1)
    order = order[:, :slots]
    rows = np.arange(n)[:, None]
    lam_slots, valid = lam_slots[rows, order], valid_all[rows, order]
    multi = np.nonzero(valid.sum(axis=1) >= 2)[0]  # only there can duplicates occur
    if multi.size:
        data = [v[multi][:, None] for v in blk.gram]
        valid[multi] = _unique(lam_slots[multi], valid[multi], data)
    first = np.argmin(blk.perm, axis=1)  # where the caller's point 1 went
    key = np.where(valid, np.take_along_axis(lam_slots, first[:, None, None], 2)[..., 0], np.inf)
    idx = np.arange(slots)
    before = (key[:, None, :] < key[:, :, None]) | (
        (key[:, None, :] == key[:, :, None]) & (idx[None, :] < idx[:, None])
    )
    # back to slot numbering: rank (position among the problem's solutions) and validity
    rank = np.zeros((n, SLOTS), dtype=np.int64)
    rank[rows, order] = before.sum(axis=-1)
    valid_all[rows, order] = valid
    return valid_all, rank


def _unique(ls: Array, vm: NDArray[np.bool_], data: list[Array]) -> NDArray[np.bool_]:
    """``vm`` without the slots that are the same root of eq. 12 as a better-fitting slot
    that stays (ls: (m, slots, 3); data: the problems' eq. 12 data, see _difference_inputs).

    Two slots are one root where their λ are within :data:`DUPLICATE_TOLERANCE` (relative)
    or where :func:`same_root` says so; of such copies the one with the smallest residual of
    eq. 12 stays."""
    size2 = np.sum(ls * ls, axis=-1)
    diff = ls[:, :, None, :] - ls[:, None, :, :]
    gap2 = np.sum(diff * diff, axis=-1)  # (m, slots, slots)
    # |gap|² ≤ 2 tol² (|λ|² + |λ'|²): the relative test without square roots (as in C)
    same = gap2 <= 2.0 * DUPLICATE_TOLERANCE**2 * (size2[:, :, None] + size2[:, None, :])
    near = same_root(ls, data)
    same |= near | np.swapaxes(near, 1, 2)
    fit = residual(data, *np.moveaxis(ls, -1, 0))
    by_fit = np.argsort(np.where(vm, fit, np.inf), axis=1, kind="stable")
    rows = np.arange(ls.shape[0])[:, None]
    vs, ss = vm[rows, by_fit], same[rows[:, :, None], by_fit[:, :, None], by_fit[:, None, :]]
    for i in range(ls.shape[1] - 1):  # a slot goes if it repeats a better-fitting one
        vs[:, i + 1 :] &= ~(ss[:, i, i + 1 :] & vs[:, i : i + 1])
    vm[rows, by_fit] = vs
    return vm


def same_root(lam: Array, data: list[Array]) -> NDArray[np.bool_]:
    """(m, s, s): slot b is the same solution of eq. 12 as slot a (lam (m, s, 3) normalised).

    F is quadratic, so its Jacobian is Lipschitz: ‖J(λ) − J(λ')‖ ≤ L |λ − λ'| with
    L = 2 (Σ_ij (|v_i| + |v_j|)² (|v_i|² + |v_j|²))^½ (rows 2 u_ij·v_i, −2 u_ij·v_j). By
    Kantorovich's theorem a root λ of F is the only one within 2 σ_min(J(λ)) / L of it; with
    σ_min ≥ 1/‖J⁻¹‖_F, a candidate closer than 1/(L ‖J(λ)⁻¹‖_F) to a converged λ is the same
    root — however close two *distinct* roots are elsewhere (near a double root σ_min → 0).
    Closer than :data:`RESOLUTION` units of rounding of F amplified by ‖J⁻¹‖ they cannot be
    told apart in float64 either (objects normalised to unit offset: F rounds at about ε).
    """
    im = data[GRAM : GRAM + 6]
    size2 = [im[2 * i] ** 2 + im[2 * i + 1] ** 2 + 1.0 for i in range(3)]
    lip2 = sum(
        (np.sqrt(size2[i]) + np.sqrt(size2[j])) ** 2 * (size2[i] + size2[j]) for i, j in PAIRS
    )
    jac = k.side_jacobian(*_difference_inputs(data), *np.moveaxis(lam, -1, 0))
    jac = np.stack(np.broadcast_arrays(*jac), axis=-1).reshape((*lam.shape[:2], 3, 3))
    rows = [jac[..., r, :] for r in range(3)]
    adj = np.stack(
        [np.cross(rows[1], rows[2]), np.cross(rows[2], rows[0]), np.cross(rows[0], rows[1])],
        axis=-1,
    )  # columns of adj(J)
    det = np.sum(rows[0] * adj[..., 0], axis=-1)
    # As in the C driver: an empty slot (NaN) gives NaN, which compares false (no merge); a
    # singular J gives ∞ (a root that float64 cannot resolve).
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_f2 = np.sum(adj * adj, axis=(-1, -2)) / (det * det)  # ‖J⁻¹‖_F²
    gap = lam[:, None, :, :] - lam[:, :, None, :]  # [a, b] = λ_b − λ_a
    gap2 = np.sum(gap * gap, axis=-1)
    certain = gap2 * (4.0 * lip2)[..., None] * inv_f2[:, :, None] <= 1.0
    blurred = gap2 <= (RESOLUTION * np.finfo(float).eps) ** 2 * inv_f2[:, :, None]
    return certain | blurred


# ------------------------------------------------------------------------------------- API

#: Solver backends: the generated C solver compiled at install time (:mod:`resection.compiled`)
#: or the generated numpy kernels with the driver above; "auto" takes the compiled one where
#: it is available. Both run the same algorithm (tests/test_compiled.py compares them).
BACKENDS = ("auto", "compiled", "numpy")


def resolve_backend(name: str = "auto", *, options: P3POptions | None = None) -> str:
    """The backend ``name`` resolves to ("compiled" or "numpy") for ``options``.

    The compiled solver implements the default :class:`~resection.options.P3POptions` only:
    with other options "auto" resolves to "numpy" and "compiled" is a ``ValueError``.
    ``ValueError`` for an unknown name; ``RuntimeError`` (with the reason) where "compiled"
    is asked for but not available (no C compiler at install, or a stale build).
    """
    name = _validation.choice(name, "backend", BACKENDS)
    if not resolve(options).is_default:
        if name == "compiled":
            raise ValueError(
                "options: the compiled solver implements the default P3POptions only"
                " (use backend='numpy' or 'auto')"
            )
        return "numpy"
    if name == "numpy":
        return "numpy"
    if compiled.available():
        return "compiled"
    if name == "compiled":
        raise RuntimeError(f"backend: the compiled solver is not available: {compiled.reason()}")
    return "numpy"


def _solve_with(
    name: str, image: Array, objects: Array, z: Array, options: P3POptions, threads: int = 1
) -> P3PBatch:
    """Validated, reduced input solved by the backend ``name`` (see :func:`resolve_backend`)."""
    threads = _validation.threads(threads)
    if resolve_backend(name, options=options) == "compiled":
        rotation, centre, valid, scales = compiled.solve_batch(
            image, objects, z, scales=True, threads=threads
        )
        return P3PBatch(rotation, centre, scales, valid)
    if threads > 1:
        raise ValueError("threads: the numpy backend runs in one thread (use the compiled one)")
    return _solve(image, objects, z, options)


def solve_reduced(
    image: Array,
    objects: Array,
    z: Array,
    backend: str = "auto",
    options: P3POptions | None = None,
    threads: int = 1,
) -> P3PBatch:
    """:func:`p3p_batch` of checked input — finite float64 reduced image (N, 3, 2), objects
    (N, 3, 3), z (N,) > 0 — without ``problem`` (the solvers' own call: no second check)."""
    res = _solve_with(backend, image, objects, z, resolve(options), threads)
    if backend != "numpy" and compiled_refine.available():
        bad = compiled_refine.degenerate(image, objects, z, PARALLEL)  # (the same tests)
    else:
        bad = degenerate(image, objects, z)
    if bad.any():  # refused by p3p: no valid solution here
        res.valid[bad] = False
        for values in (res.rotation, res.centre, res.scales):
            values[bad] = 0.0
    return _validation.screened(res, image, objects, z)


def p3p_batch(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: ArrayLike | None = None,
    principal_point: ArrayLike = (0.0, 0.0),
    *,
    backend: str = "auto",
    threads: int = 1,
    options: P3POptions | None = None,
    camera: Camera | None = None,
) -> P3PBatch:
    """Solve N P3P problems at once.

    ``image_points`` (N, 3, 2), ``object_points`` (N, 3, 3), ``camera_constant`` scalar or
    (N,), ``principal_point`` (2,) or (N, 2). Returns a :class:`P3PBatch`. A degenerate
    problem (e.g. coincident object points) simply has no valid solution. ``backend``:
    "auto" (default: the compiled C solver where it is built, else numpy), "compiled" or
    "numpy" (the vectorised generated kernels). ``options``: a
    :class:`~resection.options.P3POptions` (``None``: the defaults); the compiled backend
    implements the defaults only, so other options make "auto" pick numpy and "compiled" a
    ``ValueError``. ``threads`` > 1 (compiled backend only) splits the batch into that many
    parts solved in parallel (the C loop releases the GIL); the results are the same bit for
    bit.
    """
    image_points, camera_constant, principal_point = solver_input(
        camera, image_points, camera_constant, principal_point
    )
    opts = resolve(options)
    image = finite_array(image_points, "image_points", (None, 3, 2))
    n = image.shape[0]
    objects = finite_array(object_points, "object_points", (n, 3, 3))
    z = _per_problem(camera_constant, "camera_constant", n, ())
    if np.any(z <= 0):
        raise ValueError("camera_constant: must be positive")
    pp = _per_problem(principal_point, "principal_point", n, (2,))
    reduced = image - pp[:, None, :] if pp.any() else image  # (no copy for x0 = y0 = 0)
    res = solve_reduced(reduced, objects, z, backend, opts, threads)
    # a private copy for point_at_centre, computed when asked for (the caller may overwrite
    # its arrays before asking)
    return dataclasses.replace(res, problem=(reduced.copy(), objects.copy(), z.copy()))


def degenerate(image: Array, objects: Array, z: Array) -> NDArray[np.bool_]:
    """(N,) the problems that :func:`p3p` refuses (:func:`resection.single.check_distinct`),
    by the same tests in the same floating-point operations, vectorised: coincident image or object
    points, collinear object points, numerically parallel rays. ``p3p_batch`` gives them no
    valid solution, so the two entry points agree on every degenerate input."""
    bad = np.zeros(image.shape[0], dtype=bool)
    for i, j in PAIRS:  # (component arithmetic: numpy's reductions over 2 or 3 are slow)
        bad |= (image[:, i, 0] == image[:, j, 0]) & (image[:, i, 1] == image[:, j, 1])
        same = objects[:, i] == objects[:, j]
        bad |= same[:, 0] & same[:, 1] & same[:, 2]
    with np.errstate(all="ignore"):
        d = [_unit_rows(objects[:, k] - objects[:, 0]) for k in (1, 2)]
        bad |= ~(_sine_rows(d[0], d[1]) > 1e-12)
        rays = np.concatenate([image / z[:, None, None], -np.ones((*image.shape[:2], 1))], -1)
        v = [_unit_rows(rays[:, i]) for i in range(3)]
        for i, j in PAIRS:
            bad |= ~(_sine_rows(v[i], v[j]) > PARALLEL)
    return bad


def _unit_rows(v: Array) -> Array:
    """:func:`resection.single._unit` of each row of v (N, 3)."""
    a = np.abs(v)
    big = np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])
    v = v / big[:, None]
    norm = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])
    return v / norm[:, None]


def _sine_rows(a: Array, b: Array) -> Array:
    """:func:`resection.single._sine` of each pair of rows."""
    c0 = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    c1 = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    c2 = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)


def p3p(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: float | None = None,
    principal_point: ArrayLike = (0.0, 0.0),
    *,
    backend: str = "auto",
    options: P3POptions | None = None,
    camera: Camera | None = None,
) -> list[Pose]:
    """Every physically valid pose (all λ > 0) of one P3P problem, by increasing λ1.

    ``image_points`` (3, 2) image coordinates, ``object_points`` (3, 3), ``camera_constant``
    z > 0, ``principal_point`` (x0, y0). Convention of eq. 1 (see the module docstring).
    Raises ``ValueError`` naming the argument for bad shapes, non-finite values, z ≤ 0,
    coincident points, numerically parallel rays or collinear object points.
    Each pose carries ``condition`` (:func:`resection.condition.condition`, computed on first
    access): the pose is determined by the data to about ``condition`` × the data's relative
    precision. ``backend``, ``options`` and ``camera`` as in :func:`p3p_batch`.
    """
    image_points, camera_constant, principal_point = solver_input(
        camera, image_points, camera_constant, principal_point
    )
    opts = resolve(options)
    # plain floats throughout (resection.single): numpy's cost per call would dominate
    image = single.floats(image_points, "image_points", (3, 2))
    objects = single.floats(object_points, "object_points", (3, 3))
    z = single.floats(camera_constant, "camera_constant", ())
    if z <= 0:
        raise ValueError("camera_constant: must be positive")
    x0, y0 = single.floats(principal_point, "principal_point", (2,))
    image = [[x - x0, y - y0] for x, y in image]  # eq. 1's reduced coordinates
    im, obj, zs = np.array([image]), np.array([objects]), np.array([z])
    # the refusals; in C where built (the same tests), and in floats for their message
    if not compiled_refine.available() or compiled_refine.degenerate(im, obj, zs, PARALLEL)[0]:
        single.check_distinct(image, "image_points", "image", z)
        single.check_distinct(objects, "object_points", "object")
    if resolve_backend(backend, options=opts) == "compiled":
        rotation, centre, valid, scales = compiled.solve_one(im, obj, zs)
        res = P3PBatch(rotation, centre, scales, valid)
    else:
        res = _solve(im, obj, zs, opts)
    m = int(np.count_nonzero(res.valid[0]))  # (valid solutions come first)
    if m == 0 or not single.inside(res.rotation[0, :m], res.centre[0, :m], res.scales[0, :m]):
        res = _validation.screened(res, im, obj, zs, refuse=True)
        m = int(np.count_nonzero(res.valid[0]))
    scales = res.scales[0, :m].tolist()
    if compiled_refine.available():  # (the same tests in C)
        flags = compiled_refine.points_at_centre(
            im, obj, zs, MIN_SCALE_RATIO, res.scales[:, :m], res.valid[:, :m]
        )
        found = [k for k, flag in enumerate(flags[0].tolist()) if flag]
    else:
        found = single.points_at_centre_of(image, objects, z, MIN_SCALE_RATIO, scales)
    single.warn_point_at_centre(found, MIN_SCALE_RATIO)
    # for Pose.condition, computed when asked for: a private copy, read-only
    kept = obj[0]
    kept.setflags(write=False)
    return [
        Pose(res.rotation[0, j].copy(), res.centre[0, j].copy(), tuple(scales[j]), (kept, z))
        for j in range(m)
    ]
