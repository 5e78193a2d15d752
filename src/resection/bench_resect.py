"""Benchmark: :func:`resection.resect` against OpenCV on the same correspondences, same run.

``python -m resection.bench_resect [--points 200 2000] [--views 20] [--seed 0]``

For each point count, ``views`` seeded synthetic views (:func:`synthetic_view`: a 1280 × 960
pixel camera, f = 1000 px, object points 4–12 m in front, 0.5 px Gaussian noise) are solved

* without blunders by ``resect`` and ``cv2.solvePnP`` (SOLVEPNP_ITERATIVE), and
* with 30 % of the image points replaced by uniform random pixels by ``resect(ransac=True)``
  and ``cv2.solvePnPRansac`` (SOLVEPNP_ITERATIVE, ``iterationsCount`` 10,000 so that both
  stop by their adaptive confidence rule), at the same inlier threshold (``--threshold``, px)
  and confidence (``--confidence``).

Reported per method: the median time per view, the ratio resect / OpenCV of the medians, and
the RMS over the views of the rotation (degrees) and centre (m) errors against the true pose
(both methods end in least squares on their inliers, so per view they differ by chance).
Timing is wall clock (``time.perf_counter``) of each call, the two methods called in turn on
each view (so that both see the same machine load); per view and method the fastest of
``--repeat`` calls is kept, and the ratio is that of the medians over the views.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from resection.camera import Camera
from resection.n_point import resect
from resection.pose import Pose
from resection.rotations import axis_angle_to_matrix

Array = NDArray[np.float64]

CAMERA = Camera(1000.0, 1000.0, 640.0, 480.0, y_axis="down")
SIZE = (1280, 960)


@dataclass(frozen=True)
class View:
    """One synthetic view: pixels (n, 2) (y down), object points (n, 3), the true pose, and
    the mask of the points that are not blunders."""

    pixels: Array
    objects: Array
    pose: Pose
    good: NDArray[np.bool_]


def synthetic_view(
    n: int,
    rng: np.random.Generator,
    camera: Camera = CAMERA,
    *,
    noise: float = 0.5,
    outliers: float = 0.0,
    size: tuple[int, int] = SIZE,
    depth: tuple[float, float] = (4.0, 12.0),
    offset: Array | None = None,
) -> View:
    """``n`` object points seen by ``camera`` from a random pose: uniform pixels in the image,
    depths uniform in ``depth`` (m), the object points placed by the pose (object frame moved
    by ``offset``); ``noise`` px Gaussian noise; a fraction ``outliers`` of the pixels
    replaced by uniform random ones."""
    axis = rng.normal(size=3)
    rotation = axis_angle_to_matrix(axis / np.linalg.norm(axis), rng.uniform(0, np.pi))
    centre = rng.normal(scale=10.0, size=3) + (0.0 if offset is None else offset)
    pixels = rng.uniform((0, 0), size, (n, 2))
    image = camera.image_coordinates(pixels)  # eq. 1, principal point at the origin
    rays = np.concatenate([image, np.full((n, 1), -camera.camera_constant)], axis=1)
    lam = rng.uniform(*depth, n) / camera.camera_constant
    objects = centre + lam[:, None] * rays @ rotation.T  # eq. 1
    observed = pixels + rng.normal(scale=noise, size=pixels.shape)
    good = np.ones(n, dtype=bool)
    bad = rng.permutation(n)[: round(outliers * n)]
    good[bad] = False
    observed[bad] = rng.uniform((0, 0), size, (bad.size, 2))
    return View(observed, objects, Pose(rotation, centre), good)


def _angle(r: Array, r_ref: Array) -> float:
    c = (np.trace(r.T @ r_ref) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _cv_matrix(camera: Camera) -> Array:
    return np.array([[camera.fx, 0, camera.cx], [0, camera.fy, camera.cy], [0, 0, 1.0]])


def solve_resect(view: View, ransac: bool, threshold: float, confidence: float) -> Pose:
    if ransac:
        return resect(
            view.pixels, view.objects, camera=CAMERA, ransac=True, threshold=threshold,
            confidence=confidence,
        )  # fmt: skip
    return resect(view.pixels, view.objects, camera=CAMERA)


def solve_opencv(view: View, ransac: bool, threshold: float, confidence: float) -> Pose:
    import cv2

    k = _cv_matrix(CAMERA)
    if ransac:
        ok, rvec, tvec, _ = cv2.solvePnPRansac(
            view.objects, view.pixels, k, None, iterationsCount=10_000,
            reprojectionError=threshold, confidence=confidence, flags=cv2.SOLVEPNP_ITERATIVE,
        )  # fmt: skip
    else:
        ok, rvec, tvec = cv2.solvePnP(view.objects, view.pixels, k, None)
    if not ok:
        raise RuntimeError("OpenCV found no pose")
    return Pose.from_opencv(rvec, tvec)


def _timed(solver: Callable[..., Pose], view: View, *settings) -> tuple[float, Pose]:
    t0 = time.perf_counter()
    pose = solver(view, *settings)
    return time.perf_counter() - t0, pose


def _summary(seconds: Array, poses: list[Pose], views: list[View]) -> tuple[float, float, float]:
    """(median seconds, RMS rotation error in degrees, RMS centre error in m) over the views."""
    rot = [_angle(p.rotation, v.pose.rotation) for p, v in zip(poses, views, strict=True)]
    cen = [
        float(np.linalg.norm(p.centre - v.pose.centre)) for p, v in zip(poses, views, strict=True)
    ]
    rms = (float(np.sqrt(np.mean(np.square(e)))) for e in (rot, cen))
    return float(np.median(seconds)), *rms


def run(
    points: list[int], views: int, seed: int, threshold: float, confidence: float, repeat: int
) -> list[dict]:
    solvers = (("resect", solve_resect), ("opencv", solve_opencv))
    rows = []
    for n in points:
        for ransac in (False, True):
            rng = np.random.default_rng(seed)
            data = [synthetic_view(n, rng, outliers=0.3 if ransac else 0.0) for _ in range(views)]
            best = {name: np.full(views, np.inf) for name, _ in solvers}
            poses: dict[str, list[Pose]] = {name: [] for name, _ in solvers}
            for r in range(repeat):
                for i, view in enumerate(data):
                    for name, solver in solvers:  # interleaved: both see the same load
                        seconds, pose = _timed(solver, view, ransac, threshold, confidence)
                        best[name][i] = min(best[name][i], seconds)
                        if r == 0:
                            poses[name].append(pose)
            summary = {name: _summary(best[name], poses[name], data) for name, _ in solvers}
            rows.append({"points": n, "ransac": ransac, **summary})
    return rows


def table(rows: list[dict]) -> str:
    head = (
        f"{'points':>6} {'mode':<7} {'resect ms':>10} {'OpenCV ms':>10} {'ratio':>6} "
        f"{'rot° resect':>12} {'rot° OpenCV':>12} {'X0 m resect':>12} {'X0 m OpenCV':>12}"
    )
    lines = [head]
    for r in rows:
        a, b = r["resect"], r["opencv"]
        lines.append(
            f"{r['points']:>6} {'ransac' if r['ransac'] else 'plain':<7} {a[0] * 1e3:>10.3f} "
            f"{b[0] * 1e3:>10.3f} {a[0] / b[0]:>6.2f} {a[1]:>12.2e} {b[1]:>12.2e} "
            f"{a[2]:>12.2e} {b[2]:>12.2e}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m resection.bench_resect", description=__doc__)
    p.add_argument("--points", type=int, nargs="+", default=[200, 2000])
    p.add_argument("--views", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threshold", type=float, default=2.0, help="inlier threshold, px")
    p.add_argument("--confidence", type=float, default=0.99)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args(argv)
    print(table(run(a.points, a.views, a.seed, a.threshold, a.confidence, a.repeat)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
