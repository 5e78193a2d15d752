"""The classical space resection: collinearity equations linearised in ω-φ-κ, iterated.

This is the method the paper compares against (section 6). The collinearity equations
(eq. 1 solved for the image coordinates, R = R_X(ω) R_Y(φ) R_Z(κ) image → object)

    x = −z u₁/u₃,   y = −z u₂/u₃,   u = Rᵀ (X − X0),

are expanded in a first-order Taylor series about approximate values of the six unknowns
p = (X0, Y0, Z0, ω, φ, κ); the linear least-squares problem A Δp ≈ l (A the 2n × 6 design
matrix, l = observed − computed image coordinates) is solved and the approximations improved,
p ← p + Δp, until the corrections vanish. A and the computed coordinates come from the
generated kernel :func:`resection._generated.classical.collinearity` (derived in
``derivations.classical``), evaluated in the reduced coordinates X − X0 so that UTM-sized
coordinates do not cancel.

Stopping rule (:func:`resect_classical`): converged when, after a step,
max(|Δω|, |Δφ|, |Δκ|) ≤ ``angle_tolerance`` (rad) and |ΔX0| ≤ ``centre_tolerance`` × d, d the
RMS distance of the object points from their centroid; not converged when ``max_iterations``
steps pass, an iterate is not finite, the centre runs away (farther than
:data:`DIVERGENCE` × d from the object centroid), or the converged pose has points behind the
camera (λ ≤ 0). The result says which (``converged``) — it never pretends.

Statistics of every result: residuals v = observed − computed (n, 2), σ0 = √(vᵀv / (2n − 6))
and the covariance σ0² (AᵀA)⁻¹ of (X0, Y0, Z0, ω, φ, κ) (angles in radians), A at the
solution (``None`` when 2n − 6 = 0).

Every residual of :mod:`resection.n_point` (its refinement and the reported statistics) and the
statistics of every result are :func:`image_residuals`, i.e. the projection :func:`reproject`
of eq. 1; the generated kernel supplies the design matrices, and :func:`resect_classical`
iterates on the kernel's own computed coordinates (the textbook linearisation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import _validation, rotations
from resection._generated.classical import collinearity as _collinearity
from resection._validation import finite_array
from resection.pose import Pose

Array = NDArray[np.float64]

MAX_ITERATIONS = 50
ANGLE_TOLERANCE = 1e-10
CENTRE_TOLERANCE = 1e-10
#: A centre farther than this × the object spread from the object centroid has diverged.
DIVERGENCE = 1e6
#: Object points count as collinear when their second singular value is below this × the first.
COLLINEAR_TOLERANCE = 1e-9
#: Extent of the object points (largest offset from their centroid) accepted: the collinearity
#: equations square coordinate offsets, which underflow below ~1.5e-154 and overflow above
#: ~1.3e154.
MIN_OBJECT_SIZE, MAX_OBJECT_SIZE = 1e-150, 1e150


@dataclass(frozen=True, eq=False)  # (as Pose: arrays have no plain ==)
class Resection(Pose):
    """A resection result: the :class:`~resection.pose.Pose` (``rotation`` image → object of
    eq. 1, ``centre``; ``scales`` = λ of every point) and its least-squares statistics.

    ``residuals`` (n, 2) observed − computed image coordinates (image units);
    ``sigma0`` a-posteriori standard deviation of unit weight, redundancy 2n − 6 (``None`` at
    redundancy 0); ``covariance`` (6, 6) of (X0, Y0, Z0, ω, φ, κ), ω-φ-κ of ``rotation`` in
    radians (``None`` at redundancy 0; meaningless near φ = ±90°, where ω and κ are not
    separately defined — the pose itself is unaffected); ``iterations`` Gauss–Newton steps taken;
    ``converged`` whether the stopping rule was met; ``inliers`` (n,) bool mask of the points
    used (all ``True`` unless RANSAC rejected some).
    """

    residuals: Array | None = None
    sigma0: float | None = None
    covariance: Array | None = None
    iterations: int = 0
    converged: bool = True
    inliers: NDArray[np.bool_] | None = None

    @property
    def parameters(self) -> Array:
        """(X0, Y0, Z0, ω, φ, κ), the order of :attr:`covariance`."""
        return np.concatenate([self.centre, self.opk])

    @property
    def standard_deviations(self) -> Array | None:
        """√diag(covariance), or ``None``."""
        if self.covariance is None:
            return None
        return np.sqrt(np.diag(self.covariance))


# ------------------------------------------------------------------------------- validation


def validate(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: float,
    principal_point: ArrayLike,
    minimum: int,
) -> tuple[Array, Array, float]:
    """Checked (reduced image (n, 2), object (n, 3), z); ``ValueError`` naming the argument."""
    image = finite_array(image_points, "image_points", (None, 2), free="n")
    n = image.shape[0]
    objects = finite_array(object_points, "object_points", (None, 3), free="n")
    if objects.shape[0] != n:
        raise ValueError(f"object_points: {objects.shape[0]} points for {n} image points")
    if n < minimum:
        raise ValueError(f"image_points: at least {minimum} points needed, got {n}")
    z = float(finite_array(camera_constant, "camera_constant", ()))
    if z <= 0:
        raise ValueError("camera_constant: must be positive")
    pp = finite_array(principal_point, "principal_point", (2,))
    if np.all(image == image[0]):
        raise ValueError("image_points: all points coincide: no resection")
    centred = objects - objects.mean(axis=0)
    big = np.abs(centred).max()
    if 0 < big < MIN_OBJECT_SIZE or big > MAX_OBJECT_SIZE:
        raise ValueError(
            f"object_points: they span {big:.1e} units, outside [{MIN_OBJECT_SIZE:.0e}, "
            f"{MAX_OBJECT_SIZE:.0e}], where the squares in the collinearity equations under- or "
            "overflow: rescale the coordinates"
        )
    # scale-invariant collinearity test (the SVD of 1e-200-sized values underflows)
    sv = np.linalg.svd(centred / big if big > 0 else centred, compute_uv=False)
    if not sv[0] > 0 or sv[1] <= COLLINEAR_TOLERANCE * sv[0]:
        raise ValueError("object_points: the points are collinear (or coincide): no resection")
    repeated = repeated_rows(objects)
    if repeated is not None:
        i, j = repeated
        raise ValueError(
            f"object_points: rows {i + 1} and {j + 1} coincide (the same point twice): each "
            "object point may appear once (a repeated point adds no geometry; with three "
            "distinct points the pose is one of up to four)"
        )
    return image - pp, objects, z


def repeated_rows(points: Array) -> tuple[int, int] | None:
    """The first pair of row indices (i < j) of ``points`` (n, k) that hold the same values
    (−0.0 and 0.0 alike), or ``None``."""
    rows = points + 0.0  # −0.0 → 0.0
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    later = np.flatnonzero(first[inverse] != np.arange(rows.shape[0]))
    if later.size == 0:
        return None
    j = int(later[0])
    return int(first[inverse[j]]), j


# ----------------------------------------------------------------------------- the kernel


def object_spread(objects: Array) -> float:
    """RMS distance of the object points from their centroid (the length scale of tolerances),
    from pre-scaled offsets (their squares would overflow at 1e200, underflow at 1e-200)."""
    centred = objects - objects.mean(axis=0)
    big = float(np.abs(centred).max()) if centred.size else 0.0
    if not big > 0:
        return 0.0 if big == 0 else float("nan")
    unit = centred / big
    # Σ over the coordinates column by column: the operations of np.sum(unit ** 2, axis=1)
    # (left to right), without numpy's per-call cost of a length-3 reduction
    squares = unit[:, 0] * unit[:, 0]
    for k in range(1, unit.shape[1]):
        squares = squares + unit[:, k] * unit[:, k]
    return big * float(np.sqrt(np.mean(squares)))


def reproject(rotation: Array, centre: Array, objects: Array, z: float) -> tuple[Array, Array]:
    """Computed image coordinates (..., n, 2) and scale factors λ (..., n) of the object points
    (n, 3) at poses R (..., 3, 3), X0 (..., 3): eq. 1 solved for the image point.

    Eq. 1, X = X0 + λ R (x, y, −z)ᵀ, multiplied by Rᵀ: u = Rᵀ (X − X0) = λ (x, y, −z), so
    λ = −u₃/z and (x, y) = (u₁, u₂)/λ — the collinearity equations x = −z u₁/u₃, y = −z u₂/u₃.
    A point behind the camera has λ ≤ 0; its coordinates are still returned (±inf or NaN at
    λ = 0), callers decide.
    """
    u = np.einsum("...ji,...nj->...ni", rotation, objects - centre[..., None, :])
    lam = -u[..., 2] / z
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = u[..., :2] / lam[..., None]
    return xy, lam


def image_residuals(
    rotation: Array, centre: Array, image: Array, objects: Array, z: float
) -> tuple[Array, Array]:
    """Residuals v = observed − computed image coordinates (..., n, 2) of eq. 1 at poses
    (..., 3, 3), (..., 3) (:func:`reproject`), and the scale factors λ (..., n)."""
    xy, lam = reproject(rotation, centre, objects, z)
    return image - xy, lam


def collinearity(objects: Array, centre: Array, opk: Array, z: float) -> tuple[Array, Array, Array]:
    """Computed image coordinates (n, 2), scale factors λ (n,), design matrix (n, 2, 6).

    Columns of the design matrix: ∂/∂(X0, Y0, Z0, ω, φ, κ). Generated kernel, which takes the
    reduced coordinates X − X0 (formed here, once per point, as in :func:`reproject`).
    """
    c, s = np.cos(opk), np.sin(opk)
    d = objects - centre
    out = _collinearity(d[:, 0], d[:, 1], d[:, 2], z, c[0], c[1], c[2], s[0], s[1], s[2])
    n = objects.shape[0]
    xy = np.stack([np.broadcast_to(out[0], n), np.broadcast_to(out[1], n)], axis=-1)
    jac = np.stack([np.broadcast_to(v, n) for v in out[3:]], axis=-1).reshape(n, 2, 6)
    return xy, np.broadcast_to(out[2], n).copy(), jac


def column_norms(jac: Array) -> Array:
    """Euclidean norm of each column of ``jac`` (1 for a zero column), without overflow or
    underflow of the squares (the centre columns scale as 1/object size: 1e170 for 1e-170-sized
    coordinates)."""
    top = np.abs(jac).max(axis=0)
    top = np.where(top > 0, top, 1.0)
    norms = top * np.linalg.norm(jac / top, axis=0)
    return np.where(norms > 0, norms, 1.0)


def solve_normal(jac: Array, rhs: Array) -> Array:
    """Least-squares Δp for J Δp ≈ r (column-equilibrated: metres and radians mix); NaN where
    J or r is not finite (the callers stop there and report non-convergence)."""
    if not (np.all(np.isfinite(jac)) and np.all(np.isfinite(rhs))):
        return np.full(jac.shape[1], np.nan)
    norms = column_norms(jac)
    step, *_ = np.linalg.lstsq(jac / norms, rhs, rcond=None)
    return step / norms


def design_matrix(rotation: Array, centre: Array, objects: Array, z: float) -> Array:
    """∂(x, y)/∂(X0, Y0, Z0, ω, φ, κ) (n, 2, 6) at the pose, ω-φ-κ those of R (generated kernel)."""
    return collinearity(objects, centre, rotations.matrix_to_opk(rotation, tol=1e-6), z)[2]


def precision(residuals: Array, jac: Array) -> tuple[float | None, Array | None]:
    """(σ0, covariance of (X0, Y0, Z0, ω, φ, κ)) from the residuals (n, 2) and the design
    matrix (n, 2, 6) at the solution; ``(None, None)`` at redundancy 2n − 6 ≤ 0."""
    redundancy = 2 * residuals.shape[0] - 6
    if redundancy <= 0:
        return None, None
    sigma0 = float(np.sqrt(np.sum(residuals**2) / redundancy))
    a = jac.reshape(-1, 6)
    norms = column_norms(a)
    an = a / norms
    with np.errstate(all="ignore"):
        qn = np.linalg.pinv(an.T @ an)
    cov = sigma0**2 * qn / np.outer(norms, norms)
    return sigma0, cov


def precision_from_normal(
    sum_of_squares: float, points: int, normal: Array, inverse: Array | None = None
) -> tuple[float | None, Array | None]:
    """:func:`precision` from the sum of squared residuals of ``points`` points and the normal
    matrix N = AᵀA (6, 6) (finite, diagonal > 0): equilibrated by √diag(N) as the column
    norms there, pseudo-inverted — or ``inverse`` = N⁻¹ where the caller has it already;
    ``(None, None)`` at redundancy 2n − 6 ≤ 0."""
    redundancy = 2 * points - 6
    if redundancy <= 0:
        return None, None
    sigma0 = float(np.sqrt(sum_of_squares / redundancy))
    if inverse is not None:
        return sigma0, sigma0**2 * inverse
    norms = np.sqrt(np.diag(normal))
    outer = np.outer(norms, norms)
    with np.errstate(all="ignore"):
        qn = np.linalg.pinv(normal / outer)
    return sigma0, sigma0**2 * qn / outer


def statistics(
    image: Array, objects: Array, centre: Array, rotation: Array, z: float
) -> tuple[Array, Array, float | None, Array | None]:
    """(residuals (n, 2), λ (n,), σ0, covariance of (X0, Y0, Z0, ω, φ, κ)) at a pose."""
    residuals, lam = image_residuals(rotation, centre, image, objects, z)
    sigma0, cov = precision(residuals, design_matrix(rotation, centre, objects, z))
    return residuals, lam, sigma0, cov


# ------------------------------------------------------------------------ classical method


def resect_classical(
    image_points: ArrayLike,
    object_points: ArrayLike,
    camera_constant: float,
    initial_centre: ArrayLike,
    initial_opk: ArrayLike,
    principal_point: ArrayLike = (0.0, 0.0),
    *,
    max_iterations: int = MAX_ITERATIONS,
    angle_tolerance: float = ANGLE_TOLERANCE,
    centre_tolerance: float = CENTRE_TOLERANCE,
) -> Resection:
    """Classical resection: Gauss–Newton on the Taylor-linearised collinearity equations.

    ``image_points`` (n, 2), ``object_points`` (n, 3), n ≥ 3; ``camera_constant`` z > 0;
    ``initial_centre`` (3,) and ``initial_opk`` (ω, φ, κ) in radians: the approximate values
    the method needs. Returns a :class:`Resection` whose ``converged`` flag reports the
    stopping rule of the module docstring; the pose is the last finite iterate (never NaN).
    Raises ``ValueError`` naming the argument for bad input.
    """
    image, objects, z = validate(image_points, object_points, camera_constant, principal_point, 3)
    centre = finite_array(initial_centre, "initial_centre", (3,)).copy()
    opk = finite_array(initial_opk, "initial_opk", (3,)).copy()
    max_iterations = _validation.iterations(max_iterations)
    angle_tolerance = _validation.positive_number(angle_tolerance, "angle_tolerance")
    centre_tolerance = _validation.positive_number(centre_tolerance, "centre_tolerance")
    centroid = objects.mean(axis=0)
    spread = object_spread(objects)
    converged = False
    iterations = 0
    for _ in range(int(max_iterations)):
        with np.errstate(all="ignore"):
            xy, _, jac = collinearity(objects, centre, opk, z)
            rhs = (image - xy).reshape(-1)
            a = jac.reshape(-1, 6)
            if not (np.all(np.isfinite(rhs)) and np.all(np.isfinite(a))):
                break
            step = solve_normal(a, rhs)
        if not np.all(np.isfinite(step)):
            break
        centre = centre + step[:3]
        opk = opk + step[3:]
        iterations += 1
        if np.linalg.norm(centre - centroid) > DIVERGENCE * spread:
            break  # ran away: the iteration diverges
        if (
            np.max(np.abs(step[3:])) <= angle_tolerance
            and np.linalg.norm(step[:3]) <= centre_tolerance * spread
        ):
            converged = True
            break
    rotation = rotations.opk_to_matrix(opk)
    residuals, lam, sigma0, cov = statistics(image, objects, centre, rotation, z)
    if not np.all(lam > 0):
        converged = False
    return Resection(
        rotation=rotation,
        centre=centre,
        scales=tuple(float(v) for v in lam),
        residuals=residuals,
        sigma0=sigma0,
        covariance=cov,
        iterations=iterations,
        converged=converged,
        inliers=np.ones(image.shape[0], dtype=bool),
    )
