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

With ``ransac=True`` (for data with blunders) step 1 draws ``ransac_iterations`` random
triples (``numpy.random.default_rng(seed)``, so deterministic), solves them all at once, and
keeps the candidate with the most points whose reprojection error is ≤ ``threshold``
(default :data:`THRESHOLD` × z, i.e. 1 mrad of view angle; ties: smaller sum of squared
errors of the inliers); refinement uses the inliers, the inlier set is re-evaluated once at
the refined pose (and refined again if it changed).

Residuals everywhere (scoring, refinement, result) are :func:`resection.classical.image_residuals`
of eq. 1, computed once per pose: the refinement's right-hand side is the residual vector of
the cost evaluation that accepted the pose; the result's residuals (all points) are also the
ones σ0 (redundancy 2n − 6) and the covariance of (X0, Y0, Z0, ω, φ, κ) are formed from, over
the points used (the inliers), by :func:`resection.classical.precision`.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import _validation, rotations
from resection._validation import positive_int, positive_number
from resection.classical import (
    Resection,
    collinearity,
    design_matrix,
    image_residuals,
    object_spread,
    precision,
    solve_normal,
    validate,
)
from resection.p3p import p3p_batch

Array = NDArray[np.float64]

TRIPLES = 4
MAX_TRIPLES = 2000
MAX_ITERATIONS = 20
ANGLE_TOLERANCE = 1e-9
CENTRE_TOLERANCE = 1e-9
HALVINGS = 4
THRESHOLD = 1e-3
RANSAC_ITERATIONS = 200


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


def triple_scores(image: Array, objects: Array, z: float, triples: NDArray[np.int64]) -> Array:
    """Image-triangle area (units of z²) of each triple; −1 where the object points are
    (nearly) collinear (object-triangle area ≤ 1e-9 × squared object spread)."""
    v = image[triples] / z  # (m, 3, 2)
    d1, d2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    # the area test is scale-free: on points centred and divided by their largest offset, so
    # that neither 1e-200- nor 1e200-sized coordinates under- or overflow in the products
    centred = objects - objects.mean(axis=0)
    big = np.abs(centred).max()
    unit = centred / (big if big > 0 else 1.0)
    o = unit[triples]
    oa = 0.5 * np.linalg.norm(np.cross(o[:, 1] - o[:, 0], o[:, 2] - o[:, 0]), axis=-1)
    spread = object_spread(unit) ** 2
    return np.where(oa > 1e-9 * spread, area, -1.0)


def _all_triples(n: int, rng: np.random.Generator) -> NDArray[np.int64]:
    if comb(n, 3) <= MAX_TRIPLES:
        return np.array(list(combinations(range(n), 3)), dtype=np.int64)
    return _random_triples(n, MAX_TRIPLES, rng)


def _random_triples(n: int, count: int, rng: np.random.Generator) -> NDArray[np.int64]:
    """``count`` random triples of distinct indices (rows with a repeated index are redrawn)."""
    out = np.zeros((0, 3), dtype=np.int64)
    while out.shape[0] < count:
        draw = rng.integers(0, n, (2 * count, 3))
        distinct = (draw[:, 0] != draw[:, 1]) & (draw[:, 1] != draw[:, 2])
        distinct &= draw[:, 0] != draw[:, 2]
        out = np.concatenate([out, draw[distinct]])
    return out[:count]


def _candidates(
    image: Array, objects: Array, z: float, triples: NDArray[np.int64], backend: str = "auto"
) -> tuple[Array, Array]:
    """All valid P3P poses of the triples: rotations (m, 3, 3), centres (m, 3)."""
    res = p3p_batch(image[triples], objects[triples], z, backend=backend)
    return res.rotation[res.valid], res.centre[res.valid]


# -------------------------------------------------------------------------- refinement


def _fit(
    rotation: Array, centre: Array, image: Array, objects: Array, z: float
) -> tuple[Array, float]:
    """Residuals (n, 2) at the pose and their sum of squares (inf if a point is behind)."""
    residuals, lam = image_residuals(rotation, centre, image, objects, z)
    if not np.all(lam > 0):
        return residuals, np.inf
    return residuals, float(np.sum(residuals**2))


def _local_design_matrix(rotation: Array, centre: Array, objects: Array, z: float) -> Array:
    """(2n, 6) Jacobian of the image coordinates with respect to (ΔX0 in object space, δω, δφ,
    δκ of R ← R · R_X(δω) R_Y(δφ) R_Z(δκ)): the generated kernel evaluated at δ = 0 in the
    camera frame X' = Rᵀ(X − X0), pose (0, I) — no gimbal lock."""
    zero = np.zeros(3)
    _, _, jac = collinearity((objects - centre) @ rotation, zero, zero, z)
    a = jac.reshape(-1, 6).copy()
    a[:, :3] = a[:, :3] @ rotation.T  # ∂/∂X0 in object space: X0' = Rᵀ ΔX0
    return a


def refine(
    rotation: Array,
    centre: Array,
    image: Array,
    objects: Array,
    z: float,
    max_iterations: int = MAX_ITERATIONS,
) -> tuple[Array, Array, int, bool]:
    """Gauss–Newton on the collinearity equations from (R, X0); the module docstring's rule.

    Returns (R, X0, iterations, converged).
    """
    spread = object_spread(objects)
    residuals, cost = _fit(rotation, centre, image, objects, z)
    for it in range(1, max_iterations + 1):
        a = _local_design_matrix(rotation, centre, objects, z)
        step = solve_normal(a, residuals.reshape(-1))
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


# --------------------------------------------------------------------------------- API


@_validation.exact_image_units
def resect(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: float,
    principal_point: ArrayLike = (0.0, 0.0),
    ransac: bool = False,
    *,
    threshold: float | None = None,
    ransac_iterations: int = RANSAC_ITERATIONS,
    seed: int = 0,
    refine_pose: bool = True,
    max_iterations: int = MAX_ITERATIONS,
    backend: str = "auto",
) -> Resection:
    """Space resection from n ≥ 4 points (route in the module docstring).

    ``image_points`` (n, 2) image coordinates, ``object_points`` (n, 3), ``camera_constant``
    z > 0, ``principal_point`` (x0, y0); convention of eq. 1 (image vector (x − x0, y − y0, −z),
    R image → object). ``ransac=True`` rejects blunders (``threshold`` in image units,
    default 0.001 z, and only with ``ransac=True``; ``ransac_iterations`` triples drawn with
    ``seed``). ``refine_pose=False`` returns the best direct (P3P) pose unrefined
    (``iterations`` = 0). ``backend`` of the P3P step, as in :func:`resection.p3p_batch`.

    Returns a :class:`~resection.classical.Resection` (``rotation``, ``centre``, ``scales``,
    ``residuals`` (n, 2) for all points, ``sigma0``, ``covariance``, ``iterations``,
    ``converged``, ``inliers``). Raises ``ValueError`` naming the argument for bad shapes,
    n < 4, non-finite values, z ≤ 0, collinear object points, bad options, or when no
    triple yields a pose with every point in front of the camera.
    """
    image, objects, z = validate(image_points, object_points, camera_constant, principal_point, 4)
    _validation.spread_check(image, objects, z)
    n = image.shape[0]
    ransac = _validation.flag(ransac, "ransac")
    refine_pose = _validation.flag(refine_pose, "refine_pose")
    max_iterations = positive_int(max_iterations, "max_iterations")
    try:
        rng = np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"seed: not a valid random seed ({exc})") from None

    if not ransac and threshold is not None:  # (silently ignoring it would hide a mistake)
        raise ValueError("threshold: only used with ransac=True")
    if ransac:
        thr = THRESHOLD * z if threshold is None else positive_number(threshold, "threshold")
        draws = _validation.ransac_draws(ransac_iterations, n)
        triples = _random_triples(n, draws, rng)
        triples = triples[triple_scores(image, objects, z, triples) > 0]
        rots, cens = _candidates(image, objects, z, triples, backend)
        if rots.shape[0] == 0:
            raise ValueError("image_points: no random triple gave a P3P pose")
        err = _errors(rots, cens, image, objects, z)
        inl = err <= thr
        count = inl.sum(axis=1)
        sse = np.where(inl, err, 0.0) ** 2
        order = np.lexsort((sse.sum(axis=1), -count))
        best = int(order[0])
        inliers = inl[best]
        if inliers.sum() < 4:
            raise ValueError(
                f"threshold: only {int(inliers.sum())} points within {thr:g} of the best pose"
            )
        rotation, centre = rots[best], cens[best]
    else:
        triples = _all_triples(n, rng)
        score = triple_scores(image, objects, z, triples)
        order = np.argsort(-score, kind="stable")
        best_triples = triples[order[:TRIPLES]][score[order[:TRIPLES]] > 0]
        rots, cens = _candidates(image, objects, z, best_triples, backend)
        err = _errors(rots, cens, image, objects, z) if rots.shape[0] else np.zeros((0, n))
        rms = np.sqrt(np.mean(err**2, axis=1)) if rots.shape[0] else np.zeros(0)
        if rots.shape[0] == 0 or not np.isfinite(rms.min()):
            raise ValueError(
                "image_points: no P3P pose on the best triples has every point in front of "
                "the camera (inconsistent data? try ransac=True)"
            )
        best = int(np.argmin(rms))
        rotation, centre = rots[best], cens[best]
        inliers = np.ones(n, dtype=bool)

    iterations, converged = 0, True
    if refine_pose:
        rotation, centre, iterations, converged = refine(
            rotation, centre, image[inliers], objects[inliers], z, max_iterations
        )
    residuals, lam = image_residuals(rotation, centre, image, objects, z)  # all points
    if refine_pose and ransac:
        again = _point_errors(residuals, lam) <= thr
        if again.sum() >= 4 and not np.array_equal(again, inliers):
            inliers = again
            rotation, centre, more, converged = refine(
                rotation, centre, image[inliers], objects[inliers], z, max_iterations
            )
            iterations += more
            residuals, lam = image_residuals(rotation, centre, image, objects, z)  # new pose
    jac = design_matrix(rotation, centre, objects[inliers], z)
    sigma0, cov = precision(residuals[inliers], jac)
    return Resection(
        rotation=rotation,
        centre=centre,
        scales=tuple(float(v) for v in lam),
        residuals=residuals,
        sigma0=sigma0,
        covariance=cov,
        iterations=iterations,
        converged=converged,
        inliers=inliers,
    )
