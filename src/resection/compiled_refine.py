"""The compiled refinement of :func:`resection.resect`: Gauss–Newton and the statistics in C.

``resection._refine_c`` is built at install time by ``setup.py`` (optional: without a C
compiler only the numpy path exists) from the hand-written driver ``_refine_ext.c`` and the
generated kernels ``_generated/c/resection_collinearity.h`` (the collinearity equations with
their design matrix, and R_X(ω) R_Y(φ) R_Z(κ)). As :mod:`resection.compiled`, a build whose
embedded SHA-256 is not that of the header installed next to this module is refused with a
``RuntimeWarning``: :func:`available` is then ``False`` and :func:`reason` says why.

The numpy functions :func:`resection.n_point.refine` (with ``backend="numpy"``) and
:func:`resection.classical.precision` are the reference; :func:`refine` and
:func:`statistics` return ``None`` where the C path hands over to them (normal equations that
over- or underflow or are singular: the SVD route).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from resection import _extension
from resection._generated import build as _build

Array = NDArray[np.float64]

#: The generated header shipped as package data, which the extension must be built from.
SOURCE = Path(__file__).resolve().parent / "_generated" / _build.REFINE_HEADER

EXTENSION = _extension.BuiltExtension("resection._refine_c", SOURCE, "compiled refinement")


def available() -> bool:
    """Whether the compiled refinement can be used (built, and from the current header)."""
    return EXTENSION.state()[0] is not None


def reason() -> str:
    """Why the compiled refinement is not available ("" when it is)."""
    return EXTENSION.state()[1]


def _c_array(a: Array) -> Array:
    return np.ascontiguousarray(a, dtype=np.float64)


def refine(
    rotation: Array,
    centre: Array,
    image: Array,
    objects: Array,
    z: float,
    max_iterations: int,
    spread: float,
    tolerances: tuple[float, float],
    halvings: int,
) -> tuple[Array, Array, int, bool] | None:
    """Gauss–Newton from (R, X0) by the rule of :func:`resection.n_point.refine`: (R, X0,
    iterations, converged), or ``None`` where the numpy refinement must run instead.
    ``tolerances`` = (angle, centre); the module must be :func:`available`."""
    module = EXTENSION.state()[0]
    image, objects = _c_array(image), _c_array(objects)
    n = image.shape[0]
    r, c = np.array(rotation, dtype=np.float64), np.array(centre, dtype=np.float64)
    work = np.empty(4 * n)
    outcome, iterations = module.refine(
        image, objects, float(z), r, c, work, n, int(max_iterations), float(spread),
        float(tolerances[0]), float(tolerances[1]), int(halvings),
    )  # fmt: skip
    if outcome < 0:
        return None
    return r, c, iterations, outcome == 1


def statistics(
    rotation: Array, centre: Array, opk: Array, image: Array, objects: Array, z: float
) -> tuple[Array, Array, float, Array] | None:
    """(residuals (n, 2), λ (n,), sum of squared residuals, N = AᵀA (6, 6) of the design
    matrix in (X0, Y0, Z0, ω, φ, κ), ω-φ-κ = ``opk``) at the pose, as
    :func:`resection.classical.image_residuals` and :func:`resection.classical.design_matrix`
    give them; ``None`` where N is not finite or has a diagonal entry ≤ 1e-280 (the numpy
    route, pre-scaled against over- and underflow, must be taken)."""
    module = EXTENSION.state()[0]
    image, objects = _c_array(image), _c_array(objects)
    n = image.shape[0]
    trig = np.concatenate([np.cos(opk), np.sin(opk)])
    residuals, lam, normal = np.empty((n, 2)), np.empty(n), np.empty((6, 6))
    cost = module.statistics(
        image, objects, float(z), _c_array(rotation), _c_array(centre), trig, residuals, lam,
        normal, n,
    )  # fmt: skip
    d = np.diag(normal)
    if not (np.isfinite(cost) and np.all(np.isfinite(normal)) and np.all(d > 1e-280)):
        return None
    return residuals, lam, cost, normal


def mean_squared_errors(
    rotations: Array, centres: Array, image: Array, objects: Array, z: float
) -> Array:
    """Mean squared reprojection error (m,) over all points of each pose (m, 3, 3), (m, 3);
    inf where a point is behind the camera (the mean over ``resect._squared_errors``)."""
    module = EXTENSION.state()[0]
    rots, cens = _c_array(rotations), _c_array(centres)
    out = np.empty(rots.shape[0])
    module.scores(
        rots, cens, _c_array(image), _c_array(objects), float(z), out, rots.shape[0],
        image.shape[0],
    )  # fmt: skip
    return out


def spread_bounds(unit: Array, objects: Array, pick: NDArray[np.int64]) -> tuple[Array, Array]:
    """The law-of-sines bounds of the spread rule (``_validation._sine_bounds``): dist (N, n)
    and dmax (N,) from unit rays (N, n, 3), objects (N, n, 3) and the picked indices."""
    module = EXTENSION.state()[0]
    unit, objects = _c_array(unit), _c_array(objects)
    pick = np.ascontiguousarray(pick, dtype=np.int64)
    nprob, n = objects.shape[:2]
    dist, dmax = np.empty((nprob, n)), np.empty(nprob)
    module.spread(unit, objects, pick, dist, dmax, nprob, n, pick.size)
    return dist, dmax


def triple_scores(
    image: Array, z: float, unit: Array, triples: NDArray[np.int64], threshold: float
) -> Array:
    """``resect.triple_scores`` in C (the same operations): image-triangle areas (m,), −1
    where the triangle of the unit-scaled object points ``unit`` has area ≤ ``threshold``."""
    module = EXTENSION.state()[0]
    triples = np.ascontiguousarray(triples, dtype=np.int64)
    out = np.empty(triples.shape[0])
    module.triples(
        _c_array(image), float(z), _c_array(unit), triples, float(threshold), out,
        image.shape[0], triples.shape[0],
    )  # fmt: skip
    return out


def spread_terms(image: Array, objects: Array, z: Array) -> tuple[Array, Array, Array, Array]:
    """``_validation._spread_terms`` of one problem (image (1, n, 2), objects (1, n, 3), z
    (1,)) in C, the same operations: (|v_i| / z (1, n), dist (1, n), dmax (1,), max |t| (1,))."""
    module = EXTENSION.state()[0]
    n = image.shape[1]
    ray_len, dist, scratch = np.empty((1, n)), np.empty((1, n)), np.empty(5 * n)
    dmax, tangent = module.spread_terms(
        _c_array(image), _c_array(objects), float(z[0]), ray_len, scratch, dist, n
    )
    return ray_len, dist, np.array([dmax]), np.array([tangent])


def degenerate(image: Array, objects: Array, z: Array, parallel: float) -> NDArray[np.bool_]:
    """``solver.degenerate`` in C (the same tests in the same operations): (N,) the P3P
    problems (image (N, 3, 2), objects (N, 3, 3), z (N,)) that ``p3p`` refuses."""
    module = EXTENSION.state()[0]
    out = np.empty(image.shape[0])
    module.degenerate(
        _c_array(image), _c_array(objects), _c_array(z), float(parallel), out, image.shape[0]
    )
    return out != 0.0


def points_at_centre(
    image: Array, objects: Array, z: Array, ratio: float, scales: Array, valid: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """``single.points_at_centre_of`` in C for N problems (the same tests in the same
    operations): (N, 3), problem n (reduced image (N, 3, 2), objects (N, 3, 3), z (N,)) has a
    pose with point k within ``ratio`` of the centre that is not among its solutions
    (``scales`` (N, m, 3) where ``valid`` (N, m))."""
    module = EXTENSION.state()[0]
    n, m = valid.shape
    out = np.empty((n, 3))
    module.at_centre(
        _c_array(image),
        _c_array(objects),
        _c_array(z),
        float(ratio),
        _c_array(scales),
        _c_array(valid),
        out,
        n,
        m,
    )
    return out != 0.0


#: Smallest Cholesky pivot of the equilibrated normal matrix (unit diagonal) inverted in C;
#: below it (near rank deficiency) numpy's pseudo-inverse is taken.
PIVOT = 1e-10


def cofactor(normal: Array, pivot: float = PIVOT) -> Array | None:
    """N⁻¹ (6, 6) of a symmetric normal matrix by Cholesky on N equilibrated by √diag(N) (as
    :func:`resection.classical.precision`), or ``None`` where numpy's ``pinv`` must be used:
    N not finite, a diagonal entry ≤ 1e-280, or a pivot ≤ ``pivot``."""
    module = EXTENSION.state()[0]
    out = np.empty((6, 6))
    return out if module.cofactor(_c_array(normal), float(pivot), out) else None
