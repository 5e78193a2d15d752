"""One P3P problem in plain floats: the checks of :func:`resection.p3p` without numpy's
per-call cost.

For three points, numpy's fixed cost per call (microseconds each) would be most of a single
solve. So :func:`resection.p3p` reads its input once into nested lists of floats and runs its
checks on those: the input (shape, real and finite values), distinct points (coincident image
or object points, collinear object points, numerically parallel rays) and the final guard on
the solutions. Input that is not a float64 array or a nested list or tuple of floats takes
the generic checks of :func:`resection._validation.finite_array`, which give the same
``ValueError`` for the same fault.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection._validation import EDGE, PointAtCentreWarning, finite_array

#: Point pairs in the order of eq. 7: (1, 2), (2, 3), (3, 1) (0-based).
PAIRS = ((0, 1), (1, 2), (2, 0))
#: Rays closer than this angle (rad, 16 ulps) are numerically parallel: p3p rejects them.
PARALLEL = 16 * float(np.finfo(float).eps)


def _plain(value: object, shape: tuple[int, ...]) -> list | float | None:
    """``value`` as nested lists of floats if it is a float64 array of ``shape`` or nested
    lists or tuples of Python floats of that shape; else ``None`` (the generic checks)."""
    if type(value) is np.ndarray:
        if value.dtype == np.float64 and value.shape == shape:
            return value.tolist()
        return None
    if not shape:
        return float(value) if type(value) is float or type(value) is np.float64 else None
    if type(value) not in (list, tuple) or len(value) != shape[0]:
        return None
    if len(shape) == 1:
        return list(value) if all(type(t) is float for t in value) else None
    rows = [_plain(row, shape[1:]) for row in value]
    return None if any(row is None for row in rows) else rows


def _finite(values: list | float) -> bool:
    """Whether every value is finite, or else (rarely) their sum overflows: a false answer
    only sends the input through the generic checks."""
    if type(values) is float:
        return math.isfinite(values)
    if type(values[0]) is float:
        return math.isfinite(sum(values))
    return math.isfinite(sum(map(sum, values)))


def floats(value: ArrayLike, name: str, shape: tuple[int, ...]) -> list | float:
    """``value`` as nested lists of floats of exactly ``shape`` (a float for ``()``), real
    and finite; ``ValueError`` naming ``name`` otherwise (as
    :func:`~resection._validation.finite_array`)."""
    plain = _plain(value, shape)
    if plain is not None and _finite(plain):
        return plain
    checked = finite_array(value, name, shape)  # (raises where the plain reading failed)
    return float(checked) if not shape else checked.tolist()


def _unit(v: list[float]) -> list[float]:
    """v / |v|, pre-scaled by its largest component (no overflow or underflow); v ≠ 0."""
    big = max(abs(v[0]), abs(v[1]), abs(v[2]))
    v0, v1, v2 = v[0] / big, v[1] / big, v[2] / big
    # math.sqrt, as numpy and C: x ** 0.5 (libm's pow) differs from it in the last bit
    # for about one value in a thousand, enough to move a test at its threshold
    norm = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    return [v0 / norm, v1 / norm, v2 / norm]


def _sine(a: list[float], b: list[float]) -> float:
    """|a × b| for unit vectors a, b (the sine of their angle)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)


def check_distinct(points: list, name: str, what: str, z: float = 1.0) -> None:
    """``ValueError`` naming ``name`` for coincident points; for ``what`` = "object" for
    collinear points, else (reduced image points, camera constant ``z``) for rays (x, y, −z)
    closer than :data:`PARALLEL`, which float64 cannot tell apart. Both by scale-invariant
    tests on unit vectors (no underflow at 1e-100, no overflow at 1e200)."""
    for i, j in PAIRS:
        if points[i] == points[j]:
            raise ValueError(f"{name}: points {i + 1} and {j + 1} coincide")
    if what == "object":
        d = [_unit([a - b for a, b in zip(points[k], points[0], strict=True)]) for k in (1, 2)]
        if _sine(d[0], d[1]) <= 1e-12:
            raise ValueError(f"{name}: the three points are collinear (degenerate P3P)")
    else:
        v = [_unit([x / z, y / z, -1.0]) for x, y in points]
        for i, j in PAIRS:
            if _sine(v[i], v[j]) <= PARALLEL:
                raise ValueError(f"{name}: the rays of points {i + 1} and {j + 1} are parallel")


def inside(
    rotation: NDArray[np.float64], centre: NDArray[np.float64], scales: NDArray[np.float64]
) -> bool:
    """Whether every solution given (rotations (m, 3, 3), centres (m, 3), scale factors
    (m, 3)) is finite with centre coordinates and scale factors within ±EDGE — the final
    guard's test (:func:`resection._validation.screened`), in floats."""
    bounded = centre.ravel().tolist() + scales.ravel().tolist()
    # (a comparison with NaN is false; entries of a rotation are at most 1 in size: their
    # sum is finite iff all of them are)
    return all(abs(t) <= EDGE for t in bounded) and math.isfinite(sum(rotation.ravel().tolist()))


# ------------------------------------------------------------- a point at the centre


def _scaled(v: list[float]) -> tuple[list[float], float]:
    """v divided by its largest component, and that component (no overflow in squares)."""
    big = max(abs(v[0]), abs(v[1]), abs(v[2]))
    inv = 1.0 / big if big > 0 else 1.0
    return [v[0] * inv, v[1] * inv, v[2] * inv], big


def _length(u: list[float], big: float) -> float:
    return big * math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])


def _angle(a: list[float], b: list[float]) -> float:
    """The angle between a and b: atan2 of |a × b| and a·b."""
    cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    return math.atan2(_length(cross, 1.0), a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def points_at_centre_of(
    image: list, objects: list, z: float, ratio: float, scales: list, points=(0, 1, 2)
) -> list[int]:
    """:func:`resection._validation.points_at_centre` of one problem in plain floats, for
    the points k (0-based) in ``points``: those flagged. ``image`` (3, 2), ``objects``
    (3, 3) and ``scales`` (m, 3) as nested lists."""
    rays = [_scaled([x / z, y / z, -1.0]) for x, y in image]
    size = [_length(*ray) for ray in rays]
    spread = max(size) / min(size)
    found = []
    for k in points:
        i, j = (m for m in range(3) if m != k)
        side_i = _scaled([a - b for a, b in zip(objects[i], objects[k], strict=True)])
        side_j = _scaled([a - b for a, b in zip(objects[j], objects[k], strict=True)])
        r_i, r_j = _length(*side_i), _length(*side_j)
        if not min(r_i, r_j) > 0 or any(s[k] <= 1e4 * ratio * max(s) for s in scales):
            continue
        gap = abs(_angle(side_i[0], side_j[0]) - _angle(rays[i][0], rays[j][0]))
        tol = 4.0 * ratio * spread * (max(r_i, r_j) / min(r_i, r_j))
        if gap <= tol < 1e-2:
            found.append(k)
    return found


def warn_point_at_centre(found: list[int], ratio: float) -> None:
    """Warn (:class:`~resection._validation.PointAtCentreWarning`) for each point k
    (0-based) in ``found``: a pose with point k within ``ratio`` of the projection centre
    exists and is not returned (:func:`points_at_centre_of`). For :func:`resection.p3p`: the
    warning names its caller."""
    for k in found:
        warnings.warn(
            f"object_points: a pose with point {k + 1} within MIN_SCALE_RATIO = {ratio:g} "
            f"of the projection centre exists (λ{k + 1}/λ_max below it) and is not returned",
            PointAtCentreWarning,
            stacklevel=3,
        )
