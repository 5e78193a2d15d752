"""Rotation conversions: Cayley (eqs. 2–3) ↔ matrix ↔ unit quaternion ↔ ω-φ-κ ↔ axis-angle.

Numpy only, vectorised over leading dimensions: a rotation matrix has shape ``(..., 3, 3)``,
Cayley parameters, quaternions' vector parts, ω-φ-κ triples and axes ``(..., 3)``,
quaternions ``(..., 4)``, angles ``(...)``. Every function returns new float64 arrays.

Conventions
-----------
Rotation matrix
    R maps image-space vectors to object space, as in eq. 1 of the paper:
    object point = projection centre + λ · R · (x, y, −z)ᵀ. All matrices here are *active*
    rotations acting on column vectors, right-handed, det R = +1.

Cayley parameters (eqs. 2–3)
    R = (I − S)⁻¹ (I + S) with S = [[0, −c, b], [c, 0, −a], [−b, a, 0]], so that
    S v = (a, b, c) × v. Written out (the matrix of eq. 16)::

        R = 1/(1 + a² + b² + c²) · [[1 + a² − b² − c², 2(ab − c),         2(ac + b)],
                                    [2(ab + c),         1 − a² + b² − c², 2(bc − a)],
                                    [2(ac − b),         2(bc + a),         1 − a² − b² + c²]]

    (a, b, c) = tan(θ/2) · n for the rotation by θ about the unit axis n; equivalently
    (a, b, c) = (x, y, z) / w for the unit quaternion (w, x, y, z). The parameters do not
    exist for θ = 180° (w = 0) and grow like 2/(π − θ) near it: :func:`matrix_to_cayley`
    and :func:`quaternion_to_cayley` raise ``ValueError`` when π − θ ≤ ``margin``
    (default :data:`CAYLEY_MARGIN` = 1e-6 rad, i.e. |(a, b, c)| ≳ 2·10⁶), rather than
    returning huge, inaccurate or infinite values.

Unit quaternion
    (w, x, y, z), scalar first, Hamilton product (i² = j² = k² = ijk = −1), R v = q v q*.
    q and −q are the same rotation; functions returning a quaternion choose w ≥ 0, and for
    w = 0 exactly (a half turn) the first non-zero of (x, y, z) positive.

ω-φ-κ (photogrammetric standard, Wolf & Dewitt, *Elements of Photogrammetry*; Luhmann,
*Nahbereichsphotogrammetrie*)
    R = R_ω · R_φ · R_κ with the elementary right-handed rotations about the primary axes
    R_ω = R_X(ω) = [[1, 0, 0], [0, cos ω, −sin ω], [0, sin ω, cos ω]],
    R_φ = R_Y(φ) = [[cos φ, 0, sin φ], [0, 1, 0], [−sin φ, 0, cos φ]],
    R_κ = R_Z(κ) = [[cos κ, −sin κ, 0], [sin κ, cos κ, 0], [0, 0, 1]];
    a positive angle turns counter-clockwise when seen from the positive end of its axis.
    This is the image-to-object rotation of eq. 1 (Luhmann's R). Its transpose
    M = Rᵀ = R_Z(κ)ᵀ R_Y(φ)ᵀ R_X(ω)ᵀ is Wolf & Dewitt's object-to-image matrix M, built by
    the sequential rotations ω about the X axis, then φ about the once-rotated Y axis, then
    κ about the twice-rotated Z axis (m11 = cos φ cos κ, m31 = sin φ, m33 = cos ω cos φ).
    Angles in radians; :func:`matrix_to_opk` returns ω, κ ∈ (−π, π], φ ∈ [−π/2, π/2];
    at φ = ±90° (gimbal lock) only ω ± κ is determined and a consistent pair is returned.

Axis-angle
    Rotation by θ about the unit axis n, counter-clockwise seen from the tip of n (Rodrigues:
    R = I + sin θ [n]ₓ + (1 − cos θ) [n]ₓ²). :func:`matrix_to_axis_angle` returns
    θ ∈ [0, π]; for θ = 0 the axis is (1, 0, 0) by convention, for θ = π its sign follows
    the quaternion rule above.

Validation
    Inputs must be real, finite and of the stated shape; matrices must be orthonormal within
    ``tol`` (max |RᵀR − I| ≤ ``tol``, default :data:`ORTHONORMALITY_TOLERANCE`) with
    det R > 0; quaternions must have unit norm within ``tol`` (default
    :data:`UNIT_TOLERANCE`); axes must be non-zero (they are normalised). Violations raise
    ``ValueError`` naming the argument.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CAYLEY_MARGIN",
    "ORTHONORMALITY_TOLERANCE",
    "UNIT_TOLERANCE",
    "axis_angle_to_matrix",
    "cayley_to_matrix",
    "cayley_to_quaternion",
    "matrix_to_axis_angle",
    "matrix_to_cayley",
    "matrix_to_opk",
    "matrix_to_quaternion",
    "opk_to_matrix",
    "quaternion_to_cayley",
    "quaternion_to_matrix",
    "rotation_vector_to_matrix",
    "skew",
]

#: Distance from a half turn (radians) within which Cayley parameters are refused.
CAYLEY_MARGIN = 1e-6
#: Default tolerance on max |RᵀR − I| for matrix inputs.
ORTHONORMALITY_TOLERANCE = 1e-9
#: Default tolerance on | |q| − 1 | for quaternion inputs.
UNIT_TOLERANCE = 1e-9

Array = NDArray[np.float64]


# --- input validation -------------------------------------------------------------------


def _real_array(value: ArrayLike, name: str, tail: tuple[int, ...]) -> Array:
    """``value`` as a finite float64 array whose last dimensions are ``tail``."""
    if isinstance(value, np.ma.MaskedArray):  # (np.asarray would drop the mask)
        raise ValueError(f"{name}: masked arrays are not accepted (fill or compress them first)")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nested sequences, odd objects
        raise ValueError(f"{name} cannot be read as a numeric array: {exc}") from None
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = arr.astype(np.float64)
    k = len(tail)
    if arr.ndim < k or arr.shape[arr.ndim - k :] != tail:
        want = ", ".join(["..."] + [str(t) for t in tail]) if k else "..."
        raise ValueError(f"{name} must have shape ({want}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def _tolerance(value: float, name: str) -> float:
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
    try:  # (an int beyond the float64 range overflows here)
        tol = float(value) if ok else math.nan
    except OverflowError:
        tol = math.nan
    if not (math.isfinite(tol) and tol >= 0):
        raise ValueError(f"{name} must be a finite number ≥ 0, got {value!r:.40}")
    return tol


def _rotation(value: ArrayLike, name: str, tol: float) -> Array:
    """A validated rotation matrix stack (orthonormal within ``tol``, det > 0)."""
    r = _real_array(value, name, (3, 3))
    tol = _tolerance(tol, "tol")
    if r.size == 0:
        return r
    with np.errstate(over="ignore", invalid="ignore"):  # huge entries: err = inf, refused
        err = float(np.abs(np.swapaxes(r, -1, -2) @ r - np.eye(3)).max())
    if not err <= tol:
        raise ValueError(f"{name} is not orthonormal: max |RᵀR − I| = {err:.3g} > tol = {tol:g}")
    det = np.einsum("...i,...i->...", r[..., 0], np.cross(r[..., 1], r[..., 2]))
    if np.any(det <= 0):
        raise ValueError(f"{name} is a reflection (det R = −1), not a rotation")
    return r


def _unit_quaternion(value: ArrayLike, name: str, tol: float) -> Array:
    q = _real_array(value, name, (4,))
    tol = _tolerance(tol, "tol")
    if not tol < 1:  # (|q| within 1 of 1 admits q = 0, which is no rotation: 0/0)
        raise ValueError(f"tol: must be below 1 for a unit quaternion, got {tol!r}")
    with np.errstate(over="ignore"):  # huge entries: norm = inf, refused below
        norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if q.size and not float(np.abs(norm - 1.0).max()) <= tol:
        worst = float(np.abs(norm - 1.0).max())
        raise ValueError(
            f"{name} must be a unit quaternion: max | |q| − 1 | = {worst:.3g} > {tol:g}"
        )
    return q / norm if q.size else q


def _margin(value: float) -> float:
    margin = _tolerance(value, "margin")
    if margin >= np.pi:
        raise ValueError(f"margin must be < π, got {value!r}")
    return margin


# --- quaternion core ---------------------------------------------------------------------


def _canonical(q: Array) -> Array:
    """Choose the sign of q (≡ −q): w > 0, or for w = 0 the first non-zero of x, y, z > 0."""
    lead = q[..., 0].copy()
    for k in (1, 2, 3):
        lead = np.where(lead == 0.0, q[..., k], lead)
    return np.where((lead < 0.0)[..., None], -q, q) + 0.0  # + 0.0 turns −0.0 into 0.0


def _quaternion_matrix(q: Array) -> Array:
    """Rotation matrix of unit quaternions q = (w, x, y, z) (R v = q v q*)."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    rows = [
        [ww + xx - yy - zz, 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), ww - xx + yy - zz, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), ww - xx - yy + zz],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def _matrix_quaternion(r: Array) -> Array:
    """Shepperd's method: build from the largest of 4w², 4x², 4y², 4z² (never below 1)."""
    r00, r01, r02 = r[..., 0, 0], r[..., 0, 1], r[..., 0, 2]
    r10, r11, r12 = r[..., 1, 0], r[..., 1, 1], r[..., 1, 2]
    r20, r21, r22 = r[..., 2, 0], r[..., 2, 1], r[..., 2, 2]
    t = r00 + r11 + r22
    # Row k of this symmetric matrix is 4 q_k q; its diagonal holds 4 q_k² (sum = 4).
    k4 = np.stack(
        [
            np.stack([1 + t, r21 - r12, r02 - r20, r10 - r01], axis=-1),
            np.stack([r21 - r12, 1 + 2 * r00 - t, r01 + r10, r02 + r20], axis=-1),
            np.stack([r02 - r20, r01 + r10, 1 + 2 * r11 - t, r12 + r21], axis=-1),
            np.stack([r10 - r01, r02 + r20, r12 + r21, 1 + 2 * r22 - t], axis=-1),
        ],
        axis=-2,
    )
    diag = np.diagonal(k4, axis1=-2, axis2=-1)
    k = np.argmax(diag, axis=-1)
    row = np.take_along_axis(k4, k[..., None, None], axis=-2)[..., 0, :]
    largest = np.take_along_axis(diag, k[..., None], axis=-1)
    q = row / (2.0 * np.sqrt(largest))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)  # absorbs slight non-orthonormality
    return _canonical(q)


def _half_turn_check(q: Array, name: str, margin: float) -> None:
    """Refuse quaternions (w ≥ 0) whose angle is within ``margin`` of π (eq. 2 undefined)."""
    if q.size == 0:
        return
    vec = np.linalg.norm(q[..., 1:], axis=-1)
    distance = 2.0 * np.arctan2(np.abs(q[..., 0]), vec)  # π − θ
    closest = float(distance.min())
    if closest <= margin:
        raise ValueError(
            f"{name} holds a rotation by {np.degrees(np.pi - closest):.10g}°, within "
            f"margin = {margin:g} rad of 180°: its Cayley parameters (a, b, c) = tan(θ/2)·axis "
            "do not exist or are meaningless (I + R is singular at 180°)"
        )


# --- public API --------------------------------------------------------------------------


def skew(vector: ArrayLike) -> Array:
    """The skew-symmetric matrix S of eq. 3 for (a, b, c): S v = (a, b, c) × v."""
    v = _real_array(vector, "vector", (3,))
    a, b, c = np.moveaxis(v, -1, 0)
    zero = np.zeros_like(a)
    rows = [[zero, -c, b], [c, zero, -a], [-b, a, zero]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def cayley_to_quaternion(cayley: ArrayLike) -> Array:
    """Unit quaternion (w, x, y, z) = (1, a, b, c)/√(1 + a² + b² + c²) of eqs. 2–3 (w > 0)."""
    v = _real_array(cayley, "cayley", (3,))
    q = np.concatenate([np.ones((*v.shape[:-1], 1)), v], axis=-1)
    # Scale before the norm so that huge parameters (near 180°) cannot overflow.
    q = q / np.max(np.abs(q), axis=-1, keepdims=True)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def cayley_to_matrix(cayley: ArrayLike) -> Array:
    """R = (I − S)⁻¹ (I + S) of eq. 2 with S of eq. 3, for ``cayley`` = (a, b, c), (..., 3).

    Defined for every finite (a, b, c), since det(I − S) = 1 + a² + b² + c² > 0. Evaluated
    as the quaternion matrix of (1, a, b, c)/√(1 + a² + b² + c²), which is the explicit
    matrix of eq. 16 with numerator and denominator scaled alike (no overflow for large
    parameters).
    """
    return _quaternion_matrix(cayley_to_quaternion(cayley))


def quaternion_to_cayley(
    quaternion: ArrayLike, *, margin: float = CAYLEY_MARGIN, tol: float = UNIT_TOLERANCE
) -> Array:
    """(a, b, c) = (x, y, z)/w of eqs. 2–3 for unit quaternions (w, x, y, z), (..., 4).

    Raises ``ValueError`` if a rotation is within ``margin`` radians of a half turn (w ≈ 0),
    where the Cayley parameters do not exist.
    """
    q = _canonical(_unit_quaternion(quaternion, "quaternion", tol))
    _half_turn_check(q, "quaternion", _margin(margin))
    return q[..., 1:] / q[..., :1]


def quaternion_to_matrix(quaternion: ArrayLike, *, tol: float = UNIT_TOLERANCE) -> Array:
    """Rotation matrix (..., 3, 3) of unit quaternions (w, x, y, z), (..., 4): R v = q v q*."""
    return _quaternion_matrix(_unit_quaternion(quaternion, "quaternion", tol))


def matrix_to_quaternion(rotation: ArrayLike, *, tol: float = ORTHONORMALITY_TOLERANCE) -> Array:
    """Unit quaternion (w, x, y, z) of rotation matrices (..., 3, 3), by Shepperd's method.

    Accurate for every angle, including 0 and 180°; the sign is canonical (w ≥ 0, see the
    module docstring).
    """
    return _matrix_quaternion(_rotation(rotation, "rotation", tol))


def matrix_to_cayley(
    rotation: ArrayLike, *, margin: float = CAYLEY_MARGIN, tol: float = ORTHONORMALITY_TOLERANCE
) -> Array:
    """Cayley parameters (a, b, c) of eqs. 2–3 for rotation matrices (..., 3, 3).

    The inverse of eq. 2: S = (R − Rᵀ)/(1 + tr R), i.e. (a, b, c) = (x, y, z)/w of the
    rotation's quaternion, which is computed by Shepperd's method for accuracy. Raises
    ``ValueError`` if any rotation is within ``margin`` radians (default 1e-6) of 180°, where
    1 + tr R → 0 and the parameters do not exist.
    """
    q = matrix_to_quaternion(rotation, tol=tol)
    _half_turn_check(q, "rotation", _margin(margin))
    return q[..., 1:] / q[..., :1]


def axis_angle_to_matrix(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Rotation by ``angle`` (radians, (...)) about ``axis`` ((..., 3), non-zero, normalised).

    Counter-clockwise seen from the tip of the axis; computed through the quaternion
    (cos θ/2, sin θ/2 · n), which equals Rodrigues' formula. Leading shapes broadcast.
    """
    n = _real_array(axis, "axis", (3,))
    theta = _real_array(angle, "angle", ())
    biggest = np.max(np.abs(n), axis=-1, keepdims=True)
    if n.size and float(biggest.min()) == 0.0:
        raise ValueError("axis must be non-zero")
    n = n / biggest  # scale first so that the norm cannot overflow or underflow
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    shape = np.broadcast_shapes(n.shape[:-1], theta.shape)
    n = np.broadcast_to(n, (*shape, 3))
    half = np.broadcast_to(theta, shape)[..., None] / 2.0
    return _quaternion_matrix(np.concatenate([np.cos(half), np.sin(half) * n], axis=-1))


def rotation_vector_to_matrix(vector: ArrayLike) -> Array:
    """Rotation of a rotation vector θ·n ((..., 3); OpenCV's rvec): by |v| about v/|v|, the
    identity for v = 0."""
    v = _real_array(vector, "vector", (3,))
    big = np.abs(v).max(axis=-1) if v.size else np.zeros(v.shape[:-1])
    with np.errstate(over="ignore", invalid="ignore"):  # (pre-scaled: no overflow of squares)
        angle = big * np.linalg.norm(v / np.where(big > 0, big, 1.0)[..., None], axis=-1)
    if not np.all(np.isfinite(angle)):
        raise ValueError("vector: its length (the rotation angle) overflows float64")
    safe = np.where(angle > 0, angle, 1.0)[..., None]
    axis = np.where((angle > 0)[..., None], v / safe, [1.0, 0.0, 0.0])
    return axis_angle_to_matrix(axis, angle)


def matrix_to_axis_angle(
    rotation: ArrayLike, *, tol: float = ORTHONORMALITY_TOLERANCE
) -> tuple[Array, Array]:
    """(axis (..., 3), angle (...)) of rotation matrices (..., 3, 3), angle ∈ [0, π].

    θ = 2·atan2(|(x, y, z)|, w) from the Shepperd quaternion: well conditioned at every
    angle, unlike arccos((tr R − 1)/2), which loses half the digits near 0 and near 180°.
    For the identity the axis is (1, 0, 0).
    """
    q = matrix_to_quaternion(rotation, tol=tol)
    vec = q[..., 1:]
    sin_half = np.linalg.norm(vec, axis=-1)
    angle = 2.0 * np.arctan2(sin_half, q[..., 0])
    safe = np.where(sin_half > 0.0, sin_half, 1.0)[..., None]
    axis = np.where((sin_half > 0.0)[..., None], vec / safe, np.array([1.0, 0.0, 0.0]))
    return axis, angle


def _elementary(angle: Array, axis: int) -> Array:
    """Right-handed rotation about coordinate axis 0 (X), 1 (Y) or 2 (Z)."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.zeros((*angle.shape, 3, 3))
    i, j = [k for k in range(3) if k != axis]
    r[..., axis, axis] = 1.0
    r[..., i, i] = c
    r[..., j, j] = c
    # About Y the sine signs are swapped: Z × X = Y keeps the right-hand rule.
    sign = -1.0 if axis == 1 else 1.0
    r[..., i, j] = -sign * s
    r[..., j, i] = sign * s
    return r


def opk_to_matrix(angles: ArrayLike) -> Array:
    """R = R_X(ω) R_Y(φ) R_Z(κ) (image to object, eq. 1) for ``angles`` = (ω, φ, κ), (..., 3).

    Radians; the photogrammetric convention stated in the module docstring.
    """
    opk = _real_array(angles, "angles", (3,))
    omega, phi, kappa = np.moveaxis(opk, -1, 0)
    return _elementary(omega, 0) @ _elementary(phi, 1) @ _elementary(kappa, 2)


def matrix_to_opk(rotation: ArrayLike, *, tol: float = ORTHONORMALITY_TOLERANCE) -> Array:
    """(ω, φ, κ) (..., 3) with R = R_X(ω) R_Y(φ) R_Z(κ); ω, κ ∈ (−π, π], φ ∈ [−π/2, π/2].

    φ = atan2(r13, √(r11² + r12²)) stays accurate near ±90°; κ is taken from
    R_X(ω)ᵀ R = R_Y(φ) R_Z(κ) with the ω actually chosen, so the three angles reproduce R
    even at gimbal lock (φ = ±90°), where only ω ± κ is determined.
    """
    return opk_of(_rotation(rotation, "rotation", tol))


def opk_of(r: Array) -> Array:
    """:func:`matrix_to_opk` of rotation matrices ``r`` (..., 3, 3) already known to be
    rotations (no checks: for the solvers' own results)."""
    # + 0.0 turns −0.0 into 0.0 so that exact gimbal lock gives ω = 0 rather than π.
    omega = np.arctan2(-r[..., 1, 2] + 0.0, r[..., 2, 2] + 0.0)
    phi = np.arctan2(r[..., 0, 2], np.hypot(r[..., 0, 0], r[..., 0, 1]))
    co, so = np.cos(omega), np.sin(omega)
    kappa = np.arctan2(co * r[..., 1, 0] + so * r[..., 2, 0], co * r[..., 1, 1] + so * r[..., 2, 1])
    return np.stack([omega, phi, kappa], axis=-1)
