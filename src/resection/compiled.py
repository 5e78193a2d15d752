"""The compiled backend: the generated C99 solver looped over N problems in C.

``resection._p3p_c`` is built at install time by ``setup.py`` (optional: without a C compiler
the install succeeds and only the numpy path exists) from the generated
``_generated/c/resection_p3p.c`` and the wrapper ``_p3p_ext.c``. It embeds the SHA-256 of
the generated source it was compiled from; a build whose digest differs from the source
installed next to this module (a stale build after ``python -m derivations`` regenerated the
solver) is refused with a ``RuntimeWarning``: :func:`available` is then ``False`` and
:func:`reason` says to re-run ``pip install -e .`` (the guard is
:class:`resection._extension.BuiltExtension`, shared with :mod:`resection.compiled_refine`).

:func:`solve_batch` returns the conventions of :class:`resection.P3PBatch`: per problem up
to four solutions, valid ones first by increasing λ1, zeros in the slots that are not valid.
"""

from __future__ import annotations

import itertools
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from resection import _extension
from resection._generated import build as _build
from resection._validation import positive_int, real_array

Array = NDArray[np.float64]

#: The generated C source shipped as package data, which the extension must be built from.
SOURCE = Path(__file__).resolve().parent / "_generated" / _build.SOURCE

_SLOTS = np.arange(4)
EXTENSION = _extension.BuiltExtension("resection._p3p_c", SOURCE, "compiled P3P backend")


def source_digest() -> str | None:
    """SHA-256 (hex) of :data:`SOURCE`, or ``None`` if the file is missing."""
    return EXTENSION.digest()


def available() -> bool:
    """Whether the compiled backend can be used (built, and from the current source)."""
    return EXTENSION.state()[0] is not None


def reason() -> str:
    """Why the compiled backend is not available ("" when it is)."""
    return EXTENSION.state()[1]


def _float64(value: ArrayLike, name: str) -> Array:
    """``value`` as a C-contiguous float64 array (as is where it already is one: no copy)."""
    arr = real_array(value, name)  # (float64 arrays pass through unchanged)
    # (np.ascontiguousarray would make a 0-d array 1-d)
    return arr if arr.ndim == 0 or arr.flags.c_contiguous else np.ascontiguousarray(arr)


def solve_batch(
    image: ArrayLike,
    objects: ArrayLike,
    camera_constant: ArrayLike,
    principal_point: ArrayLike | None = None,
    *,
    scales: bool = False,
    threads: int = 1,
) -> tuple[Array, Array, NDArray[np.bool_]] | tuple[Array, Array, NDArray[np.bool_], Array]:
    """N P3P problems solved by the generated C solver (eqs. 1–16), looped in C.

    ``image`` (N, 3, 2) image coordinates, ``objects`` (N, 3, 3), ``camera_constant`` (N,)
    or scalar, ``principal_point`` (2,) or (N, 2) subtracted here (the C solver takes reduced
    coordinates); ``None`` means they are reduced already. Returns ``(rotation (N, 4, 3, 3),
    centre (N, 4, 3), valid (N, 4))``, and with ``scales=True`` also the scale factors
    λ (N, 4, 3) of eq. 1 (the solver's own, in input units): valid solutions first by
    increasing λ1, zeros elsewhere (as :func:`resection.p3p_batch`). Shapes are checked
    (``ValueError`` naming the argument); values are not: a problem with non-finite values,
    z ≤ 0 or a degenerate configuration simply has no solution. ``RuntimeError`` with
    :func:`reason` if the backend is not :func:`available`. ``threads`` > 1 splits the
    problems into that many contiguous parts solved at once (the C loop releases the GIL);
    the results are the same bit for bit.
    """
    module, why = EXTENSION.state()
    if module is None:
        raise RuntimeError(f"compiled backend not available: {why}")
    threads = positive_int(threads, "threads")
    # shapes, item types and contiguity are checked by the extension (errors name the argument)
    im = _float64(image, "image")
    obj = _float64(objects, "objects")
    n = im.shape[0] if im.ndim == 3 else 0
    z = camera_constant
    if type(z) is not float:
        z = _float64(z, "camera_constant")
    if type(z) is float or z.ndim == 0:  # one camera constant for all: (N,), filled (fast)
        z, value = np.empty(n), z
        z.fill(value)
    if principal_point is not None:
        pp = real_array(principal_point, "principal_point")
        if pp.shape not in ((2,), (n, 2)):
            raise ValueError(f"principal_point: expected shape (2,) or ({n}, 2), got {pp.shape}")
        im = np.ascontiguousarray(im - (pp if pp.ndim == 1 else pp[:, None, :]))
    rotation = np.empty((n, 4, 3, 3))
    centre = np.empty((n, 4, 3))
    count = np.empty(n, dtype=np.intc)
    lam = np.empty((n, 4, 3)) if scales else None
    arrays = (im, obj, z, rotation, centre, count, lam)
    if threads > 1 and n >= 2 * threads:
        # slices along the first axis of C-contiguous arrays are C-contiguous buffers
        bounds = np.linspace(0, n, threads + 1).astype(int)
        parts = [
            tuple(None if a is None else a[i:j] for a in arrays)
            for i, j in itertools.pairwise(bounds)
        ]
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(lambda part: module.solve(*part), parts))
    else:
        module.solve(*arrays)
    valid = _SLOTS < count[:, None]
    return (rotation, centre, valid, lam) if scales else (rotation, centre, valid)


def solve_one(
    image: Array, objects: Array, z: Array
) -> tuple[Array, Array, NDArray[np.bool_], Array]:
    """:func:`solve_batch` with ``scales=True`` of one checked problem: ``image`` (1, 3, 2),
    ``objects`` (1, 3, 3) and ``z`` (1,), C-contiguous float64, reduced (as
    :func:`resection.p3p` builds them); without the argument handling that a single call
    would mostly be."""
    module, why = EXTENSION.state()
    if module is None:
        raise RuntimeError(f"compiled backend not available: {why}")
    rotation, centre, lam = np.empty((1, 4, 3, 3)), np.empty((1, 4, 3)), np.empty((1, 4, 3))
    count = np.empty(1, dtype=np.intc)
    module.solve(image, objects, z, rotation, centre, count, lam)  # (checks the buffers)
    return rotation, centre, _SLOTS < count[:, None], lam
