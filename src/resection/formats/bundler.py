"""Bundler v0.3 files (``bundle.out``).

Layout: a ``# Bundle file v0.3`` line, then ``<num_cameras> <num_points>``; per camera five
lines — ``f k1 k2``, the three rows of R, ``t`` — and per point three lines — ``X Y Z``,
``R G B``, and the view list ``<n> (<camera> <key> <x> <y>) × n``. A camera with f = 0 was not
reconstructed and is skipped. Image names come from ``list.txt`` beside the file (first field
of line i for camera i) when it exists, else ``camera <i>``.

Conventions (Bundler's): x_b = R X + t is the point in the camera frame, which looks down
**−z** with x right and y **up** — eq. 1's own image frame. Hence eq. 1's rotation is
R_eq = Rᵀ and the centre X0 = −Rᵀ t. View-list image coordinates are in pixels with the
origin at the image centre, x right, y up: eq. 1's image coordinates with principal point
(0, 0) and camera constant f, distorted radially as p' = f (1 + k1 |p|² + k2 |p|⁴) p with p
the normalised ideal point — :class:`resection.Camera` (f, f, 0, 0, k1, k2,
``y_axis="up"``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from resection.camera import Camera
from resection.formats import ImageData, image_data
from resection.formats._text import FormatError, count, integer, number, read_lines
from resection.pose import Pose
from resection.rotations import ORTHONORMALITY_TOLERANCE

#: max |RᵀR − I| admitted for rotations printed to ~10 digits (they are re-orthonormalised).
TEXT_ROTATION_TOLERANCE = 1e-6


class _Lines:
    """The data lines of the file in order, each with its ``file:line``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.items = [
            (f"{path}:{i}", line.split())
            for i, line in enumerate(read_lines(path), start=1)
            if line.strip() and not line.lstrip().startswith("#")
        ]
        self.k = 0

    def next(self, what: str) -> tuple[str, list[str]]:
        if self.k >= len(self.items):
            last = self.items[-1][0] if self.items else f"{self.path}:1"
            raise FormatError(f"{last}: end of file where {what} was expected")
        self.k += 1
        return self.items[self.k - 1]

    def numbers(self, n: int, what: str) -> tuple[str, list[float]]:
        where, f = self.next(what)
        count(f, n, where, what)
        return where, [number(v, where, what) for v in f]


def _rotation(rows: list[list[float]], where: str, tol: float) -> np.ndarray:
    """The orthonormal matrix nearest the printed one (polar factor), within ``tol``."""
    r = np.array(rows)
    err = float(np.abs(r.T @ r - np.eye(3)).max())
    if not err <= tol or np.linalg.det(r) <= 0:
        raise FormatError(
            f"{where}: R is not a rotation (max |RᵀR − I| = {err:.2g}, det {np.linalg.det(r):.3g})"
        )
    u, _, vt = np.linalg.svd(r)
    return u @ vt


def _names(path: Path, n: int) -> list[str]:
    listing = path.parent / "list.txt"
    names = [f"camera {i}" for i in range(n)]
    if listing.exists():
        for i, line in enumerate(read_lines(listing)[:n]):
            if line.split():
                names[i] = line.split()[0]
    return names


def read(path: Path, *, rotation_tolerance: float = TEXT_ROTATION_TOLERANCE) -> list[ImageData]:
    """Every reconstructed camera of ``bundle.out`` at ``path``; ``rotation_tolerance``
    bounds max |RᵀR − I| of the printed rotations (then made exactly orthonormal)."""
    src = _Lines(path)
    where, f = src.next("<num_cameras> <num_points>")
    count(f, 2, where, "num_cameras num_points")
    n_cam, n_pts = (
        integer(v, where, w) for v, w in zip(f, ("num_cameras", "num_points"), strict=True)
    )
    if n_cam < 0 or n_pts < 0:
        raise FormatError(f"{where}: negative counts")
    cameras: list[tuple[Camera, Pose] | None] = []
    for _ in range(n_cam):
        where, (fl, k1, k2) = src.numbers(3, "f k1 k2")
        rows = [src.numbers(3, "a row of R") for _ in range(3)]
        _, t = src.numbers(3, "t")
        if fl == 0:
            cameras.append(None)
            continue
        if fl < 0:
            raise FormatError(f"{where}: focal length must be positive, got {fl:g}")
        r_b = _rotation(
            [row for _, row in rows], rows[0][0], max(rotation_tolerance, ORTHONORMALITY_TOLERANCE)
        )
        pose = Pose(r_b.T, -r_b.T @ np.array(t))
        cameras.append((Camera(fl, fl, 0.0, 0.0, k1, k2, y_axis="up"), pose))
    meas: list[list] = [[] for _ in range(n_cam)]
    lines: list[str] = ["" for _ in range(n_cam)]
    for pid in range(n_pts):
        _, xyz = src.numbers(3, "X Y Z")
        src.numbers(3, "R G B")
        where, v = src.next("the view list")
        n = integer(v[0], where, "number of views")
        count(v, 1 + 4 * n, where, f"<n> then {n} × (camera key x y)")
        for k in range(n):
            c = integer(v[1 + 4 * k], where, "camera")
            if not 0 <= c < n_cam:
                raise FormatError(f"{where}: camera index {c} outside 0..{n_cam - 1}")
            x = number(v[3 + 4 * k], where, "x")
            y = number(v[4 + 4 * k], where, "y")
            meas[c].append(((x, y), tuple(xyz), pid))
            lines[c] = lines[c] or where
    if src.k < len(src.items):
        raise FormatError(f"{src.items[src.k][0]}: data after the last of {n_pts} points")
    names = _names(path, n_cam)
    out = []
    for i, cam in enumerate(cameras):
        if cam is None:
            continue
        m = meas[i]
        out.append(
            image_data(
                names[i], cam[0], [a for a, _, _ in m], [b for _, b, _ in m],
                [c for _, _, c in m], cam[1], lines[i] or f"{path}",
            )
        )  # fmt: skip
    return out
