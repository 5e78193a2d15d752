"""n-point space resection (n ≥ 4): direct P3P start, disambiguation, least-squares refinement.

Route (:func:`resect`):

1. **Triples.** Every triple of points (a seeded random sample of :data:`MAX_TRIPLES` when
   there are more) is scored by the area of its image triangle in units of z² (the reduced
   image coordinates divided by the camera constant): a large, well-spread image triangle
   gives well-conditioned rays. Triples whose object points are (nearly) collinear are
   excluded. The :data:`TRIPLES` best are solved with the P3P solver
   (:func:`resection.p3p_batch`, Závoti's method), giving up to four poses each.
2. **Disambiguation.** Every candidate is scored by the RMS reprojection error over *all*
   points (a point behind the camera, λ ≤ 0, counts as infinitely wrong); the best wins.
3. **Refinement.** Gauss–Newton on the collinearity equations of all points, all six
   parameters, with a local rotation update R ← R · R_X(δω) R_Y(δφ) R_Z(δκ) (no gimbal
   lock: the generated kernel is evaluated at δ = 0 in the current camera frame) and the
   centre update in object space. Stopping rule: stop when max |δ| ≤ :data:`ANGLE_TOLERANCE`
   rad and |ΔX0| ≤ :data:`CENTRE_TOLERANCE` × d (d = RMS object-point spread) — after such a
   step the remaining error is far smaller still (Gauss–Newton converges at least linearly
   with a small rate near a small-residual minimum), and the tolerance sits well above the
   rounding floor so that the iteration count does not depend on the last bits — or when a step
   no longer lowers the sum of squared residuals (the better iterate is kept; a step that
   raises it is halved up to :data:`HALVINGS` times first), or after ``max_iterations``. A step
   within the tolerances is taken without that cost test (only λ > 0 is required): it changes
   the cost at the rounding level, where the comparison would decide by the last bits (and
   did: the iteration count then depended on which P3P backend gave the start).

With ``ransac=True`` (for data with blunders), step 1 is a search over random triples
(``numpy.random.default_rng(seed)``, so deterministic): they are drawn :data:`CHUNK` at a
time, solved together (:func:`resection.p3p_batch`), and every candidate pose is scored
against every point at once (:func:`_squared_errors`, one batched matrix product); a point is
an inlier when its reprojection error is ≤ ``threshold`` (default :data:`THRESHOLD` × z,
i.e. 1 mrad of view angle; ties: smaller sum of squared errors of the inliers). The search
stops as soon as, at the best inlier fraction w found so far, an all-inlier triple has been
drawn with probability ``confidence`` (:func:`required_draws`: log(1 − p) / log(1 − w³)),
or after ``ransac_iterations`` triples. Then the local optimisation
(:func:`_local_optimisation`, as in LO-RANSAC): Gauss–Newton on the inliers, inliers
re-selected at the refined pose, repeated until the set is stable (at most
:data:`LO_ROUNDS` rounds). When fewer than half the points are inliers, the same search is
run on the mirror image (y → −y) of the data: if that fits :data:`MIRROR_FACTOR` times as
many points (and at least half), the data are y-down pixel coordinates given as eq. 1's
y-up ones, and ``resect`` raises ``ValueError`` instead of returning the reflected pose.
(For object points on a plane the mirror image is explained exactly by the pose reflected
in that plane, so there the mistake cannot be seen in the residuals: it is prevented by
:class:`resection.Camera`'s explicit ``y_axis``.)

Residuals are those of eq. 1 everywhere: the search and the local optimisation score by
:func:`_squared_errors` and the refinement by :func:`_fit` (the same projection as
:func:`resection.classical.image_residuals`, written as plain matrix products for one or many
poses); the refinement's right-hand side is the residual vector of the cost evaluation that
accepted the pose. The result's residuals (all points) are
:func:`resection.classical.image_residuals` at the returned pose, and σ0 (redundancy 2n − 6)
and the covariance of (X0, Y0, Z0, ω, φ, κ) are formed from them, over the points used (the
inliers), by :func:`resection.classical.precision`.

Compiled path: where the extension ``resection._refine_c`` is built
(:mod:`resection.compiled_refine`) and ``backend`` is not "numpy", the refinement (the same
rule: normal equations of the generated collinearity kernel, 6 × 6 solve, step halving, the
tolerances above), the candidates' RMS errors, the triple scores, the spread rule's bounds and
the result's residuals, AᵀA and covariance run in C around the generated kernels
(``_generated/c/resection_collinearity.h``). The numpy functions stay the reference
(``backend="numpy"``) and the fallback: without the extension, and where the normal
equations need the SVD route or a pseudo-inverse. The triple scores and the spread rule are
the numpy operations bit for bit; the pose, σ0 and covariance agree to rounding
(tests/test_compiled_refine.py).
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import _validation, compiled_refine, rotations
from resection._generated.classical import collinearity as _collinearity
from resection._validation import MAX_RANSAC_ITERATIONS, positive_int, positive_number
from resection.camera import Camera, solver_input
from resection.classical import (
    Resection,
    design_matrix,
    image_residuals,
    object_spread,
    precision,
    precision_from_normal,
    solve_normal,
    validate,
)
from resection.options import P3POptions
from resection.solver import BACKENDS, solve_reduced

Array = NDArray[np.float64]

TRIPLES = 4
MAX_TRIPLES = 2000
MAX_ITERATIONS = 20
ANGLE_TOLERANCE = 1e-9
CENTRE_TOLERANCE = 1e-9
HALVINGS = 4
THRESHOLD = 1e-3
#: Upper bound on the random triples drawn (the adaptive rule usually stops far earlier).
RANSAC_ITERATIONS = 1000
#: Probability of having drawn at least one all-inlier triple when the search stops.
CONFIDENCE = 0.999
#: Triples solved and scored together per step of the search.
CHUNK = 32
#: With more than twice this many points, candidates are first scored on this many (a fixed
#: random subset) and only the :data:`PRESCORE_KEEP` best of each chunk on all points.
PRESCORE_POINTS = 100
PRESCORE_KEEP = 4
#: Rounds of refine → re-select inliers after the search.
LO_ROUNDS = 4
#: The mirror image must fit this many times more points to be called the data's real frame.
MIRROR_FACTOR = 2.0


# ------------------------------------------------------------------------ reprojection


def _point_errors(residuals: Array, lam: Array) -> Array:
    """Reprojection error per point (..., n) from :func:`image_residuals`; inf behind the camera."""
    with np.errstate(invalid="ignore"):
        err = np.linalg.norm(residuals, axis=-1)
    return np.where((lam > 0) & np.isfinite(err), err, np.inf)


def _errors(rotation: Array, centre: Array, image: Array, objects: Array, z: float) -> Array:
    """Reprojection error per candidate and point (..., n); inf behind the camera."""
    return _point_errors(*image_residuals(rotation, centre, image, objects, z))


# ----------------------------------------------------------------------------- triples


def triple_scores(
    image: Array, objects: Array, z: float, triples: NDArray[np.int64], backend: str = "numpy"
) -> Array:
    """Image-triangle area (units of z²) of each triple; −1 where the object points are
    (nearly) collinear (object-triangle area ≤ 1e-9 × squared object spread). ``backend`` not
    "numpy": the per-triple arithmetic in C where it is built (the same operations)."""
    # the area test is scale-free: on points centred and divided by their largest offset, so
    # that neither 1e-200- nor 1e200-sized coordinates under- or overflow in the products
    centred = objects - objects.mean(axis=0)
    big = np.abs(centred).max()
    unit = centred / (big if big > 0 else 1.0)
    threshold = 1e-9 * object_spread(unit) ** 2
    if backend != "numpy" and compiled_refine.available():
        return compiled_refine.triple_scores(image, z, unit, triples, threshold)
    # component by component (numpy's per-call cost on length-2 and -3 last axes is that of
    # far larger arrays); the operations, hence the rounding, of the vector form
    i0, i1, i2 = triples[:, 0], triples[:, 1], triples[:, 2]
    v = [image[:, k] / z for k in (0, 1)]
    d1 = [c[i1] - c[i0] for c in v]
    d2 = [c[i2] - c[i0] for c in v]
    area = 0.5 * np.abs(d1[0] * d2[1] - d1[1] * d2[0])
    o = [unit[:, k] for k in range(3)]
    e1 = [c[i1] - c[i0] for c in o]
    e2 = [c[i2] - c[i0] for c in o]
    x = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
    oa = 0.5 * np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    return np.where(oa > threshold, area, -1.0)


def _all_triples(n: int, rng: np.random.Generator) -> NDArray[np.int64]:
    if comb(n, 3) <= MAX_TRIPLES:
        return np.array(list(combinations(range(n), 3)), dtype=np.int64)
    return _random_triples(n, MAX_TRIPLES, rng)


def _random_triples(n: int, count: int, rng: np.random.Generator) -> NDArray[np.int64]:
    """``count`` random triples of distinct indices (rows with a repeated index are redrawn)."""
    parts, have = [], 0
    while have < count:
        draw = rng.integers(0, n, (2 * count, 3))
        distinct = (draw[:, 0] != draw[:, 1]) & (draw[:, 1] != draw[:, 2])
        distinct &= draw[:, 0] != draw[:, 2]
        parts.append(draw.take(np.flatnonzero(distinct), axis=0))  # (a 2-d mask is slower)
        have += parts[-1].shape[0]
    return (parts[0] if len(parts) == 1 else np.concatenate(parts))[:count]


def _largest(score: Array, k: int) -> NDArray[np.int64]:
    """The indices of the ``k`` largest scores, largest first, ties by index: the first ``k``
    of a stable descending argsort, in O(n) (a full sort of 2,000 scores costs a tenth of a
    200-point resection)."""
    if score.size > k and not np.isnan(score).any():  # (the sort puts NaN last, partition not)
        bound = np.partition(score, score.size - k)[score.size - k]
        near = np.flatnonzero(score >= bound)
        return near[np.argsort(-score[near], kind="stable")][:k]
    return np.argsort(-score, kind="stable")[:k]


def _candidates(
    image: Array,
    objects: Array,
    z: float,
    triples: NDArray[np.int64],
    backend: str = "auto",
    options: P3POptions | None = None,
) -> tuple[Array, Array]:
    """All valid P3P poses of the triples: rotations (m, 3, 3), centres (m, 3)."""
    z_all = np.full(triples.shape[0], float(z))
    res = solve_reduced(image[triples], objects[triples], z_all, backend, options)
    return res.rotation[res.valid], res.centre[res.valid]


# -------------------------------------------------------------------------- refinement


def _fit(
    rotation: Array, centre: Array, image: Array, objects: Array, z: float
) -> tuple[Array, float]:
    """Residuals (n, 2) at the pose and their sum of squares (inf if a point is behind):
    eq. 1 as :func:`resection.classical.image_residuals`, for one pose by plain matrix
    products (the generic batched form costs more than the rest of a Gauss–Newton step)."""
    u = (objects - centre) @ rotation  # Rᵀ (X − X0), row by row
    lam = -u[:, 2] / z
    if not np.all(lam > 0):
        return image - u[:, :2], np.inf
    residuals = image - u[:, :2] / lam[:, None]
    return residuals, float(np.vdot(residuals, residuals))


def _step(jac: Array, rhs: Array) -> Array:
    """Gauss–Newton Δp for J Δp ≈ r from the normal equations, equilibrated by the column
    norms √diag(JᵀJ) (metres and radians mix): a 6 × 6 solve, far cheaper than an SVD of the
    2n × 6 matrix. Their squared condition only limits the step's own relative accuracy; the
    fixed point is set by the residuals, which are exact. Where JᵀJ over- or underflows
    (coordinates near 1e±150) or is singular: the SVD route of
    :func:`resection.classical.solve_normal`. NaN where J or r is not finite."""
    if not (np.all(np.isfinite(jac)) and np.all(np.isfinite(rhs))):
        return np.full(jac.shape[1], np.nan)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        normal = jac.T @ jac
        d = np.diag(normal)
        if not (np.all(np.isfinite(normal)) and np.all(d > 1e-280)):
            return solve_normal(jac, rhs)
    norms = np.sqrt(d)
    try:
        step = np.linalg.solve(normal / np.outer(norms, norms), (jac.T @ rhs) / norms)
    except np.linalg.LinAlgError:
        return solve_normal(jac, rhs)
    return step / norms


def _local_design_matrix(rotation: Array, centre: Array, objects: Array, z: float) -> Array:
    """(2n, 6) Jacobian of the image coordinates with respect to (ΔX0 in object space, δω, δφ,
    δκ of R ← R · R_X(δω) R_Y(δφ) R_Z(δκ)): the generated kernel evaluated at δ = 0
    (cos = 1, sin = 0) in the camera frame X' = Rᵀ(X − X0), pose (0, I) — no gimbal lock."""
    d = (objects - centre) @ rotation
    out = _collinearity(d[:, 0], d[:, 1], d[:, 2], z, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
    a = np.empty((d.shape[0], 12))
    for k, column in enumerate(out[3:]):  # (constant entries come back as scalars)
        a[:, k] = column
    a = a.reshape(-1, 6)  # rows x, y of each point, as residuals.reshape(-1)
    a[:, :3] = a[:, :3] @ rotation.T  # ∂/∂X0 in object space: X0' = Rᵀ ΔX0
    return a


def refine(
    rotation: Array,
    centre: Array,
    image: Array,
    objects: Array,
    z: float,
    max_iterations: int = MAX_ITERATIONS,
    backend: str = "auto",
) -> tuple[Array, Array, int, bool]:
    """Gauss–Newton on the collinearity equations from (R, X0); the module docstring's rule.

    ``backend`` "numpy" runs the numpy loop (:func:`_refine_numpy`, the reference); otherwise
    the compiled driver (:func:`resection.compiled_refine.refine`, the same rule in C) where it
    is built, and numpy where it is not or hands over (the SVD route of :func:`_step`).
    Returns (R, X0, iterations, converged).
    """
    if backend != "numpy" and compiled_refine.available():
        spread = object_spread(objects)
        tolerances = (ANGLE_TOLERANCE, CENTRE_TOLERANCE)
        out = compiled_refine.refine(
            rotation, centre, image, objects, z, max_iterations, spread, tolerances, HALVINGS
        )
        if out is not None:
            return out
    return _refine_numpy(rotation, centre, image, objects, z, max_iterations)


def _refine_numpy(
    rotation: Array, centre: Array, image: Array, objects: Array, z: float, max_iterations: int
) -> tuple[Array, Array, int, bool]:
    """:func:`refine` in numpy: (R, X0, iterations, converged)."""
    spread = object_spread(objects)
    residuals, cost = _fit(rotation, centre, image, objects, z)
    for it in range(1, max_iterations + 1):
        a = _local_design_matrix(rotation, centre, objects, z)
        step = _step(a, residuals.reshape(-1))
        if not np.all(np.isfinite(step)):
            return rotation, centre, it - 1, False
        small = (
            np.max(np.abs(step[3:])) <= ANGLE_TOLERANCE
            and np.linalg.norm(step[:3]) <= CENTRE_TOLERANCE * spread
        )
        for _ in range(HALVINGS + 1):
            new_r = rotation @ rotations.opk_to_matrix(step[3:])
            new_c = centre + step[:3]
            new_residuals, new_cost = _fit(new_r, new_c, image, objects, z)
            accepted = new_cost <= cost or (small and new_cost < np.inf)
            if accepted:
                break
            step = step / 2
        if not accepted:  # no step lowers the cost: at the minimum (to rounding)
            return rotation, centre, it - 1, True
        rotation, centre, residuals, cost = new_r, new_c, new_residuals, new_cost
        if small:
            return rotation, centre, it, True
    return rotation, centre, max_iterations, False


def result_statistics(
    rotation: Array,
    centre: Array,
    image: Array,
    objects: Array,
    z: float,
    inliers: NDArray[np.bool_],
    backend: str = "auto",
) -> tuple[Array, Array, float | None, Array | None]:
    """(residuals (n, 2) and λ (n,) of all points, σ0, covariance) at the pose, the last two
    over the inliers: :func:`resection.classical.precision` of the ω-φ-κ design matrix. With
    every point an inlier and ``backend`` not "numpy", residuals and AᵀA come from the
    compiled driver where it is built (:func:`resection.compiled_refine.statistics`)."""
    if backend != "numpy" and inliers.all() and compiled_refine.available():
        opk = rotations.opk_of(rotation)  # (a product of rotations: no check needed)
        out = compiled_refine.statistics(rotation, centre, opk, image, objects, z)
        if out is not None:
            residuals, lam, cost, normal = out
            inverse = compiled_refine.cofactor(normal)  # (None: numpy's pinv)
            return residuals, lam, *precision_from_normal(cost, image.shape[0], normal, inverse)
    residuals, lam = image_residuals(rotation, centre, image, objects, z)  # all points
    jac = design_matrix(rotation, centre, objects[inliers], z)
    return residuals, lam, *precision(residuals[inliers], jac)


# --------------------------------------------------------------------------------- API


def _check_confidence(value: float) -> float:
    v = positive_number(value, "confidence")
    if not v < 1:
        raise ValueError(f"confidence: must be in (0, 1), not {v!r}")
    return v


def _squared_errors(rots: Array, cens: Array, image: Array, objects: Array, z: float) -> Array:
    """Squared reprojection errors (m, n) of every candidate at every point, inf behind the
    camera: u = Rᵀ(X − X0) as one batched matrix product (objects @ R − X0 @ R)."""
    u = objects @ rots - np.einsum("mi,mij->mj", cens, rots)[:, None, :]  # (m, n, 3)
    w = u[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = -z / w  # 1/λ: x = −z u₁/u₃, y = −z u₂/u₃
        e2 = (image[:, 0] - u[..., 0] * scale) ** 2 + (image[:, 1] - u[..., 1] * scale) ** 2
    return np.where((w < 0) & np.isfinite(e2), e2, np.inf)


def _rms_errors(
    rots: Array, cens: Array, image: Array, objects: Array, z: float, backend: str = "auto"
) -> Array:
    """RMS reprojection error (m,) of each candidate over all points, inf where a point is
    behind the camera: :func:`_squared_errors` averaged, or the same in C
    (:func:`resection.compiled_refine.mean_squared_errors`) unless ``backend`` is "numpy"."""
    if rots.shape[0] == 0:
        return np.zeros(0)
    if backend != "numpy" and compiled_refine.available():
        return np.sqrt(compiled_refine.mean_squared_errors(rots, cens, image, objects, z))
    return np.sqrt(np.mean(_squared_errors(rots, cens, image, objects, z), axis=1))


def required_draws(inlier_fraction: float, confidence: float) -> float:
    """Samples of three needed to draw one all-inlier triple with probability ``confidence``
    when a fraction ``inlier_fraction`` of the points are inliers: log(1 − p) / log(1 − w³)."""
    w3 = inlier_fraction**3
    if w3 >= 1.0:
        return 1.0
    if w3 <= 0.0:
        return np.inf
    return float(np.log1p(-confidence) / np.log1p(-w3))


def _ransac_search(
    image: Array,
    objects: Array,
    z: float,
    thr2: float,
    confidence: float,
    max_draws: int,
    rng: np.random.Generator,
    backend: str,
    options: P3POptions | None = None,
) -> tuple[Array, Array, NDArray[np.bool_], int]:
    """Best P3P candidate over random triples drawn in chunks of :data:`CHUNK`, scored all at
    once (:func:`_squared_errors`), until the adaptive rule :func:`required_draws` is met at the
    best inlier fraction so far, or ``max_draws`` triples. Returns (R, X0, inliers, draws);
    R is ``None`` if no triple gave a pose."""
    n = image.shape[0]
    best = (-1, np.inf)
    rotation = centre = inliers = None
    draws = 0
    subset = (
        rng.choice(n, min(n, PRESCORE_POINTS), replace=False) if n > 2 * PRESCORE_POINTS else None
    )
    while draws < max_draws:
        count = min(CHUNK, max_draws - draws)
        triples = _random_triples(n, count, rng)
        draws += count
        triples = triples[triple_scores(image, objects, z, triples, backend) > 0]
        rots, cens = _candidates(image, objects, z, triples, backend, options)
        if rots.shape[0] > PRESCORE_KEEP and n > 2 * PRESCORE_POINTS:
            # preemptive scoring: all candidates on a fixed random subset of the points, the
            # most promising few on all of them (a wrong pose fits few of the subset too)
            sub = _squared_errors(rots, cens, image[subset], objects[subset], z)
            inl_sub = (sub <= thr2).sum(axis=1)
            keep = np.argsort(-inl_sub, kind="stable")[:PRESCORE_KEEP]
            rots, cens = rots[keep], cens[keep]
        if rots.shape[0]:
            e2 = _squared_errors(rots, cens, image, objects, z)
            inl = e2 <= thr2
            counts = inl.sum(axis=1)
            sse = np.where(inl, e2, 0.0).sum(axis=1)
            k = int(np.lexsort((sse, -counts))[0])
            if (counts[k], -sse[k]) > (best[0], -best[1]):
                best = (int(counts[k]), float(sse[k]))
                rotation, centre, inliers = rots[k], cens[k], inl[k]
        if best[0] > 0 and draws >= required_draws(best[0] / n, confidence):
            break
    return rotation, centre, inliers, draws


def _local_optimisation(
    rotation: Array,
    centre: Array,
    image: Array,
    objects: Array,
    z: float,
    thr2: float,
    inliers: NDArray[np.bool_],
    max_iterations: int,
    backend: str = "auto",
) -> tuple[Array, Array, NDArray[np.bool_], int, bool]:
    """Refine on the inliers and re-select them at the refined pose, until the set no longer
    changes (at most :data:`LO_ROUNDS` rounds): the local optimisation of LO-RANSAC."""
    iterations, converged = 0, True
    for rounds in range(1, LO_ROUNDS + 1):
        rotation, centre, more, converged = refine(
            rotation, centre, image[inliers], objects[inliers], z, max_iterations, backend
        )
        iterations += more
        if rounds == LO_ROUNDS:
            break  # (the pose stays the least-squares pose of the inliers returned)
        again = _squared_errors(rotation[None], centre[None], image, objects, z)[0] <= thr2
        if again.sum() < 4 or np.array_equal(again, inliers):
            break
        inliers = again
    return rotation, centre, inliers, iterations, converged


def _mirror_check(
    image: Array,
    objects: Array,
    z: float,
    thr2: float,
    found: int,
    confidence: float,
    max_draws: int,
    seed: int,
    backend: str,
    options: P3POptions | None = None,
) -> None:
    """``ValueError`` when the mirror image (y → −y) has far more inliers than the data: the
    signature of y-down pixel coordinates passed as eq. 1's y-up image coordinates."""
    mirrored = image * np.array([1.0, -1.0])
    rng = np.random.default_rng(seed)
    *_, inl, _ = _ransac_search(
        mirrored, objects, z, thr2, confidence, max_draws, rng, backend, options
    )
    other = 0 if inl is None else int(inl.sum())
    if other >= MIRROR_FACTOR * found and other >= image.shape[0] / 2:
        raise ValueError(
            f"image_points: the mirror image (y → −y) fits {other} points, the data only {found}"
            ": the y axis points down (pixel rows?); eq. 1 needs y up — pass "
            "camera=resection.Camera(fx, fy, cx, cy, y_axis='down') or negate y"
        )


@_validation.exact_image_units(solver_input)
def resect(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: float | None = None,
    principal_point: ArrayLike = (0.0, 0.0),
    ransac: bool = False,
    *,
    threshold: float | None = None,
    ransac_iterations: int = RANSAC_ITERATIONS,
    confidence: float = CONFIDENCE,
    seed: int = 0,
    refine_pose: bool = True,
    max_iterations: int = MAX_ITERATIONS,
    backend: str = "auto",
    options: P3POptions | None = None,
    camera: Camera | None = None,
) -> Resection:
    """Space resection from n ≥ 4 points (route in the module docstring).

    ``image_points`` (n, 2) image coordinates, ``object_points`` (n, 3), ``camera_constant``
    z > 0, ``principal_point`` (x0, y0); convention of eq. 1 (image vector (x − x0, y − y0, −z),
    R image → object). ``camera`` (:class:`resection.Camera`) replaces ``camera_constant`` and
    ``principal_point``: ``image_points`` are then its measurements (e.g. pixels with y down),
    undistorted and converted to eq. 1 first. ``ransac=True`` rejects blunders (``threshold``
    in image units — pixels for a pixel camera — default :data:`THRESHOLD` × z, i.e. 1 mrad
    of view angle, and only with ``ransac=True``; triples drawn with ``seed`` until one
    all-inlier triple has been drawn with probability ``confidence`` at the best inlier
    fraction found, at most ``ransac_iterations``). ``refine_pose=False`` returns the best
    direct (P3P) pose unrefined (``iterations`` = 0). ``backend`` and ``options`` of the P3P
    step, as in :func:`resection.p3p_batch`; ``backend="numpy"`` also keeps the refinement
    and the statistics in numpy (the reference of the compiled path, module docstring).

    Returns a :class:`~resection.classical.Resection` (``rotation``, ``centre``, ``scales``,
    ``residuals`` (n, 2) for all points, ``sigma0``, ``covariance``, ``iterations``,
    ``converged``, ``inliers``). Raises ``ValueError`` naming the argument for bad shapes,
    n < 4, non-finite values, z ≤ 0, collinear object points, bad options, when no
    triple yields a pose with every point in front of the camera, or (``ransac=True``) when
    fewer than half the points are inliers and the mirror image of the data fits far better
    (y-down pixel coordinates passed as eq. 1's y-up ones).
    """
    image_points, camera_constant, principal_point = solver_input(
        camera, image_points, camera_constant, principal_point
    )
    image, objects, z = validate(image_points, object_points, camera_constant, principal_point, 4)
    backend = _validation.choice(backend, "backend", BACKENDS)
    _validation.spread_check(image, objects, z, backend)
    n = image.shape[0]
    ransac = _validation.flag(ransac, "ransac")
    refine_pose = _validation.flag(refine_pose, "refine_pose")
    max_iterations = _validation.iterations(max_iterations)
    seed = _validation.seed(seed)
    try:
        rng = np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"seed: not a valid random seed ({exc})") from None

    if not ransac and threshold is not None:  # (silently ignoring it would hide a mistake)
        raise ValueError("threshold: only used with ransac=True")
    # the RANSAC options are checked with or without RANSAC (they have defaults: a bad value
    # is a mistake either way); the memory cap on the points applies only where RANSAC runs
    conf = _check_confidence(confidence)
    draws = positive_int(ransac_iterations, "ransac_iterations", MAX_RANSAC_ITERATIONS)
    iterations, converged = 0, True
    if ransac:
        thr = THRESHOLD * z if threshold is None else positive_number(threshold, "threshold")
        draws = _validation.ransac_draws(draws, n, CHUNK)
        rotation, centre, inliers, _ = _ransac_search(
            image, objects, z, thr * thr, conf, draws, rng, backend, options
        )
        if rotation is None:
            raise ValueError("image_points: no random triple gave a P3P pose")
        if inliers.sum() < 4:
            raise ValueError(
                f"threshold: only {int(inliers.sum())} points within {thr:g} of the best pose"
            )
        if inliers.sum() < n / 2:
            _mirror_check(image, objects, z, thr * thr, int(inliers.sum()), conf, draws, seed,
                          backend, options)  # fmt: skip
        if refine_pose:
            rotation, centre, inliers, iterations, converged = _local_optimisation(
                rotation, centre, image, objects, z, thr * thr, inliers, max_iterations, backend
            )
    else:
        triples = _all_triples(n, rng)
        score = triple_scores(image, objects, z, triples, backend)
        order = _largest(score, TRIPLES)
        best_triples = triples[order][score[order] > 0]
        rots, cens = _candidates(image, objects, z, best_triples, backend, options)
        rms = _rms_errors(rots, cens, image, objects, z, backend)
        if rots.shape[0] == 0 or not np.isfinite(rms.min()):
            raise ValueError(
                "image_points: no P3P pose on the best triples has every point in front of "
                "the camera (inconsistent data? try ransac=True)"
            )
        best = int(np.argmin(rms))
        rotation, centre = rots[best], cens[best]
        inliers = np.ones(n, dtype=bool)
        if refine_pose:
            rotation, centre, iterations, converged = refine(
                rotation, centre, image, objects, z, max_iterations, backend
            )

    residuals, lam, sigma0, cov = result_statistics(
        rotation, centre, image, objects, z, inliers, backend
    )
    return Resection(
        rotation=rotation,
        centre=centre,
        scales=tuple(lam.tolist()),
        residuals=residuals,
        sigma0=sigma0,
        covariance=cov,
        iterations=iterations,
        converged=converged,
        inliers=inliers,
    )
