"""Readers of reconstruction and orientation files (numpy only): COLMAP text models, Bundler
v0.3 files and photogrammetric ω-φ-κ orientation lists.

Each reader returns one :class:`ImageData` per oriented image: its correspondences in eq. 1's
frame (reduced image coordinates after undistortion, with the camera constant they belong
to) and the file's own pose of the image as a :class:`resection.Pose`, ready for
:func:`resection.resect`. A malformed file raises :class:`FormatError` (a ``ValueError``)
whose message is ``file:line: what is wrong``; nothing is returned in part.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from resection.camera import Camera
from resection.formats._text import FormatError
from resection.pose import Pose

Array = NDArray[np.float64]

FORMATS = ("colmap", "bundler", "opk")


@dataclass(frozen=True, eq=False)
class ImageData:
    """One image of a model: ``name``; ``camera`` (its intrinsics and axis convention);
    ``measurements`` (n, 2) as written in the file (its own frame, distorted);
    ``image_points`` (n, 2) eq. 1's reduced image coordinates (undistorted, y up, principal
    point at the origin); ``camera_constant`` z of eq. 1 for them; ``object_points`` (n, 3);
    ``point_ids`` (n,) the file's ids of the object points; ``pose`` the file's orientation."""

    name: str
    camera: Camera
    measurements: Array
    image_points: Array
    camera_constant: float
    object_points: Array
    point_ids: NDArray[np.int64]
    pose: Pose


def image_data(
    name: str,
    camera: Camera,
    measurements: list[tuple[float, float]],
    objects: list[tuple[float, float, float]],
    ids: list[int],
    pose: Pose,
    where: str,
) -> ImageData:
    """An :class:`ImageData`, undistorting the measurements (``where`` names the line that
    holds them, for the error when a point lies outside the lens model's field)."""
    m = np.array(measurements, dtype=float).reshape(-1, 2)
    try:
        image = camera.image_coordinates(m)
    except ValueError as exc:
        raise FormatError(f"{where}: image {name!r}: {exc}") from None
    return ImageData(
        name,
        camera,
        m,
        image,
        camera.camera_constant,
        np.array(objects, dtype=float).reshape(-1, 3),
        np.array(ids, dtype=np.int64),
        pose,
    )


def detect(path: str | Path) -> str:
    """The format of ``path``: a directory with ``images.txt`` is COLMAP, one with
    ``orientations.txt`` an ω-φ-κ list, a file ending in ``.out`` Bundler."""
    p = Path(path)
    if p.is_dir():
        if (p / "images.txt").exists():
            return "colmap"
        if (p / "orientations.txt").exists():
            return "opk"
    elif p.suffix == ".out":
        return "bundler"
    elif p.name in ("cameras.txt", "images.txt", "points3D.txt"):
        return "colmap"
    elif p.name == "orientations.txt":
        return "opk"
    raise FormatError(f"{path}: cannot tell the format: give --format colmap|bundler|opk")


def read_model(path: str | Path, format: str | None = None) -> list[ImageData]:
    """Every oriented image of the model at ``path`` (``format`` one of :data:`FORMATS`, or
    ``None`` to :func:`detect` it)."""
    from resection.formats import bundler, colmap, opk

    fmt = detect(path) if format is None else format
    readers = {"colmap": colmap.read, "bundler": bundler.read, "opk": opk.read}
    if fmt not in readers:
        raise ValueError(f"format: one of {', '.join(FORMATS)}, not {fmt!r}")
    return readers[fmt](Path(path))


__all__ = ["FORMATS", "FormatError", "ImageData", "detect", "read_model"]
