"""Arithmetic that gives the same bits on every CPU, for the studies of the lecture.

Some figures of the lecture count trials on either side of a decision that rounding can move:
the basin of convergence of the classical method (notebook 07) is a fractal near its edge, and
a start that lands there converges on one machine and diverges on another if a single bit of
one iterate differs. Such a count is reproducible only if every iterate is.

What makes float64 results differ between machines running the same code:

- BLAS (``@``, ``np.dot``, ``np.linalg.norm``, ``solve``, ``lstsq``, ``svd``): OpenBLAS picks a
  kernel per CPU (Haswell, SkylakeX, Prescott …) with its own blocking and fused multiply-adds;
- libm (``math.sin``, ``np.sin``, ``np.arctan2`` …): glibc picks FMA variants where the CPU has
  FMA, which round differently in the last bit;
- numpy's own SIMD loops for transcendental functions (``np.exp``, ``np.log``), dispatched per
  CPU (AVX2, AVX-512).

What does not: numpy's elementwise ``+ − × ÷`` and ``sqrt``, which IEEE 754 rounds correctly
whatever the SIMD path, and comparisons, ``rint``, ``abs``, ``where``. A formula written with
those alone, each sum in a fixed order, gives the same bits everywhere. That is all this
module uses: sine and cosine by Cody–Waite reduction and Taylor polynomials, products of
small stacked matrices summed in index order, and a Cholesky solve of stacked normal
equations. ``tests/test_reproducible.py`` checks the accuracy against mpmath; the CI step that
re-runs the notebooks on another BLAS kernel, SIMD level and libm checks the bits.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# π/2 in parts (fdlibm's pio2_1, pio2_2, pio2_3 of 33 significant bits, and pio2_3t): k·P1 and
# k·P2 are exact for |k| < 2²⁰, so x − k·π/2 keeps its accuracy over the whole domain, near the
# zeros of sine and cosine too.
_P1 = 1.57079632673412561417e00
_P2 = 6.07710050630396597660e-11
_P3 = 2.02226624871116645580e-21
_P4 = 8.47842766036889956997e-32
#: |x| above this is refused: k·P1 would no longer be exact.
MAX_ANGLE = 2.0**19 * _P1
# Taylor coefficients of sin r / r − 1 and cos r − 1 in powers of r² (|r| ≤ π/4: the first
# omitted terms are below 1e-19 relative); Python rounds each quotient correctly.
_SIN = tuple((-1) ** j / math.factorial(2 * j + 1) for j in range(1, 10))
_COS = tuple((-1) ** j / math.factorial(2 * j) for j in range(1, 11))
# atan u / u − 1 in powers of u² (|u| ≤ tan(π/8) ≈ 0.414: the first omitted term is below
# 1e-19 relative); tan(π/8) = √2 − 1 and the multiples of π as the nearest doubles.
_ATAN = tuple((-1) ** j / (2 * j + 1) for j in range(1, 25))
_TAN_PI_8 = math.sqrt(2.0) - 1.0
_PI_4, _PI_2 = math.pi / 4, math.pi / 2


def _horner(coefficients: tuple[float, ...], t: Array) -> Array:
    """Σ_j c_j t^(j+1) (j from 0), by Horner's rule from the highest power."""
    acc = np.full_like(t, coefficients[-1])
    for c in reversed(coefficients[:-1]):
        acc = acc * t + c
    return acc * t


def sincos(x: ArrayLike) -> tuple[Array, Array]:
    """(sin x, cos x) elementwise, within 2 units in the last place, the same bits on every CPU.

    ``x`` in radians; NaN for both where x is not finite or |x| > :data:`MAX_ANGLE` (about
    8.2e5: an iterate that ran away). x = k·π/2 + r with |r| ≤ π/4; sin r and cos r from their
    Taylor series; the quadrant k mod 4 permutes and negates them.
    """
    x = np.asarray(x, dtype=np.float64)
    inside = np.abs(x) <= MAX_ANGLE
    x = np.where(inside, x, 0.0)
    k = np.rint(x * (2.0 / math.pi))
    r = (((x - k * _P1) - k * _P2) - k * _P3) - k * _P4
    t = r * r
    s = r + r * _horner(_SIN, t)
    c = 1.0 + _horner(_COS, t)
    quadrant = k.astype(np.int64) % 4
    sin = np.where(quadrant == 0, s, np.where(quadrant == 1, c, np.where(quadrant == 2, -s, -c)))
    cos = np.where(quadrant == 0, c, np.where(quadrant == 1, -s, np.where(quadrant == 2, -c, s)))
    return np.where(inside, sin, np.nan), np.where(inside, cos, np.nan)


def arctan2(y: ArrayLike, x: ArrayLike) -> Array:
    """atan2(y, x) elementwise (0 at the origin), within 2 units in the last place, the same
    bits on every CPU.

    t = min/max of |x|, |y| ∈ [0, 1]; above tan(π/8), atan t = π/4 + atan((t − 1)/(t + 1)); the
    reduced argument, |u| ≤ tan(π/8), goes into the Taylor series of atan (24 terms); the octant
    then maps the angle into (−π, π].
    """
    y, x = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(x))):
        raise ValueError("y, x: must be finite")
    ay, ax = np.abs(y), np.abs(x)
    big, small = np.maximum(ay, ax), np.minimum(ay, ax)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(big > 0, small / big, 0.0)
    upper = t > _TAN_PI_8
    u = np.where(upper, (t - 1.0) / (t + 1.0), t)
    angle = u + u * _horner(_ATAN, u * u)
    angle = np.where(upper, angle + _PI_4, angle)
    angle = np.where(ay > ax, _PI_2 - angle, angle)
    angle = np.where(x < 0, math.pi - angle, angle)
    return np.where(np.signbit(y), -angle, angle)


def matrix_to_opk(rotation: ArrayLike) -> Array:
    """(ω, φ, κ) (..., 3) with R = R_X(ω) R_Y(φ) R_Z(κ) for rotations (..., 3, 3) away from
    gimbal lock (cos φ ≠ 0): ω = atan2(−r₂₃, r₃₃), φ = atan2(r₁₃, √(r₁₁² + r₁₂²)),
    κ = atan2(−r₁₂, r₁₁), in reproducible arithmetic."""
    r = np.asarray(rotation, dtype=np.float64)
    omega = arctan2(-r[..., 1, 2], r[..., 2, 2])
    phi = arctan2(r[..., 0, 2], norm(r[..., 0, :2]))
    kappa = arctan2(-r[..., 0, 1], r[..., 0, 0])
    return np.stack([omega, phi, kappa], axis=-1)


def matmul(a: ArrayLike, b: ArrayLike) -> Array:
    """a @ b for stacked small matrices (..., m, k) @ (..., k, n), each entry summed over the
    inner index in order (no BLAS)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    out = a[..., :, 0, None] * b[..., None, 0, :]
    for j in range(1, a.shape[-1]):
        out = out + a[..., :, j, None] * b[..., None, j, :]
    return out


def norm(v: ArrayLike, axis: int = -1) -> Array:
    """Euclidean norm along ``axis``, the squares summed in order (no BLAS)."""
    v = np.moveaxis(np.asarray(v, dtype=np.float64), axis, -1)
    total = v[..., 0] * v[..., 0]
    for j in range(1, v.shape[-1]):
        total = total + v[..., j] * v[..., j]
    return np.sqrt(total)


def opk_to_matrix(omega: ArrayLike, phi: ArrayLike, kappa: ArrayLike) -> Array:
    """R = R_X(ω) R_Y(φ) R_Z(κ) (..., 3, 3), the convention of
    :func:`resection.rotations.opk_to_matrix`, in reproducible arithmetic."""
    (so, co), (sp, cp), (sk, ck) = sincos(omega), sincos(phi), sincos(kappa)
    zero, one = np.zeros_like(so), np.ones_like(so)
    rx = np.stack([one, zero, zero, zero, co, -so, zero, so, co], axis=-1)
    ry = np.stack([cp, zero, sp, zero, one, zero, -sp, zero, cp], axis=-1)
    rz = np.stack([ck, -sk, zero, sk, ck, zero, zero, zero, one], axis=-1)
    shape = (*so.shape, 3, 3)
    return matmul(matmul(rx.reshape(shape), ry.reshape(shape)), rz.reshape(shape))


def axis_angle_to_matrix(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Rotation by ``angle`` about ``axis`` (..., 3), non-zero (Rodrigues' formula
    R = I + sin θ K + (1 − cos θ) K², K the cross-product matrix of the unit axis), the
    convention of :func:`resection.rotations.axis_angle_to_matrix`, in reproducible
    arithmetic."""
    axis = np.asarray(axis, dtype=np.float64)
    n = axis / norm(axis)[..., None]
    s, c = sincos(angle)
    zero = np.zeros_like(n[..., 0])
    k = np.stack(
        [zero, -n[..., 2], n[..., 1], n[..., 2], zero, -n[..., 0], -n[..., 1], n[..., 0], zero],
        axis=-1,
    ).reshape((*n.shape[:-1], 3, 3))
    s, c = np.asarray(s)[..., None, None], np.asarray(c)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * matmul(k, k)


def random_directions(rng: np.random.Generator, count: int) -> Array:
    """``count`` unit vectors (count, 3) uniform on the sphere, from uniform draws only
    (the normal sampler's tails go through libm's log and exp)."""
    height = rng.uniform(-1.0, 1.0, count)
    s, c = sincos(rng.uniform(-math.pi, math.pi, count))
    ring = np.sqrt(np.maximum(1.0 - height * height, 0.0))
    return np.stack([ring * c, ring * s, height], axis=-1)


def solve_least_squares(design: ArrayLike, rhs: ArrayLike) -> Array:
    """Δ with design · Δ ≈ rhs for stacked problems (..., m, k), (..., m) → (..., k), in
    reproducible arithmetic: columns equilibrated to unit norm, normal equations summed over
    the rows in order, Cholesky. NaN where a pivot is not positive (rank deficient, or a
    non-finite entry): callers treat that as a failed step."""
    a, r = np.asarray(design, dtype=np.float64), np.asarray(rhs, dtype=np.float64)
    scale = norm(a, axis=-2)
    with np.errstate(all="ignore"):
        a = a / scale[..., None, :]
        normal = a[..., 0, :, None] * a[..., 0, None, :]
        vector = a[..., 0, :] * r[..., 0, None]
        for row in range(1, a.shape[-2]):
            normal = normal + a[..., row, :, None] * a[..., row, None, :]
            vector = vector + a[..., row, :] * r[..., row, None]
        return _cholesky_solve(normal, vector) / scale


def _cholesky_solve(normal: Array, vector: Array) -> Array:
    """N⁻¹ b for stacked symmetric N (..., k, k) by N = L Lᵀ, each sum in index order; NaN
    where a pivot is not positive."""
    size = normal.shape[-1]
    low = np.zeros_like(normal)
    for i in range(size):
        for j in range(i + 1):
            total = normal[..., i, j]
            for m in range(j):
                total = total - low[..., i, m] * low[..., j, m]
            if i == j:
                low[..., i, i] = np.sqrt(np.where(total > 0, total, np.nan))
            else:
                low[..., i, j] = total / low[..., j, j]
    y = np.zeros_like(vector)
    for i in range(size):
        total = vector[..., i]
        for m in range(i):
            total = total - low[..., i, m] * y[..., m]
        y[..., i] = total / low[..., i, i]
    x = np.zeros_like(vector)
    for i in reversed(range(size)):
        total = y[..., i]
        for m in range(i + 1, size):
            total = total - low[..., m, i] * x[..., m]
        x[..., i] = total / low[..., i, i]
    return x
