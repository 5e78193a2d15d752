"""Input checks shared by the solvers: a bad argument is a ``ValueError`` naming it.

Three kinds of check live here, so that every entry point applies the same rule:

* argument types — real numbers only (no booleans, strings, ``None``, complex numbers or
  masked arrays; Python ints and fractions beyond the float64 range are refused, not turned
  into an ``OverflowError``), integers with caps (threads, RANSAC draws);
* the **spread rule** (:func:`spread_check`): a problem is accepted only when the pose it
  describes — projection centre and scale factors — fits in float64 (bounds from the law of
  sines). ``resect`` checks it before solving; ``p3p`` and ``p3p_batch`` check it for the
  problems whose solutions come near the float64 limits (:func:`near_limits`) or, in
  ``p3p``, that have none (:func:`screened`: elsewhere it cannot fail in a way that
  matters, and the check would cost more than the compiled solve). ``p3p`` and ``resect``
  refuse a failing problem with a ``ValueError`` naming the argument, ``p3p_batch`` gives it
  no valid solution (as it does a degenerate one);
* the final guard (:func:`screened`, :func:`exact_image_units`): no returned solution holds a
  non-finite number.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import compiled_refine

Array = NDArray[np.float64]

#: Largest ``threads`` of :func:`resection.p3p_batch` (each part is one OS thread).
MAX_THREADS = 256
#: Largest ``ransac_iterations`` of :func:`resection.resect`.
MAX_RANSAC_ITERATIONS = 1_000_000
#: Largest number of (candidate pose, point) reprojection errors that RANSAC scores at once
#: (four poses per draw, 8 bytes each: 2 GiB); ``ransac_iterations`` × n above a quarter of it
#: is refused instead of exhausting memory.
MAX_RANSAC_ERRORS = 2**28
#: Upper bound of every coordinate of a returned centre and of every scale factor: half the
#: largest float64, so that sums and differences of two such numbers stay finite.
HUGE = 2.0**1023
#: Lower bound of the extent of the object points and of the smallest scale factor: the
#: smallest normal float64 (below it precision is lost and reciprocals overflow).
TINY = 2.0**-1022
#: Image vectors (x − x0, y − y0)/z beyond this are refused: eq. 12 squares them (a ray
#: within 2⁻⁵⁰⁰ ≈ 3e-151 rad of the image plane).
MAX_TANGENT = 2.0**500
#: Solutions with a centre coordinate or a scale factor beyond this are near the float64
#: limits: their problem is checked against the spread rule.
EDGE = 2.0**900
#: Smallest ratio λ_min/λ_max that a solution can have (the solvers drop smaller ones:
#: ``MIN_SCALE_RATIO`` = 1e-7 > 2⁻²⁴), for the lower bound of the scale factors.
_RATIO = 2.0**-24


# ----------------------------------------------------------------------------- types


def _kind_error(value: object, name: str) -> ValueError | None:
    """Why ``value`` (an array or an element) is not real data, or None."""
    if isinstance(value, np.ma.MaskedArray):
        return ValueError(
            f"{name}: not a real array (a masked array: its mask would be dropped; fill or "
            "compress it first)"
        )
    if value is None:
        return ValueError(f"{name}: not a real array (got None)")
    if isinstance(value, bool | np.bool_):
        return ValueError(f"{name}: not a real array (got a boolean, {value!r})")
    if isinstance(value, str | bytes):
        return ValueError(f"{name}: not a real array (got a string, {value!r:.40})")
    if isinstance(value, complex | np.complexfloating):
        return ValueError(f"{name}: not a real array (got a complex number, {value!r})")
    return None


def _holds_masked(value: object, depth: int = 0) -> bool:
    """Whether ``value`` is, or a (nested) list or tuple holds, a masked array or
    ``numpy.ma.masked`` (``list(masked_array)`` gives masked rows)."""
    if isinstance(value, np.ma.MaskedArray):
        return True
    if isinstance(value, list | tuple) and depth < 64:
        return any(_holds_masked(v, depth + 1) for v in value)
    return False


def real_array(value: ArrayLike, name: str) -> Array:
    """``value`` as a float64 array; ``ValueError`` naming ``name`` if it is not real data.

    Refused: booleans, strings, ``None``, complex values, masked arrays and lists or tuples
    holding them (their mask would be dropped), objects that are not numbers, and numbers that
    overflow float64 (``10**400``, huge ``Fraction``s: an ``OverflowError`` in a plain
    conversion).
    """
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value  # (the common case, without the generic checks' overhead)
    err = _kind_error(value, name)
    if err is not None:
        raise err
    if isinstance(value, list | tuple) and _holds_masked(value):
        raise ValueError(
            f"{name}: not a real array (it holds masked arrays: their masks would be dropped; "
            "fill or compress them first)"
        )
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:  # ragged sequences, odd objects
        raise ValueError(f"{name}: not a real array ({exc})") from None
    kind = raw.dtype.kind
    if kind == "O":
        for item in raw.flat:
            err = _kind_error(item, name)
            if err is not None:
                raise err
            if not isinstance(item, numbers.Real | np.number):
                raise ValueError(f"{name}: not a real array (got {type(item).__name__})")
    elif kind not in "iuf":
        what = {"b": "booleans", "U": "strings", "S": "strings", "c": "complex values"}
        raise ValueError(f"{name}: not a real array (got {what.get(kind, raw.dtype)})")
    try:
        return np.asarray(raw, dtype=float)
    except OverflowError:
        raise ValueError(f"{name}: not a real array (a value beyond the float64 range)") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not a real array ({exc})") from None


def finite_array(
    value: ArrayLike, name: str, shape: tuple[int | None, ...], free: str = "N"
) -> Array:
    """A real, finite array of exactly ``shape`` (``None``: any length, shown as ``free``)."""
    arr = real_array(value, name)
    if arr.ndim != len(shape) or any(
        w is not None and w != n for w, n in zip(shape, arr.shape, strict=True)
    ):
        want = "(" + ", ".join(free if w is None else str(w) for w in shape) + ")"
        raise ValueError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains non-finite values")
    return arr


def positive_int(value: object, name: str, cap: int | None = None) -> int:
    """``value`` as an int ≥ 1 (and ≤ ``cap``); ``ValueError`` naming ``name`` otherwise
    (bools, floats, None and strings included)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name}: must be a positive integer, not {value!r:.40}")
    if cap is not None and value > cap:
        raise ValueError(f"{name}: at most {cap}, not {value}")
    return int(value)


#: Largest ``max_iterations`` of ``resect`` and ``resect_classical``: Gauss–Newton converges in
#: a handful of steps or not at all, and the compiled refinement counts in a C int.
MAX_ITERATIONS_CAP = 1_000_000


def iterations(value: object) -> int:
    """``max_iterations`` of the least-squares iterations: 1 to :data:`MAX_ITERATIONS_CAP`."""
    return positive_int(value, "max_iterations", MAX_ITERATIONS_CAP)


def seed(value: object) -> object:
    """A seed for ``numpy.random.default_rng``: ``None``, a non-negative integer or a sequence
    of them (booleans refused: ``seed=True`` is a mistake, not 1)."""
    items = value if isinstance(value, list | tuple) else [value]
    if any(isinstance(v, bool | np.bool_) for v in items):
        raise ValueError(f"seed: must be a non-negative integer, not {value!r:.40}")
    return value


def threads(value: object) -> int:
    """``threads`` of :func:`resection.p3p_batch`: 1 ≤ threads ≤ :data:`MAX_THREADS`."""
    return positive_int(value, "threads", MAX_THREADS)


def ransac_draws(value: object, n: int, chunk: int) -> int:
    """``ransac_iterations`` of :func:`resection.resect` for n points, within the cap
    :data:`MAX_RANSAC_ITERATIONS`; and n itself within the memory of the scoring
    (:data:`MAX_RANSAC_ERRORS`), which holds four poses per draw of one ``chunk`` of draws
    against every point at once."""
    draws = positive_int(value, "ransac_iterations", MAX_RANSAC_ITERATIONS)
    held = 4 * min(draws, chunk) * n
    if held > MAX_RANSAC_ERRORS:
        raise ValueError(
            f"image_points: RANSAC over {n} points scores {held:.3g} reprojection errors at "
            f"once (four poses for each of {min(draws, chunk)} draws), above the cap of "
            f"{MAX_RANSAC_ERRORS} (memory): at most {MAX_RANSAC_ERRORS // (4 * chunk)} points"
        )
    return draws


def choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    """One of the strings ``choices`` (an array or any other object is refused by type first:
    ``array in choices`` would ask numpy for the truth of an array)."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}: must be one of {', '.join(choices)}, not {value!r:.40}")
    return value


def flag(value: object, name: str) -> bool:
    """A switch: ``True`` or ``False`` only (``"no"`` is truthy in Python; it is refused)."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name}: must be True or False, not {value!r:.40}")
    return bool(value)


def positive_number(value: object, name: str) -> float:
    """A finite real number > 0 (bools, strings, None and overflowing ints refused)."""
    v = real_array(value, name)
    if v.shape != ():
        raise ValueError(f"{name}: expected a number, got shape {v.shape}")
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name}: must be finite and positive, not {float(v)!r}")
    return float(v)


# ---------------------------------------------------------------------- the spread rule


def _log2(x: Array) -> Array:
    with np.errstate(divide="ignore"):
        return np.log2(x)


def _norm(v: Array) -> Array:
    """Euclidean norm over the last axis, pre-scaled by the largest component (no overflow
    or underflow of the squares); inf where a component is not finite."""
    return _norm_of([v[..., k] for k in range(v.shape[-1])])


def _norm_of(parts: list[Array]) -> Array:
    """:func:`_norm` of the vectors whose components are the arrays ``parts``: the same
    operations component by component (numpy's per-call cost on a length-3 last axis is
    that of a far larger array), hence the same rounding."""
    big = np.abs(parts[0])
    for p in parts[1:]:
        big = np.maximum(big, np.abs(p))
    positive = big > 0
    scale = np.where(positive, big, 1.0)
    total = None
    with np.errstate(invalid="ignore", divide="ignore"):
        for p in parts:
            unit = np.where(positive, p / scale, 0.0)
            total = unit * unit if total is None else total + unit * unit
    return big * np.sqrt(total)


def _cross(a: list[Array], b: list[Array]) -> list[Array]:
    """The components of a × b, in numpy.cross's operations (same rounding)."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _sine_bounds(
    unit: list[Array], objects: Array, pick: NDArray[np.int64], backend: str = "numpy"
) -> tuple[Array, Array]:
    """(dist (N, n), dmax (N,)) of the spread rule: the bound min_j d_ij / sin θ_ij of
    |X_i − X0| over the picked points j (inf where none applies) and the largest d_ij seen
    (inf if one is not finite), from the unit rays (components (N, n) each). With ``backend``
    not "numpy", in C where it is built (:func:`resection.compiled_refine.spread_bounds`: the
    same operations, hence the same rounding)."""
    if backend != "numpy" and compiled_refine.available():
        return compiled_refine.spread_bounds(np.stack(unit, axis=-1), objects, pick)
    obj = [objects[..., k] for k in range(3)]
    # all picked points j at once, axis 1 (the per-j operations of a loop over them: same
    # rounding, and min/max are exact): d_ij and sin θ_ij (N, picks, n)
    d = _norm_of([c[:, None, :] - c[:, pick, None] for c in obj])
    sine = _norm_of(_cross([c[:, None, :] for c in unit], [c[:, pick, None] for c in unit]))
    # in the triangle (X0, X_i, X_j) d_ij / sin θ_ij = |X_i − X0| / sin(angle at X_j)
    bound = np.where(d > 0, d / sine, np.inf)
    bound[:, np.arange(pick.size), pick] = np.inf
    dist = np.where(np.isnan(bound), np.inf, bound).min(axis=1)
    return dist, np.where(np.isfinite(d), d, np.inf).max(axis=(1, 2))


def _spread_terms(image: Array, objects: Array, z: Array) -> tuple[Array, Array, Array, Array]:
    """(|v_i| / z (N, n), the bounds dist (N, n) and dmax (N,) of :func:`_sine_bounds`, the
    largest |tangent| (N,)) of the spread rule; within ``np.errstate(all="ignore")``. For one
    problem :func:`resection.compiled_refine.spread_terms` does the same in C."""
    t = image / z[:, None, None]  # (x − x0)/z, (y − y0)/z: the rays' tangents
    ray = [t[..., 0], t[..., 1], np.full(t.shape[:-1], -1.0)]
    ray_len = _norm_of(ray)  # |v_i| / z ≥ 1
    unit = [c / ray_len for c in ray]
    # the rays of the image's extreme points (all points when there are three): any other
    # point gives an upper bound of the distance, the farthest rays the best
    ends = [t[..., c].argmin(1) for c in (0, 1)] + [t[..., c].argmax(1) for c in (0, 1)]
    pick = np.unique(np.concatenate(ends)) if image.shape[1] > 3 else np.arange(image.shape[1])
    dist, dmax = _sine_bounds(unit, objects, pick)
    return ray_len, dist, dmax, np.abs(t).max(axis=(1, 2))


def _spread_reasons(
    image: Array, objects: Array, z: Array, backend: str = "numpy"
) -> list[tuple[Array, str, str]]:
    """The spread rule on reduced image (N, n, 2), objects (N, n, 3), z (N,): a list of
    (failed (N,) bool, argument, reason) — see :func:`spread_check` (``backend`` there)."""
    with np.errstate(all="ignore"):
        n = image.shape[1]
        if backend != "numpy" and image.shape[0] == 1 and compiled_refine.available():
            ray_len, dist, dmax, tangent = compiled_refine.spread_terms(image, objects, z)
        else:
            ray_len, dist, dmax, tangent = _spread_terms(image, objects, z)
        far = dist.max(axis=1)  # largest distance of an object point from the centre
        size = np.abs(objects).max(axis=(1, 2))
        centre = size + far  # bound of |X0| per coordinate
        # λ_i = |X_i − X0| / |v_i|; the largest is at least d_max / (2 max|v|)
        lam_hi = (_log2(dist) - _log2(z)[:, None] - _log2(ray_len)).max(axis=1)
        lam_lo = _log2(dmax) - 1.0 - _log2(z) - _log2(ray_len.max(axis=1)) + math.log2(_RATIO)
        # the solvers form λ as λ_normalised · (extent / z) (extent: the largest offset from
        # the centroid, their unit of length): that factor must be finite as well
        centroid = (objects * (1.0 / n)).sum(axis=1, keepdims=True)  # (no overflow at 1e308)
        extent = np.abs(objects - centroid).max(axis=(1, 2))
        unit_ratio = _log2(extent) - _log2(z)
        small_z = z < TINY
    return [
        (small_z, "camera_constant", f"below the smallest normal float64 ({TINY:.3g})"),
        (
            ~(tangent <= MAX_TANGENT),
            "camera_constant",
            f"|x − x0|/z or |y − y0|/z exceeds {MAX_TANGENT:.3g}: eq. 12 squares these, "
            "which overflows (a ray within 3e-151 rad of the image plane)",
        ),
        (
            ~(dmax >= TINY) | ~np.isfinite(dmax),
            "object_points",
            "the distances between the points are not within the float64 range "
            f"[{TINY:.3g}, {np.finfo(float).max:.3g}]",
        ),
        (
            ~(centre <= HUGE),
            "object_points",
            "the projection centre may lie beyond the float64 range (coordinates plus the "
            f"distance the rays allow exceed {HUGE:.3g}): shift or rescale the coordinates",
        ),
        (
            ~(lam_hi <= 1023.0),
            "camera_constant",
            "the scale factors λ = distance / |(x − x0, y − y0, −z)| may exceed "
            f"{HUGE:.3g}: use object and image units closer to each other",
        ),
        (
            ~(unit_ratio <= 1023.0),
            "camera_constant",
            "the extent of the object points divided by the camera constant (the solvers' "
            f"unit of λ) exceeds {HUGE:.3g}: use object and image units closer to each other",
        ),
        (
            ~(lam_lo >= -1022.0),
            "camera_constant",
            "the scale factors λ = distance / |(x − x0, y − y0, −z)| fall below "
            f"{TINY:.3g}: use object and image units closer to each other",
        ),
    ]


def spread_ok(image: Array, objects: Array, z: Array) -> NDArray[np.bool_]:
    """Per problem of a batch (reduced image (N, n, 2), objects (N, n, 3), z (N,)): whether
    the spread rule of :func:`spread_check` holds."""
    ok = np.ones(image.shape[0], dtype=bool)
    for failed, _, _ in _spread_reasons(image, objects, z):
        ok &= ~failed
    return ok


def spread_check(image: Array, objects: Array, z: float, backend: str = "numpy") -> None:
    """The spread rule for one problem (reduced image (n, 2), objects (n, 3), z): the pose
    the data describe must fit in float64, else ``ValueError`` naming the argument.

    With v_i = (x_i − x0, y_i − y0, −z), θ_ij the angle between rays i and j and d_ij the
    object distance of points i and j, the law of sines in the triangle (X0, X_i, X_j) bounds
    the distance of point i from the centre by D_i = min_j d_ij / sin θ_ij (j over all
    points for three, the image's extreme points for more). Accepted when: z ≥ 2⁻¹⁰²²;
    |x − x0|/z, |y − y0|/z ≤ 2⁵⁰⁰ (eq. 12 squares them); every d_ij finite and the largest
    ≥ 2⁻¹⁰²²; max|X| + max D_i ≤ 2¹⁰²³ (the centre); D_i/|v_i| ≤ 2¹⁰²³ (the scale factors
    λ_i) and the extent of the object points over z ≤ 2¹⁰²³ (the solvers' unit of λ); and
    d_max/(2 max|v_i|) · 2⁻²⁴ ≥ 2⁻¹⁰²² (the smallest λ a solution can have). ``backend``
    not "numpy": the bounds D_i in C where the extension is built (:func:`_sine_bounds`).
    """
    reasons = _spread_reasons(image[None], objects[None], np.array([float(z)]), backend)
    for failed, name, why in reasons:
        if failed[0]:
            raise ValueError(f"{name}: {why}")


# --------------------------------------------------------------------------- final guard


def _inside(batch) -> NDArray[np.bool_]:
    """Per solution slot (N, 4): every number finite, centre coordinates and scale factors
    within ±EDGE."""
    n = batch.valid.shape[0]
    inside = np.abs(batch.centre).max(axis=-1) <= EDGE
    inside &= np.abs(batch.scales).max(axis=-1) <= EDGE
    # entries of a rotation are at most 1 in size: their sum is finite iff all of them are
    inside &= np.isfinite(batch.rotation.reshape(n, -1, 9).sum(axis=-1))
    return inside


def _all_inside(batch) -> bool:
    """Whether every solution of the batch is inside (see :func:`_inside`; invalid slots
    hold zeros)."""
    if batch.valid.size == 0:
        return True
    return bool(
        np.abs(batch.centre).max() <= EDGE
        and np.abs(batch.scales).max() <= EDGE
        and np.isfinite(batch.rotation.sum())
    )


def near_limits(batch) -> NDArray[np.bool_]:
    """Per problem: whether a solution marked valid holds a non-finite number, a centre
    coordinate or a scale factor beyond :data:`EDGE` — the problems whose spread rule is
    checked (elsewhere every number is safely inside float64)."""
    return (batch.valid & ~_inside(batch)).any(axis=1)


def screened(batch, image: Array, objects: Array, z: Array, refuse: bool = False):
    """``batch`` (a :class:`resection.P3PBatch` of reduced image (N, 3, 2), objects
    (N, 3, 3), z (N,)) after the spread rule and the final guard.

    The spread rule (:func:`spread_check`) is evaluated for the problems near the float64
    limits (:func:`near_limits`) — and, with ``refuse`` (``p3p``), for a problem without any
    solution, so that a pose lost to the float range is reported as such: with ``refuse``
    a failure raises its ``ValueError``, else the problem has no valid solution. Then every
    solution holding a non-finite number is marked invalid (the last line of defence);
    valid solutions stay first in their row, in order, invalid slots zero."""
    if not refuse and _all_inside(batch):
        return batch  # (the common case: whole-array reductions only, no per-slot work)
    check = near_limits(batch)
    if refuse:
        check |= ~batch.valid.any(axis=1)
    if not check.any():
        return batch
    rows = np.nonzero(check)[0]
    if refuse:
        for i in rows:
            spread_check(image[i], objects[i], float(z[i]))
    valid = batch.valid.copy()
    sub = type(batch)(batch.rotation[rows], batch.centre[rows], batch.scales[rows], valid[rows])
    finite = (
        np.isfinite(sub.rotation).all(axis=(-2, -1))
        & np.isfinite(sub.centre).all(axis=-1)
        & np.isfinite(sub.scales).all(axis=-1)
    )
    valid[rows] &= finite & spread_ok(image[rows], objects[rows], z[rows])[:, None]
    if np.array_equal(valid, batch.valid):
        return batch
    order = np.argsort(~valid, axis=1, kind="stable")  # valid first, their order kept
    valid = np.take_along_axis(valid, order, axis=1)

    def move(a: Array) -> Array:
        idx = order.reshape(order.shape + (1,) * (a.ndim - 2))
        out = np.take_along_axis(a, idx, axis=1)
        out[~valid] = 0.0
        return out

    return dataclasses.replace(
        batch,
        rotation=move(batch.rotation),
        centre=move(batch.centre),
        scales=move(batch.scales),
        valid=valid,
    )


# ------------------------------------------------------------------- image units of resect

#: Camera constants within [2⁻¹⁰⁰, 2¹⁰⁰] are used as given; others are brought to about 1 by
#: an exact power of two (see :func:`exact_image_units`).
_UNIT_RANGE = 100


def _floats_finite(values) -> bool:
    """Whether every number of the sequence is finite (for a tuple of floats, cheaper than
    an array made of it)."""
    return all(map(math.isfinite, values))


def _result_finite(res) -> bool:
    parts = [res.rotation, res.centre]
    if res.sigma0 is not None:
        parts.append(np.asarray(res.sigma0, dtype=float))
    if res.covariance is not None:
        parts.append(res.covariance)
    if res.residuals is not None:
        everywhere = res.inliers is None or res.inliers.all()
        parts.append(res.residuals if everywhere else res.residuals[res.inliers])
    return _floats_finite(res.scales) and all(np.isfinite(p).all() for p in parts)


def exact_image_units(convert):
    """Decorator: ``resect`` made independent of the image unit: a camera constant z outside
    [2⁻¹⁰⁰, 2¹⁰⁰] and with it the image points, principal point and RANSAC ``threshold``
    are multiplied by the power of two s that brings z to [1/2, 1) — exact, so the problem is
    the same — and the result is mapped back (λ·s, residuals/s, σ0/s; rotation, centre and
    covariance of (X0, ω, φ, κ) do not depend on the image unit). The least-squares
    equations square image coordinates, so without it z = 1e300 would overflow and
    z = 1e-300 underflow. The result is checked: no non-finite number is returned.

    A ``camera=`` argument is turned into eq. 1's inputs first by ``convert(camera,
    image_points, camera_constant, principal_point)``, so that the rescaling sees the camera
    constant the camera implies (its fx, 1e±200 as well)."""
    return functools.partial(_exact_image_units, convert=convert)


def _exact_image_units(func, convert):
    signature = inspect.signature(func)
    at = list(signature.parameters).index("camera_constant")
    default = signature.parameters["camera_constant"].default

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if kwargs.get("camera") is not None:  # (keyword-only)
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            a = bound.arguments
            a["image_points"], a["camera_constant"], a["principal_point"] = convert(
                a["camera"], a["image_points"], a["camera_constant"], a["principal_point"]
            )
            a["camera"] = None
            args, kwargs = bound.args, bound.kwargs
        # (read z directly: binding the signature costs a tenth of a 200-point resection)
        z = kwargs.get("camera_constant", args[at] if len(args) > at else default)
        scale = 1.0
        if isinstance(z, numbers.Real | np.ndarray | np.number) and not isinstance(z, bool):
            zf = finite_array(z, "camera_constant", ())
            if zf > 0:
                _, exponent = math.frexp(float(zf))
                if abs(exponent) > _UNIT_RANGE:
                    scale = math.ldexp(1.0, -exponent)
        if scale == 1.0:
            res = func(*args, **kwargs)
        else:
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            arg = bound.arguments
            arg["camera_constant"] = float(zf) * scale
            arg["image_points"] = real_array(arg["image_points"], "image_points") * scale
            arg["principal_point"] = real_array(arg["principal_point"], "principal_point") * scale
            if arg.get("threshold") is not None:
                arg["threshold"] = positive_number(arg["threshold"], "threshold") * scale
            res = func(*bound.args, **bound.kwargs)
        if scale != 1.0:
            res = dataclasses.replace(
                res,
                scales=tuple(v * scale for v in res.scales),
                residuals=None if res.residuals is None else res.residuals / scale,
                sigma0=None if res.sigma0 is None else res.sigma0 / scale,
            )
        if not _floats_finite(res.scales):
            raise ValueError(
                "camera_constant: the scale factors λ = distance / |(x − x0, y − y0, −z)| of "
                f"the solution exceed {HUGE:.3g}: use object and image units closer to each other"
            )
        if not _result_finite(res):
            raise ValueError(
                "object_points: the least-squares solution is not representable in float64 "
                "(a non-finite centre, residual or covariance)"
            )
        return res

    return wrapper


# ------------------------------------------------------------ a point at the projection centre


class PointAtCentreWarning(UserWarning):
    """A pose with an object point (nearly) at the projection centre exists and is not
    returned (its λ_min/λ_max is below ``MIN_SCALE_RATIO``)."""


def _scaled(v: Array) -> tuple[list[Array], Array]:
    """Components of the vectors v (..., 3) divided by their largest magnitude, and that
    magnitude (component arithmetic: numpy's reductions over an axis of 3 are slow)."""
    big = np.maximum(np.maximum(np.abs(v[..., 0]), np.abs(v[..., 1])), np.abs(v[..., 2]))
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / np.where(big > 0, big, 1.0)
    return [v[..., c] * inv for c in range(3)], big


def _length(u: list[Array], big: Array) -> Array:
    return big * np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])


def _angles(a: list[Array], b: list[Array]) -> Array:
    """The angles between vectors with components a and b: atan2 of |a × b| and a·b."""
    cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    return np.arctan2(_length(cross, 1.0), a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def points_at_centre(
    image: Array, objects: Array, z: Array, ratio: float, scales: Array, valid: Array
) -> NDArray[np.bool_]:
    """(N, 3): problem n (reduced image (N, 3, 2), objects (N, 3, 3), z (N,)) has a pose with
    point k within ``ratio`` of the projection centre that is not among its solutions
    (``scales`` (N, m, 3) where ``valid`` (N, m)).

    Such a pose has X0 ≈ X_k; then the angle at X_k between the other two object points
    equals the angle θ_ij between their rays (eq. 1 at X0 = X_k). Moving X0 by ε·D changes
    that angle by at most about 2ε·D/r (r the shorter side at X_k), so the pose exists
    within ``ratio`` when the two angles agree to that — unless a returned solution already
    has point k close to the centre (λ_k/λ_max ≤ 10⁴ ``ratio``), which is then the pose
    found. A tolerance of 10⁻² or more (point k nearly on another) is no test: not flagged."""
    rays = [
        _scaled(np.stack([image[:, i, 0] / z, image[:, i, 1] / z, -np.ones(len(z))], -1))
        for i in range(3)
    ]
    size = [_length(*ray) for ray in rays]
    spread = np.maximum(np.maximum(*size[:2]), size[2]) / np.minimum(np.minimum(*size[:2]), size[2])
    lam_max = np.maximum(np.maximum(scales[..., 0], scales[..., 1]), scales[..., 2])
    found = np.zeros(image.shape[:2], dtype=bool)
    for k in range(3):
        i, j = (m for m in range(3) if m != k)
        side_i = _scaled(objects[:, i] - objects[:, k])  # (pre-scaled: no overflow at 1e300)
        side_j = _scaled(objects[:, j] - objects[:, k])
        r_i, r_j = _length(*side_i), _length(*side_j)
        close = valid & (scales[..., k] <= 1e4 * ratio * lam_max)
        gap = np.abs(_angles(side_i[0], side_j[0]) - _angles(rays[i][0], rays[j][0]))
        with np.errstate(all="ignore"):
            tol = 4.0 * ratio * spread * (np.maximum(r_i, r_j) / np.minimum(r_i, r_j))
        found[:, k] = (np.minimum(r_i, r_j) > 0) & ~close.any(axis=1) & (gap <= tol) & (tol < 1e-2)
    return found
