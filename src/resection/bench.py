"""Benchmark: ``python -m resection.bench [-n N] [--protocol poselib|aerial|both] [--seed S]``.

Random P3P problems with known ground truth, solved by ``resection.p3p`` (one call per
problem), ``resection.p3p_batch`` (one call for all) — each with the compiled backend (the
extension built from the generated C, :mod:`resection.compiled`) and the numpy backend —, the
generated C export (a C harness
compiled on the fly times a loop in C), PoseLib's compiled C++ ``poselib::p3p`` (Ding et al.
2023) timed by a C++ loop (see :func:`poselib_p3p_cpp`), and ``poselib.p3p`` and
``cv2.solveP3P`` in Python loops (their per-call time includes the Python/pybind overhead, not
only the C++ solver). The table gives each solver's time relative to the PoseLib Python loop and
to PoseLib's C++ solver, and the ratio "C export / PoseLib C++" of one run. Accuracy
for every solver: fraction of problems whose ground truth is among the solutions (rotation
error < 1e-6 rad and centre error < 1e-6 relative to the object distance), median and 99th
percentile rotation error of the matching solution, mean number of solutions, spurious
solutions (returned poses that do not reproduce the three image rays within 1e-6 rad).

Protocols (see :func:`poselib_protocol`, :func:`aerial_protocol`):

* ``poselib`` — PoseLib's generator: uniform random rotation, t uniform in [−1, 1]³,
  image points uniform in a 70° field of view, depths (distance along the ray) in [0.1, 10];
* ``aerial`` — a near-nadir frame camera (camera constant 120 mm, 230 mm format) over flat
  terrain, flying height 800–1500 m, tilts ω, φ within ±3°, heading κ uniform in (−180°, 180°],
  object coordinates UTM-like (X ≈ 5·10⁵ m, Y ≈ 5.2·10⁶ m).

Timings on a shared machine are noisy; compare the ratios from one run.
"""

from __future__ import annotations

import argparse
import ctypes
import functools
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from resection import c_export, compiled, rotations
from resection.pose import AXIS_FLIP, from_camera_frame
from resection.solver import p3p, p3p_batch

Array = NDArray[np.float64]

ROTATION_TOLERANCE = 1e-6
CENTRE_TOLERANCE = 1e-6
RAY_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Problems:
    """N problems in eq. 1's convention with ground truth."""

    image: Array  # (N, 3, 2) reduced image coordinates
    objects: Array  # (N, 3, 3)
    camera_constant: Array  # (N,)
    rotation: Array  # (N, 3, 3) ground truth R (image → object)
    centre: Array  # (N, 3) ground truth X0

    def __len__(self) -> int:
        return self.image.shape[0]

    def __getitem__(self, index: slice) -> Problems:
        """The problems ``index`` (a slice) of this set."""
        return Problems(
            *(v[index] for v in (self.image, self.objects, self.camera_constant,
                                 self.rotation, self.centre))
        )  # fmt: skip

    def bearings(self) -> Array:
        """Unit ray directions in the OpenCV/PoseLib camera frame, F (x, y, −z) / |·|."""
        v = np.concatenate(
            [self.image, -self.camera_constant[:, None, None] * np.ones((1, 3, 1))], -1
        )
        v = v @ AXIS_FLIP
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    def normalised_image(self) -> Array:
        """OpenCV normalised image coordinates (x/z, −y/z) (camera matrix = identity)."""
        return self.image * np.array([1.0, -1.0]) / self.camera_constant[:, None, None]


def _random_rotations(n: int, rng: np.random.Generator) -> Array:
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return rotations.quaternion_to_matrix(q)


def poselib_protocol(n: int, rng: np.random.Generator, fov_deg: float = 70.0) -> Problems:
    """PoseLib's absolute-pose generator (benchmark/problem_generator.cc) for P3P.

    R_c uniform, t ∈ [−1, 1]³; x = (u, v, 1)/|·| with u, v uniform in ±tan(fov/2); the point
    is X = R_cᵀ(depth · x − t), depth ∈ [0.1, 10]. Converted to eq. 1 with z = 1.
    """
    rc = _random_rotations(n, rng)
    t = rng.uniform(-1.0, 1.0, (n, 3))
    s = np.tan(np.radians(fov_deg) / 2.0)
    uv = rng.uniform(-s, s, (n, 3, 2))
    x = np.concatenate([uv, np.ones((n, 3, 1))], -1)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    depth = rng.uniform(0.1, 10.0, (n, 3, 1))
    objects = np.einsum("nji,nkj->nki", rc, x * depth - t[:, None])
    rotation = np.swapaxes(rc, -1, -2) @ AXIS_FLIP  # R = R_cᵀ F
    centre = -np.einsum("nji,nj->ni", rc, t)  # X0 = −R_cᵀ t
    image = uv * np.array([1.0, -1.0])  # (x, y) = (u, −v) for z = 1
    return Problems(image, objects, np.ones(n), rotation, centre)


def half_turn_problem(delta: float, seed: int) -> Problems:
    """One PoseLib-protocol problem (seeded) whose ground-truth rotation is turned to the angle
    π − δ about a random axis, the camera-frame geometry kept: X = X0 + R (R_oldᵀ (X_old − X0)).
    The test case of the 180° remedy (the Cayley vector tan(θ/2)·n is unbounded there)."""
    rng = np.random.default_rng(seed)
    base = poselib_protocol(1, rng)
    r = rotations.axis_angle_to_matrix(rng.normal(size=3), np.pi - delta)
    rel = (base.objects[0] - base.centre[0]) @ base.rotation[0]
    objects = base.centre[0] + rel @ r.T
    return Problems(base.image, objects[None], base.camera_constant, r[None], base.centre)


def aerial_protocol(n: int, rng: np.random.Generator) -> Problems:
    """Near-nadir aerial frame camera over flat terrain (see the module docstring)."""
    z = 0.120
    half = 0.115
    tilt = np.radians(3.0)
    opk = np.stack(
        [rng.uniform(-tilt, tilt, n), rng.uniform(-tilt, tilt, n), rng.uniform(-np.pi, np.pi, n)],
        axis=-1,
    )
    rotation = rotations.opk_to_matrix(opk)
    terrain = 250.0
    height = rng.uniform(800.0, 1500.0, n)
    centre = np.stack(
        [5.0e5 + rng.uniform(-2e3, 2e3, n), 5.2e6 + rng.uniform(-2e3, 2e3, n), terrain + height],
        axis=-1,
    )
    image = rng.uniform(-half, half, (n, 3, 2))
    v = np.concatenate([image, -z * np.ones((n, 3, 1))], -1)
    d = np.einsum("nij,nkj->nki", rotation, v)  # object-space ray directions
    lam = (terrain - centre[:, None, 2]) / d[..., 2]
    objects = centre[:, None] + lam[..., None] * d
    return Problems(image, objects, np.full(n, z), rotation, centre)


PROTOCOLS = {"poselib": poselib_protocol, "aerial": aerial_protocol}


# ------------------------------------------------------------------------------ accuracy


def rotation_error(r: Array, r_ref: Array) -> Array:
    """Angle (rad) of r_refᵀ r, accurate for small errors (2 asin(|R − R_ref|_F / √8))."""
    fro = np.linalg.norm(np.asarray(r) - np.asarray(r_ref), axis=(-1, -2))
    return 2.0 * np.arcsin(np.minimum(fro / np.sqrt(8.0), 1.0))


def centre_error(c: Array, c_ref: Array, objects: Array) -> Array:
    """|X0 − X0_ref| relative to the distance from X0_ref to the object points' centroid."""
    ref = np.asarray(c_ref)
    scale = np.linalg.norm(ref - objects.mean(axis=-2), axis=-1)
    return np.linalg.norm(np.asarray(c) - ref, axis=-1) / scale


@dataclass(frozen=True)
class Solutions:
    """Up to ``slots`` solutions per problem: rotation (N, S, 3, 3), centre (N, S, 3), valid."""

    rotation: Array
    centre: Array
    valid: NDArray[np.bool_]

    def lists(self) -> list[list[tuple[Array, Array]]]:
        return [
            [(self.rotation[i, j], self.centre[i, j]) for j in np.nonzero(self.valid[i])[0]]
            for i in range(self.valid.shape[0])
        ]


def ray_errors(sol: Solutions, prob: Problems) -> Array:
    """(N, S): largest angle between the problem's image rays and those of each solution."""
    n = len(prob)
    v = np.concatenate([prob.image, -prob.camera_constant[:, None, None] * np.ones((n, 3, 1))], -1)
    d = np.einsum("nsij,nski->nskj", sol.rotation, prob.objects[:, None] - sol.centre[:, :, None])
    cos = np.sum(v[:, None] * d, -1) / (
        np.linalg.norm(v, axis=-1)[:, None] * np.maximum(np.linalg.norm(d, axis=-1), 1e-300)
    )
    return np.max(np.arccos(np.clip(cos, -1.0, 1.0)), axis=-1)


def matches(sol: Solutions, prob: Problems) -> tuple[NDArray[np.bool_], Array]:
    """(good, er), both (N, S): which solutions match the ground truth (rotation error
    < ROTATION_TOLERANCE rad and centre error < CENTRE_TOLERANCE relative), and every
    solution's rotation error."""
    er = rotation_error(sol.rotation, prob.rotation[:, None])
    ec = centre_error(sol.centre, prob.centre[:, None], prob.objects[:, None])
    return sol.valid & (er < ROTATION_TOLERANCE) & (ec < CENTRE_TOLERANCE), er


def matched_errors(sol: Solutions, prob: Problems) -> Array:
    """(N,): rotation error of the solution that matches the ground truth (the smallest if
    several do), NaN where none does."""
    return _best_match(*matches(sol, prob))


def _best_match(good: NDArray[np.bool_], er: Array) -> Array:
    best = np.where(good, er, np.inf).min(axis=1)
    return np.where(np.isfinite(best), best, np.nan)


@dataclass
class Accuracy:
    """Accumulated accuracy figures (see :func:`score`)."""

    problems: int = 0
    found: int = 0
    solutions: int = 0
    spurious: int = 0
    errors: list = None  # rotation errors of the matching solutions, one per found problem

    def add(self, sol: Solutions, prob: Problems) -> None:
        good, er = matches(sol, prob)
        best = _best_match(good, er)
        hit = np.isfinite(best)
        with np.errstate(invalid="ignore"):
            rays = ray_errors(sol, prob)
        bad = sol.valid & ~good & ~(rays <= RAY_TOLERANCE)
        self.problems += len(prob)
        self.found += int(hit.sum())
        self.solutions += int(sol.valid.sum())
        self.spurious += int(bad.sum())
        self.errors = (self.errors or []) + [best[hit]]

    def summary(self) -> dict:
        e = np.concatenate(self.errors) if self.errors else np.array([])
        return {
            "found": self.found / max(self.problems, 1),
            "missed": self.problems - self.found,
            "median": float(np.median(e)) if e.size else float("nan"),
            "p99": float(np.percentile(e, 99)) if e.size else float("nan"),
            "mean_solutions": self.solutions / max(self.problems, 1),
            "spurious": self.spurious,
        }


def score(prob: Problems, sol: Solutions) -> dict:
    """Fraction of problems whose ground truth is found, median / 99th-percentile rotation error
    of the matching solution, mean number of solutions, spurious solutions."""
    acc = Accuracy()
    acc.add(sol, prob)
    return acc.summary()


# ------------------------------------------------------------------------------- solvers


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


def _from_camera(n: int, raw: list, to_matrix, width: int) -> Solutions:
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


HARNESS = r"""
#include "resection_p3p.h"
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
/* Time resection_p3p over n problems read from a binary file, `reps` passes; write results. */
int main(int argc, char **argv)
{
    FILE *f = fopen(argv[1], "rb");
    long n, i, r, reps = atol(argv[3]);
    double *buf, *rot, *cen, best = 1e300;
    int *cnt;
    if (!f || fread(&n, sizeof n, 1, f) != 1) return 1;
    buf = malloc(sizeof(double) * 16 * n);
    rot = malloc(sizeof(double) * 36 * n);
    cen = malloc(sizeof(double) * 12 * n);
    cnt = malloc(sizeof(int) * n);
    if (fread(buf, sizeof(double), 16 * n, f) != (size_t)(16 * n)) return 1;
    fclose(f);
    for (r = 0; r < reps; ++r) {
        struct timespec t0, t1;
        double dt;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (i = 0; i < n; ++i) {
            const double *p = buf + 16 * i;
            cnt[i] = resection_p3p((const double(*)[2])p, (const double(*)[3])(p + 6), p[15],
                                   (double(*)[3][3])(rot + 36 * i), (double(*)[3])(cen + 12 * i));
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
        if (dt < best) best = dt;
    }
    f = fopen(argv[2], "wb");
    fwrite(&best, sizeof best, 1, f);
    fwrite(cnt, sizeof(int), n, f);
    fwrite(rot, sizeof(double), 36 * n, f);
    fwrite(cen, sizeof(double), 12 * n, f);
    fclose(f);
    return 0;
}
"""


def solve_c(prob: Problems, reps: int = 3) -> tuple[Solutions, float]:
    """The generated C export timed by a C loop (best of ``reps`` passes, -O3: the level of
    CMake's Release builds, as of PoseLib's wheel; the results are bit-identical to -O2's,
    C99 mode contracts no multiply-adds)."""
    cc = c_export.compiler()
    if cc is None:
        raise SolverUnavailable("no C compiler (set CC or install cc)")
    n = len(prob)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "harness.c").write_text(HARNESS)
        exe = d / "harness"
        cmd = [
            cc,
            "-std=c99",
            "-O3",
            "-D_POSIX_C_SOURCE=199309L",
            f"-I{c_export.SOURCE_DIR}",
            str(d / "harness.c"),
            str(c_export.SOURCE),
            "-o",
            str(exe),
            "-lm",
        ]
        subprocess.run(cmd, check=True, capture_output=True)
        data = np.concatenate(
            [prob.image.reshape(n, 6), prob.objects.reshape(n, 9), prob.camera_constant[:, None]],
            axis=1,
        )
        with open(d / "in.bin", "wb") as f:
            f.write(ctypes.c_long(n))
            f.write(np.ascontiguousarray(data).tobytes())
        subprocess.run([str(exe), str(d / "in.bin"), str(d / "out.bin"), str(reps)], check=True)
        raw = (d / "out.bin").read_bytes()
    best = np.frombuffer(raw[:8], dtype=np.float64)[0]
    cnt = np.frombuffer(raw[8 : 8 + 4 * n], dtype=np.int32)
    rest = np.frombuffer(raw[8 + 4 * n :], dtype=np.float64)
    rot = rest[: 36 * n].reshape(n, 4, 3, 3).copy()
    cen = rest[36 * n :].reshape(n, 4, 3).copy()
    valid = np.arange(4)[None, :] < cnt[:, None]
    return Solutions(
        np.where(valid[..., None, None], rot, 0.0), np.where(valid[..., None], cen, 0.0), valid
    ), float(best)


class SolverUnavailable(RuntimeError):
    """A solver that cannot run here (no compiler, symbol missing); its row is left out."""


#: ``int poselib::p3p(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& X,
#: std::vector<poselib::CameraPose>* output)``, exported by the poselib wheel's ``_core`` module.
POSELIB_P3P_SYMBOL = (
    "_ZN7poselib3p3pERKSt6vectorIN5Eigen6MatrixIdLi3ELi1ELi0ELi3ELi1EEESaIS3_EES7_"
    "PS0_INS_10CameraPoseESaIS8_EE"
)

# Stand-in types with PoseLib's mangled names and layouts (no Eigen/PoseLib headers here):
# Eigen::Matrix<double, 3, 1, 0, 3, 1> is three packed doubles, Vector4d four (16-byte aligned
# with SSE), and poselib::CameraPose is `struct alignas(32) { Vector4d q; Vector3d t; }`
# (q = (w, x, y, z) first, so t sits at byte 32 and sizeof is 64). The layout is checked at run
# time from the bytes the solver writes into the output vector, and the solutions are compared
# with the Python binding's in tests/test_bench_poselib_cpp.py.
CPP_HARNESS = r"""
#include <dlfcn.h>
#include <time.h>
#include <cstring>
#include <new>
#include <vector>

namespace Eigen {
template <typename Scalar, int Rows, int Cols, int Options, int MaxRows, int MaxCols>
struct Matrix;
template <> struct Matrix<double, 3, 1, 0, 3, 1> { double v[3]; };
template <> struct alignas(16) Matrix<double, 4, 1, 0, 4, 1> { double v[4]; };
}  // namespace Eigen

namespace poselib {
struct alignas(32) CameraPose {
    Eigen::Matrix<double, 4, 1, 0, 4, 1> q;
    Eigen::Matrix<double, 3, 1, 0, 3, 1> t;
};
}  // namespace poselib

typedef Eigen::Matrix<double, 3, 1, 0, 3, 1> Vec3;
typedef std::vector<poselib::CameraPose> Poses;
typedef int (*P3P)(const std::vector<Vec3> &, const std::vector<Vec3> &, Poses *);

/* Bytes between the vector's begin and end pointers (libstdc++: three pointers). */
static long used_bytes(const Poses &v)
{
    char *p[3];
    static_assert(sizeof v == sizeof p, "std::vector is not three pointers");
    std::memcpy(p, &v, sizeof p);
    return (long)(p[1] - p[0]);
}

/* Look poselib::p3p up in the already loaded module `library`; time `reps` passes of a loop
   over n problems as PoseLib's benchmark does (one reused output vector); keep the best pass;
   then one untimed pass copies the solutions out (q: n x 4 x 4, t: n x 4 x 3).
   Returns 0, or -1 module not loaded, -2 symbol missing, -3 layout mismatch,
   -4 out of memory, -5 more than four solutions. */
extern "C" int poselib_p3p_loop(const char *library, long n, const double *x, const double *X,
                                int reps, int *count, double *q, double *t, double *seconds)
{
    void *handle = dlopen(library, RTLD_NOW | RTLD_NOLOAD);
    if (!handle) return -1;
    P3P p3p = reinterpret_cast<P3P>(dlsym(handle, SYMBOL));
    if (!p3p) {
        dlclose(handle);
        return -2;
    }
    int status = 0;
    try {
        std::vector<std::vector<Vec3> > xs(n, std::vector<Vec3>(3)), Xs(n, std::vector<Vec3>(3));
        for (long i = 0; i < n; ++i)
            for (int k = 0; k < 3; ++k) {
                std::memcpy(xs[i][k].v, x + 9 * i + 3 * k, sizeof(Vec3));
                std::memcpy(Xs[i][k].v, X + 9 * i + 3 * k, sizeof(Vec3));
            }
        Poses out;
        double best = 1e300;
        for (int r = 0; r < reps; ++r) {
            timespec t0, t1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            for (long i = 0; i < n; ++i) {
                out.clear();
                p3p(xs[i], Xs[i], &out);
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
            double dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
            if (dt < best) best = dt;
        }
        *seconds = best;
        for (long i = 0; i < n && status == 0; ++i) {
            out.clear();
            int m = p3p(xs[i], Xs[i], &out);
            if (m < 0 || used_bytes(out) != m * (long)sizeof(poselib::CameraPose)) status = -3;
            else if (m > 4) status = -5;
            else {
                count[i] = m;
                for (int j = 0; j < m; ++j) {
                    std::memcpy(q + 16 * i + 4 * j, out[j].q.v, 4 * sizeof(double));
                    std::memcpy(t + 12 * i + 3 * j, out[j].t.v, 3 * sizeof(double));
                }
            }
        }
    } catch (const std::bad_alloc &) {
        status = -4;
    }
    dlclose(handle);
    return status;
}
"""

_CPP_ERRORS = {
    -1: "poselib._core is not loaded in this process",
    -2: f"poselib._core does not export {POSELIB_P3P_SYMBOL}",
    -3: "poselib::CameraPose layout differs from the stand-in (alignas(32) {Vector4d q, t})",
    -4: "out of memory",
    -5: "poselib::p3p returned more than four solutions",
}


@functools.cache
def _poselib_cpp_loop() -> ctypes._CFuncPtr:
    """Compile :data:`CPP_HARNESS` into a shared library and load it into this process."""
    cxx = shutil.which(os.environ.get("CXX", "c++"))
    if cxx is None:
        raise SolverUnavailable("no C++ compiler (set CXX or install c++)")
    with tempfile.TemporaryDirectory() as tmp:
        src, lib = Path(tmp) / "poselib_loop.cc", Path(tmp) / "poselib_loop.so"
        src.write_text(CPP_HARNESS)
        cmd = [cxx, "-std=c++17", "-O2", "-fPIC", "-shared", f'-DSYMBOL="{POSELIB_P3P_SYMBOL}"']
        res = subprocess.run(
            [*cmd, str(src), "-o", str(lib), "-ldl"], capture_output=True, text=True, check=False
        )
        if res.returncode != 0:
            raise SolverUnavailable(f"compiling the PoseLib C++ harness failed:\n{res.stderr}")
        fn = ctypes.CDLL(str(lib)).poselib_p3p_loop  # stays mapped after the file is deleted
    ptr = ctypes.c_void_p
    fn.argtypes = [ctypes.c_char_p, ctypes.c_long, ptr, ptr, ctypes.c_int, ptr, ptr, ptr, ptr]
    fn.restype = ctypes.c_int
    return fn


def poselib_p3p_cpp(x: Array, objects: Array, reps: int = 3) -> tuple[NDArray, Array, Array, float]:
    """PoseLib's compiled ``poselib::p3p`` on N problems, called from a C++ loop.

    ``x`` (N, 3, 3) unit bearing vectors (PoseLib requires them normalised), ``objects``
    (N, 3, 3). Returns (count (N,), q (N, 4, 4) as (w, x, y, z), t (N, 4, 3), best time of
    ``reps`` passes in seconds). The solver is looked up in the poselib extension already
    loaded by ``import poselib`` (dlopen with RTLD_NOLOAD + dlsym of the mangled name), so it
    runs with the wheel's own build flags. Raises :class:`SolverUnavailable` if it cannot.
    """
    try:
        import poselib
    except ImportError as e:
        raise SolverUnavailable(f"poselib not importable: {e}") from e
    fn = _poselib_cpp_loop()
    x = np.ascontiguousarray(x, dtype=np.float64)
    objects = np.ascontiguousarray(objects, dtype=np.float64)
    n = x.shape[0]
    if x.shape != (n, 3, 3) or objects.shape != (n, 3, 3):
        raise ValueError(f"x and objects must be (N, 3, 3), got {x.shape} and {objects.shape}")
    count = np.zeros(n, dtype=np.int32)
    q = np.zeros((n, 4, 4))
    t = np.zeros((n, 4, 3))
    seconds = np.zeros(1)
    status = fn(
        poselib._core.__file__.encode(),
        n,
        x.ctypes.data,
        objects.ctypes.data,
        reps,
        count.ctypes.data,
        q.ctypes.data,
        t.ctypes.data,
        seconds.ctypes.data,
    )
    if status != 0:
        raise SolverUnavailable(_CPP_ERRORS.get(status, f"harness status {status}"))
    return count, q, t, float(seconds[0])


def solve_poselib_cpp(prob: Problems, reps: int = 3) -> tuple[Solutions, float]:
    """PoseLib's compiled ``poselib::p3p`` timed by a C++ loop (best of ``reps`` passes);
    same inputs and conversions as :func:`solve_poselib`."""
    count, q, t, dt = poselib_p3p_cpp(prob.bearings(), prob.objects, reps)
    raw = [[(q[i, j], t[i, j]) for j in range(count[i])] for i in range(len(prob))]
    return _from_camera(len(prob), raw, _quaternions, 4), dt


POSELIB_LOOP = "poselib.p3p (Python loop)"
POSELIB_CPP = "poselib::p3p (C++ loop)"
C_EXPORT = "C export (C loop)"

SINGLE = ("resection.p3p (compiled)", "resection.p3p (numpy)")

SOLVERS = {
    SINGLE[0]: solve_resection,
    SINGLE[1]: functools.partial(solve_resection, backend="numpy"),
    "resection.p3p_batch (compiled)": solve_batch,
    "resection.p3p_batch (numpy)": functools.partial(solve_batch, backend="numpy"),
    C_EXPORT: solve_c,
    POSELIB_CPP: solve_poselib_cpp,
    POSELIB_LOOP: solve_poselib,
    "cv2.solveP3P (Python loop)": solve_opencv,
}


def run(
    n: int, protocol: str, seed: int, *, chunk: int = 100_000, single: int = 2_000
) -> list[dict]:
    """Time and score every solver on ``n`` problems (generated and solved in chunks).

    ``resection.p3p`` (one Python call per problem) is timed and scored on the first
    ``single`` problems only (its per-call overhead makes 10⁶ calls impractical). The
    ``(compiled)`` rows use the extension built from the generated C (:mod:`resection.compiled`),
    the ``(numpy)`` rows the vectorised generated kernels. A solver
    that raises :class:`SolverUnavailable` gets a row ``{"solver", "unavailable": reason}``.
    """
    rng = np.random.default_rng(seed)
    missing: dict[str, str] = {}
    acc = {name: Accuracy() for name in SOLVERS}
    secs = dict.fromkeys(SOLVERS, 0.0)
    count = dict.fromkeys(SOLVERS, 0)
    done = 0
    while done < n:
        m = min(chunk, n - done)
        prob = PROTOCOLS[protocol](m, rng)
        for name, fn in SOLVERS.items():
            if name in missing:
                continue
            sub = prob
            if name in SINGLE:
                k = min(m, single - count[name])
                if k <= 0:
                    continue
                sub = prob[:k]
            try:
                sol, dt = fn(sub)
            except SolverUnavailable as e:
                missing[name] = str(e)
                continue
            acc[name].add(sol, sub)
            secs[name] += dt
            count[name] += len(sub)
        done += m
    return [
        {"solver": name, "unavailable": missing[name]}
        if name in missing
        else {
            "solver": name,
            "n": count[name],
            "ns": secs[name] / count[name] * 1e9,
            **acc[name].summary(),
        }
        for name in SOLVERS
    ]


def table(rows: list[dict], protocol: str, n: int) -> str:
    """Markdown table of :func:`run`'s rows, then the ratio C export / PoseLib C++ of this run.

    "speed vs poselib loop" = (PoseLib Python loop time) / (row's time); "time vs poselib C++"
    = (row's time) / (PoseLib's compiled solver's time).
    """
    ns = {r["solver"]: r["ns"] for r in rows if "ns" in r}
    lines = [
        f"protocol {protocol}, N = {n}",
        "| solver | problems | time/problem | speed vs poselib loop | time vs poselib C++ | "
        "GT found | missed | median rot. err | p99 rot. err | mean #sol | spurious |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def ratio(num: str | None, den: str | None, value: float) -> str:
        a = value if num is None else ns.get(num)
        b = value if den is None else ns.get(den)
        return "–" if a is None or b is None else f"{a / b:.2f}×"

    for r in rows:
        if "unavailable" in r:
            lines.append(f"| {r['solver']} | not run: {r['unavailable']} |" + " |" * 9)
            continue
        lines.append(
            f"| {r['solver']} | {r['n']} | {r['ns']:.0f} ns | "
            f"{ratio(POSELIB_LOOP, None, r['ns'])} | {ratio(None, POSELIB_CPP, r['ns'])} | "
            f"{100 * r['found']:.5f} % | {r['missed']} | {r['median']:.2e} | {r['p99']:.2e} | "
            f"{r['mean_solutions']:.4f} | {r['spurious']} |"
        )
    lines.append(
        f"\n{C_EXPORT} / {POSELIB_CPP}, same run: {ratio(C_EXPORT, POSELIB_CPP, 0.0)} "
        "the time per solve"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m resection.bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-n", type=int, default=100_000, help="problems per protocol")
    parser.add_argument("--protocol", choices=[*PROTOCOLS, "both"], default="both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--single", type=int, default=2_000, help="problems for resection.p3p")
    args = parser.parse_args(argv)
    protocols = list(PROTOCOLS) if args.protocol == "both" else [args.protocol]
    for p in protocols:
        print(table(run(args.n, p, args.seed, single=args.single), p, args.n))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
