"""A seeded synthetic scene with known poses, written as COLMAP, Bundler and ω-φ-κ files.

Independent of the readers under test: projections by ``cv2.projectPoints`` (COLMAP, OpenCV
distortion) or by the formats' own published formulas typed here (Bundler, eq. 1); rotations
from ``cv2.Rodrigues``; the true pose of each view in eq. 1's terms by the textbook relations
R = R_cᵀ F, X0 = −R_cᵀ t (F = diag(1, −1, −1)).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

F = np.diag([1.0, -1.0, -1.0])
WIDTH, HEIGHT = 1600, 1200
#: COLMAP OPENCV parameters fx, fy, cx, cy, k1, k2, p1, p2 of the scene's camera.
OPENCV = (1400.0, 1390.0, 803.5, 597.25, -0.12, 0.03, 4e-4, -2e-4)
#: Bundler f, k1, k2 (pixels, normalised radial coefficients).
BUNDLER = (1400.0, -0.08, 0.01)


@dataclass
class Scene:
    objects: np.ndarray  # (m, 3)
    rvecs: list[np.ndarray]  # OpenCV camera rotation vectors (object → camera, +z forward)
    tvecs: list[np.ndarray]

    def truth(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 1's (R, X0) of view i."""
        rc = cv2.Rodrigues(self.rvecs[i])[0]
        return rc.T @ F, -rc.T @ self.tvecs[i]


def scene(seed: int = 7, views: int = 4, points: int = 120, offset=(0.0, 0.0, 0.0)) -> Scene:
    """Object points in a 10 × 10 × 4 box (moved by ``offset``) seen from ``views`` cameras
    on a 25 m sphere, each looking at the box centre with a random roll."""
    rng = np.random.default_rng(seed)
    off = np.asarray(offset, dtype=float)
    objects = rng.uniform([-5, -5, -2], [5, 5, 2], (points, 3)) + off
    rvecs, tvecs = [], []
    for _ in range(views):
        d = rng.normal(size=3)
        d[2] = abs(d[2]) + 0.5
        c = 25.0 * d / np.linalg.norm(d) + off
        zc = (off - c) / np.linalg.norm(off - c)
        up = np.cross(zc, rng.normal(size=3))
        xc = up / np.linalg.norm(up)
        rc = np.stack([xc, np.cross(zc, xc), zc])  # rows: camera axes in object space
        rvecs.append(cv2.Rodrigues(rc)[0].ravel())
        tvecs.append(-rc @ c)
    return Scene(objects, rvecs, tvecs)


def _quaternion(rvec: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(rvec)
    axis = rvec / angle
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def _inside(uv: np.ndarray, depth: np.ndarray) -> np.ndarray:
    return (depth > 0) & (uv[:, 0] > 0) & (uv[:, 0] < WIDTH) & (uv[:, 1] > 0) & (uv[:, 1] < HEIGHT)


def write_colmap(folder: Path, sc: Scene, quaternion_digits: int | None = None) -> None:
    """cameras.txt (one OPENCV camera), images.txt, points3D.txt in ``folder``; quaternions
    rounded to ``quaternion_digits`` decimals when given (COLMAP prints rounded values)."""
    folder.mkdir(parents=True, exist_ok=True)
    fx, fy, cx, cy, k1, k2, p1, p2 = OPENCV
    k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])
    dist = np.array([k1, k2, p1, p2])
    (folder / "cameras.txt").write_text(
        "# Camera list with one line of data per camera:\n"
        f"1 OPENCV {WIDTH} {HEIGHT} " + " ".join(repr(v) for v in OPENCV) + "\n"
    )
    lines = ["# Image list with two lines of data per image:"]
    for i, (rv, tv) in enumerate(zip(sc.rvecs, sc.tvecs, strict=True)):
        q = _quaternion(rv)
        if quaternion_digits is not None:
            q = np.round(q, quaternion_digits)
        uv = cv2.projectPoints(sc.objects, rv, tv, k, dist)[0].reshape(-1, 2)
        depth = (sc.objects @ cv2.Rodrigues(rv)[0].T + tv)[:, 2]
        keep = _inside(uv, depth)
        lines.append(f"{i + 1} " + " ".join(repr(float(v)) for v in (*q, *tv)) + f" 1 view_{i}.jpg")
        pts = [f"{u!r} {v!r} {pid + 1}" for pid, (u, v) in enumerate(uv.tolist()) if keep[pid]]
        pts.append("10.5 20.5 -1")  # a keypoint without a 3-D point
        lines.append(" ".join(pts))
    (folder / "images.txt").write_text("\n".join(lines) + "\n")
    pts3 = [
        f"{pid + 1} {x!r} {y!r} {z!r} 128 128 128 0.5 1 0"
        for pid, (x, y, z) in enumerate(sc.objects.tolist())
    ]
    (folder / "points3D.txt").write_text("# 3D point list\n" + "\n".join(pts3) + "\n")


def write_bundler(path: Path, sc: Scene) -> None:
    """bundle.out (v0.3) with one unreconstructed camera (f = 0) after the real ones."""
    f, k1, k2 = BUNDLER
    n = len(sc.rvecs)
    out = ["# Bundle file v0.3", f"{n + 1} {sc.objects.shape[0]}"]
    views: list[list[str]] = [[] for _ in range(sc.objects.shape[0])]
    for i, (rv, tv) in enumerate(zip(sc.rvecs, sc.tvecs, strict=True)):
        rb = F @ cv2.Rodrigues(rv)[0]  # Bundler's camera frame: x right, y up, looking −z
        tb = F @ tv
        out.append(f"{f!r} {k1!r} {k2!r}")
        out += [" ".join(repr(float(v)) for v in row) for row in rb]
        out.append(" ".join(repr(float(v)) for v in tb))
        p3 = sc.objects @ rb.T + tb
        p = -p3[:, :2] / p3[:, 2:3]  # Bundler: p = −P / P.z, p' = f r(p) p
        r2 = np.sum(p**2, axis=1)
        xy = f * (1 + k1 * r2 + k2 * r2**2)[:, None] * p
        uv = np.stack([xy[:, 0] + WIDTH / 2, HEIGHT / 2 - xy[:, 1]], axis=1)
        keep = _inside(uv, -p3[:, 2])
        for pid in np.flatnonzero(keep):
            views[pid].append(f"{i} {pid} {float(xy[pid, 0])!r} {float(xy[pid, 1])!r}")
    out += ["0 0 0", "1 0 0", "0 1 0", "0 0 1", "0 0 0"]  # camera n: not reconstructed
    for pid, (x, y, z) in enumerate(sc.objects.tolist()):
        out += [f"{x!r} {y!r} {z!r}", "255 255 255", " ".join([str(len(views[pid])), *views[pid]])]
    path.write_text("\n".join(out) + "\n")
    (path.parent / "list.txt").write_text(
        "".join(f"view_{i}.jpg 0 {f}\n" for i in range(n)) + "missing.jpg\n"
    )


def opk_angles(rotation: np.ndarray) -> np.ndarray:
    """(ω, φ, κ) of R = R_X(ω) R_Y(φ) R_Z(κ), by the textbook element formulas."""
    return np.array(
        [
            np.arctan2(-rotation[1, 2], rotation[2, 2]),
            np.arcsin(rotation[0, 2]),
            np.arctan2(-rotation[0, 1], rotation[0, 0]),
        ]
    )


def write_opk(folder: Path, sc: Scene, z: float = 100.0, pp=(0.02, -0.01)) -> None:
    """orientations.txt (angles in gon), image_points.txt, object_points.txt: eq. 1 exactly,
    image coordinates in the unit of ``z`` (say mm), y up."""
    folder.mkdir(parents=True, exist_ok=True)
    orient = [f"# camera_constant: {z!r}", f"# principal_point: {pp[0]!r} {pp[1]!r}",
              "# angles: gon", "# id X0 Y0 Z0 omega phi kappa"]  # fmt: skip
    meas = []
    for i in range(len(sc.rvecs)):
        r, x0 = sc.truth(i)
        gon = opk_angles(r) * 200.0 / np.pi
        orient.append(f"img{i} " + " ".join(repr(float(v)) for v in (*x0, *gon)))
        u = (sc.objects - x0) @ r  # Rᵀ (X − X0)
        x = -z * u[:, 0] / u[:, 2] + pp[0]
        y = -z * u[:, 1] / u[:, 2] + pp[1]
        for pid in np.flatnonzero((u[:, 2] < 0) & (np.abs(x) < 60) & (np.abs(y) < 45)):
            meas.append(f"img{i} p{pid} {float(x[pid])!r} {float(y[pid])!r}")
    (folder / "orientations.txt").write_text("\n".join(orient) + "\n")
    (folder / "image_points.txt").write_text("\n".join(meas) + "\n")
    (folder / "object_points.txt").write_text(
        "".join(
            f"p{pid} {x!r} {y!r} {zz!r}\n" for pid, (x, y, zz) in enumerate(sc.objects.tolist())
        )
    )
