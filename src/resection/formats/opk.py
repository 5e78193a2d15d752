"""Photogrammetric ω-φ-κ orientation lists: a directory of three whitespace-separated files.

``orientations.txt`` — one exterior orientation per line, ``id X0 Y0 Z0 ω φ κ``: the image's
name, its projection centre (object units) and the angles of R = R_X(ω) R_Y(φ) R_Z(κ), the
rotation from image to object space of eq. 1 (:func:`resection.opk_to_matrix`; some
software lists the transpose, object → image: its ω, φ, κ are not these). Directive lines::

    # camera_constant: 153.012      (required; the unit of the image coordinates)
    # principal_point: 0.004 -0.011 (default 0 0)
    # angles: gon                   (degrees (default), gon (400 per turn) or radians)

``image_points.txt`` — ``image_id point_id x y``: measured photogrammetric image coordinates
(x right, y **up**, the unit of the camera constant). ``object_points.txt`` —
``point_id X Y Z``. ``#`` starts a comment line; ids are names (any text without spaces).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from resection.camera import Camera
from resection.formats import ImageData, image_data
from resection.formats._text import FormatError, count, data_lines, number, read_lines
from resection.pose import Pose
from resection.rotations import opk_to_matrix

#: Radians per unit of each accepted angle unit.
ANGLE_UNITS = {"degrees": np.pi / 180.0, "gon": np.pi / 200.0, "radians": 1.0}
_DIRECTIVE = re.compile(r"^\s*#\s*(camera[_ ]constant|principal[_ ]point|angles)\s*[:=](.*)$", re.I)


def _directives(path: Path, lines: list[str]) -> tuple[Camera, float]:
    found: dict[str, tuple[str, list[str]]] = {}
    for lineno, line in enumerate(lines, start=1):
        m = _DIRECTIVE.match(line)
        if m:
            key = m.group(1).lower().replace(" ", "_")
            where = f"{path}:{lineno}"
            if key in found:
                raise FormatError(f"{where}: {key} given twice")
            found[key] = (where, m.group(2).split("#", 1)[0].split())  # (a trailing comment)
    if "camera_constant" not in found:
        raise FormatError(f"{path}:1: no '# camera_constant: Z' line")
    where, v = found["camera_constant"]
    count(v, 1, where, "camera_constant Z")
    z = number(v[0], where, "camera_constant")
    x0 = y0 = 0.0
    if "principal_point" in found:
        where, v = found["principal_point"]
        count(v, 2, where, "principal_point X0 Y0")
        x0, y0 = (number(t, where, "principal_point") for t in v)
    unit = 1.0 * ANGLE_UNITS["degrees"]
    if "angles" in found:
        where, v = found["angles"]
        if len(v) != 1 or v[0].lower() not in ANGLE_UNITS:
            raise FormatError(f"{where}: angles must be one of {', '.join(ANGLE_UNITS)}")
        unit = ANGLE_UNITS[v[0].lower()]
    try:
        camera = Camera.photogrammetric(z, (x0, y0))
    except ValueError as exc:
        raise FormatError(f"{found['camera_constant'][0]}: {exc}") from None
    return camera, unit


def read(path: Path) -> list[ImageData]:
    """Every image of ``orientations.txt`` in directory ``path`` with its measured points."""
    folder = path if path.is_dir() else path.parent
    orient = folder / "orientations.txt"
    lines = read_lines(orient)
    camera, unit = _directives(orient, lines)
    objects: dict[str, tuple[float, float, float]] = {}
    obj_file = folder / "object_points.txt"
    for where, f in data_lines(obj_file, read_lines(obj_file)):
        count(f, 4, where, "point_id X Y Z")
        if f[0] in objects:
            raise FormatError(f"{where}: point {f[0]!r} given twice")
        objects[f[0]] = tuple(number(v, where, w) for v, w in zip(f[1:], "XYZ", strict=True))
    poses: dict[str, tuple[Pose, str]] = {}
    for where, f in data_lines(orient, lines):
        count(f, 7, where, "id X0 Y0 Z0 ω φ κ")
        if f[0] in poses:
            raise FormatError(f"{where}: image {f[0]!r} given twice")
        names = ("X0", "Y0", "Z0", "ω", "φ", "κ")
        v = [number(t, where, w) for t, w in zip(f[1:], names, strict=True)]
        poses[f[0]] = (Pose(opk_to_matrix(np.array(v[3:]) * unit), np.array(v[:3])), where)
    measured: dict[str, list] = {name: [] for name in poses}
    img_file = folder / "image_points.txt"
    for where, f in data_lines(img_file, read_lines(img_file)):
        count(f, 4, where, "image_id point_id x y")
        if f[0] not in poses:
            raise FormatError(f"{where}: image {f[0]!r} is not in {orient}")
        if f[1] not in objects:
            raise FormatError(f"{where}: point {f[1]!r} is not in {obj_file}")
        xy = (number(f[2], where, "x"), number(f[3], where, "y"))
        if any(p == f[1] for _, _, p in measured[f[0]]):
            raise FormatError(f"{where}: point {f[1]!r} measured twice in image {f[0]!r}")
        measured[f[0]].append((xy, objects[f[1]], f[1]))
    ids = {pid: k for k, pid in enumerate(objects)}
    return [
        image_data(
            name, camera, [a for a, _, _ in m], [b for _, b, _ in m],
            [ids[c] for _, _, c in m], poses[name][0], poses[name][1],
        )
        for name, m in measured.items()
    ]  # fmt: skip
