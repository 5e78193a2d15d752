"""Solver adapters: each takes :class:`Problems` and returns (:class:`Solutions`, seconds).

``resection.p3p`` (one call per problem) and ``resection.p3p_batch`` (one call for all) with
either backend, the generated C export in a C loop, PoseLib's compiled ``poselib::p3p`` in a
C++ loop, and ``poselib.p3p`` and ``cv2.solveP3P`` in Python loops (their per-call time includes
the binding overhead, not only the C++ solver). Peers' camera-frame poses are converted to
eq. 1 (``resection.pose.from_camera_frame``).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from resection import compiled, p3p, p3p_batch, rotations
from resection.bench.native import SolverUnavailable, c_loop, poselib_p3p_cpp
from resection.bench.problems import Array, Problems
from resection.bench.scoring import Solutions
from resection.pose import from_camera_frame

__all__ = [
    "SolverUnavailable",
    "solve_batch",
    "solve_c",
    "solve_opencv",
    "solve_poselib",
    "solve_poselib_cpp",
    "solve_resection",
]


def _pad(per_problem: list[list[tuple[Array, Array]]], slots: int = 4) -> Solutions:
    n = len(per_problem)
    slots = max([slots, *(len(s) for s in per_problem)])
    rot = np.zeros((n, slots, 3, 3))
    cen = np.zeros((n, slots, 3))
    valid = np.zeros((n, slots), dtype=bool)
    for i, sols in enumerate(per_problem):
        for j, (r, c) in enumerate(sols):
            rot[i, j], cen[i, j], valid[i, j] = r, c, True
    return Solutions(rot, cen, valid)


def _need_compiled(backend: str) -> None:
    if backend == "compiled" and not compiled.available():
        raise SolverUnavailable(compiled.reason())


def solve_resection(prob: Problems, backend: str = "compiled") -> tuple[Solutions, float]:
    """``resection.p3p`` called once per problem (with its input checks; ``Pose.condition`` is
    computed only when read, so not timed here)."""
    _need_compiled(backend)
    t0 = time.perf_counter()
    out = [
        p3p(prob.image[i], prob.objects[i], prob.camera_constant[i], backend=backend)
        for i in range(len(prob))
    ]
    dt = time.perf_counter() - t0
    return _pad([[(p.rotation, p.centre) for p in sols] for sols in out]), dt


def solve_batch(prob: Problems, backend: str = "compiled") -> tuple[Solutions, float]:
    """``resection.p3p_batch`` called once for all problems."""
    _need_compiled(backend)
    t0 = time.perf_counter()
    res = p3p_batch(prob.image, prob.objects, prob.camera_constant, backend=backend)
    dt = time.perf_counter() - t0
    return Solutions(res.rotation, res.centre, res.valid), dt


def _from_camera(
    n: int, raw: list, to_matrix: Callable[[Array, Array], Array], width: int
) -> Solutions:
    """Pad per-problem lists of (rotation parameters, t) and convert to eq. 1 (vectorised)."""
    slots = max([4, *(len(s) for s in raw)])
    par = np.zeros((n, slots, width))
    t = np.zeros((n, slots, 3))
    valid = np.zeros((n, slots), dtype=bool)
    for i, sols in enumerate(raw):
        for j, (a, b) in enumerate(sols):
            par[i, j], t[i, j], valid[i, j] = a, b, True
    # a peer may return non-finite poses: kept as (NaN) solutions, so they count as spurious
    broken = valid & ~(np.all(np.isfinite(par), axis=-1) & np.all(np.isfinite(t), axis=-1))
    ok = valid & ~broken
    rc = to_matrix(np.where(ok[..., None], par, 0.0), ok)
    r, c = from_camera_frame(rc, np.where(ok[..., None], t, 0.0))
    r = np.where(ok[..., None, None], r, np.where(broken[..., None, None], np.nan, 0.0))
    c = np.where(ok[..., None], c, np.where(broken[..., None], np.nan, 0.0))
    return Solutions(r, c, valid)


def _quaternions(q: Array, valid: Array) -> Array:
    q = np.where(valid[..., None], q, np.array([1.0, 0.0, 0.0, 0.0]))
    return rotations.quaternion_to_matrix(q / np.linalg.norm(q, axis=-1, keepdims=True))


def _rodrigues(rv: Array, valid: Array) -> Array:
    return rotations.rotation_vector_to_matrix(np.where(valid[..., None], rv, 0.0))


def solve_poselib(prob: Problems) -> tuple[Solutions, float]:
    """``poselib.p3p`` in a Python loop (includes pybind11 argument/result conversion)."""
    import poselib

    x, objects = prob.bearings(), prob.objects
    pairs = [(x[i], objects[i]) for i in range(len(prob))]
    t0 = time.perf_counter()
    raw = [poselib.p3p(xi, Xi) for xi, Xi in pairs]
    dt = time.perf_counter() - t0
    return _from_camera(
        len(prob), [[(s.q, s.t) for s in sols] for sols in raw], _quaternions, 4
    ), dt


def solve_opencv(prob: Problems) -> tuple[Solutions, float]:
    """``cv2.solveP3P`` (SOLVEPNP_P3P, Ding et al.) in a Python loop."""
    import cv2

    img, objects = prob.normalised_image(), prob.objects
    k = np.eye(3)
    args = [
        (np.ascontiguousarray(objects[i]), np.ascontiguousarray(img[i])) for i in range(len(prob))
    ]
    t0 = time.perf_counter()
    raw = [cv2.solveP3P(o, m, k, None, flags=cv2.SOLVEPNP_P3P) for o, m in args]
    dt = time.perf_counter() - t0
    per = [
        [(r.reshape(3), tv.reshape(3)) for r, tv in zip(rv, tvs, strict=True)] for _, rv, tvs in raw
    ]
    return _from_camera(len(prob), per, _rodrigues, 3), dt


def solve_c(
    prob: Problems, reps: int = 3, *, batch: bool = False, extra_flags: tuple[str, ...] = ()
) -> tuple[Solutions, float]:
    """The generated C export timed by a C loop (best of ``reps`` passes; flags
    :data:`resection.bench.native.BUILD_FLAGS` and ``extra_flags``); ``batch``: its batch
    entry point instead."""
    count, rot, cen, best = c_loop(
        prob.image, prob.objects, prob.camera_constant, reps, batch=batch, extra_flags=extra_flags
    )
    valid = np.arange(4)[None, :] < count[:, None]
    rot = np.where(valid[..., None, None], rot, 0.0)
    return Solutions(rot, np.where(valid[..., None], cen, 0.0), valid), best


def solve_poselib_cpp(prob: Problems, reps: int = 3) -> tuple[Solutions, float]:
    """PoseLib's compiled ``poselib::p3p`` timed by a C++ loop (best of ``reps`` passes);
    same inputs and conversions as :func:`solve_poselib`."""
    count, q, t, dt = poselib_p3p_cpp(prob.bearings(), prob.objects, reps)
    raw = [[(q[i, j], t[i, j]) for j in range(count[i])] for i in range(len(prob))]
    return _from_camera(len(prob), raw, _quaternions, 4), dt


Adapter = Callable[[Problems], tuple[Solutions, float]]
