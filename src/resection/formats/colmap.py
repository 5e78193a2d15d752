"""COLMAP text models: ``cameras.txt``, ``images.txt``, ``points3D.txt`` in one directory.

Conventions (COLMAP's own): pixel coordinates with the origin at the top-left corner of the
image, u right, v **down** (the centre of the first pixel is (0.5, 0.5)); the camera frame
looks along +z; ``images.txt`` gives, per image, QW QX QY QZ TX TY TZ with
x_cam = R(q) X + t (world to camera) — the PoseLib convention, read by
:meth:`resection.Pose.from_poselib` (whose ``tol`` admits the printed quaternions' |q| − 1).

Camera models read (PARAMS in COLMAP's order; distortion in normalised coordinates, the same
formula as OpenCV's):

==============  =============================  =================================
model           PARAMS                         :class:`resection.Camera`
==============  =============================  =================================
SIMPLE_PINHOLE  f, cx, cy                      fx = fy = f
PINHOLE         fx, fy, cx, cy
SIMPLE_RADIAL   f, cx, cy, k                   k1 = k
RADIAL          f, cx, cy, k1, k2
OPENCV          fx, fy, cx, cy, k1, k2, p1, p2
==============  =============================  =================================

``images.txt`` holds two lines per image — ``IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`` and
``X Y POINT3D_ID`` triples (POINT3D_ID −1: not triangulated; the line may be empty) —
``points3D.txt`` one line per point, ``POINT3D_ID X Y Z R G B ERROR`` and its track.
"""

from __future__ import annotations

from pathlib import Path

from resection.camera import Camera
from resection.formats import ImageData, image_data
from resection.formats._text import FormatError, count, data_lines, integer, number, read_lines
from resection.pose import TEXT_QUATERNION_TOLERANCE, Pose

#: PARAMS names per model, in COLMAP's order.
MODELS = {
    "SIMPLE_PINHOLE": ("f", "cx", "cy"),
    "PINHOLE": ("fx", "fy", "cx", "cy"),
    "SIMPLE_RADIAL": ("f", "cx", "cy", "k"),
    "RADIAL": ("f", "cx", "cy", "k1", "k2"),
    "OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"),
}


def _camera(model: str, values: list[float], where: str) -> Camera:
    p = dict(zip(MODELS[model], values, strict=True))
    f = p.get("f")
    kwargs = {
        "fx": p.get("fx", f),
        "fy": p.get("fy", f),
        "cx": p["cx"],
        "cy": p["cy"],
        "k1": p.get("k1", p.get("k", 0.0)),
        "k2": p.get("k2", 0.0),
        "p1": p.get("p1", 0.0),
        "p2": p.get("p2", 0.0),
    }
    try:
        return Camera(**kwargs, y_axis="down")
    except ValueError as exc:
        raise FormatError(f"{where}: {exc}") from None


def read_cameras(path: Path) -> dict[int, Camera]:
    """CAMERA_ID → :class:`resection.Camera` of ``cameras.txt``."""
    cameras: dict[int, Camera] = {}
    for where, f in data_lines(path, read_lines(path)):
        count(f, 4, where, "CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]", at_least=True)
        cid = integer(f[0], where, "CAMERA_ID")
        model = f[1].upper()
        if model not in MODELS:
            raise FormatError(
                f"{where}: camera model {f[1]!r} not supported (one of {', '.join(MODELS)})"
            )
        names = MODELS[model]
        count(f, 4 + len(names), where, f"CAMERA_ID {model} WIDTH HEIGHT {' '.join(names)}")
        if cid in cameras:
            raise FormatError(f"{where}: CAMERA_ID {cid} given twice")
        values = [number(v, where, name) for v, name in zip(f[4:], names, strict=True)]
        cameras[cid] = _camera(model, values, where)
    return cameras


def read_points(path: Path) -> dict[int, tuple[float, float, float]]:
    """POINT3D_ID → (X, Y, Z) of ``points3D.txt``."""
    points: dict[int, tuple[float, float, float]] = {}
    for where, f in data_lines(path, read_lines(path)):
        count(f, 8, where, "POINT3D_ID X Y Z R G B ERROR TRACK[]", at_least=True)
        pid = integer(f[0], where, "POINT3D_ID")
        if pid in points:
            raise FormatError(f"{where}: POINT3D_ID {pid} given twice")
        x, y, z = (number(v, where, name) for v, name in zip(f[1:4], "XYZ", strict=True))
        points[pid] = (x, y, z)
    return points


def read(path: Path, *, quaternion_tolerance: float = TEXT_QUATERNION_TOLERANCE) -> list[ImageData]:
    """Every image of the COLMAP text model in directory ``path`` (or the directory of one of
    its three files); ``quaternion_tolerance`` bounds | |q| − 1 | (then normalised)."""
    folder = path if path.is_dir() else path.parent
    cameras = read_cameras(folder / "cameras.txt")
    points = read_points(folder / "points3D.txt")
    images_txt = folder / "images.txt"
    lines = read_lines(images_txt)
    out: list[ImageData] = []
    names: set[str] = set()
    lineno = 0
    while lineno < len(lines):
        header = lines[lineno].strip()
        lineno += 1
        if not header or header.startswith("#"):
            continue
        where = f"{images_txt}:{lineno}"
        f = header.split()
        layout = "IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME"
        count(f, 10, where, layout, at_least=True)
        integer(f[0], where, "IMAGE_ID")
        q = [number(v, where, n) for v, n in zip(f[1:5], ("QW", "QX", "QY", "QZ"), strict=True)]
        t = [number(v, where, n) for v, n in zip(f[5:8], ("TX", "TY", "TZ"), strict=True)]
        cid = integer(f[8], where, "CAMERA_ID")
        name = " ".join(f[9:])
        if cid not in cameras:
            raise FormatError(f"{where}: CAMERA_ID {cid} is not in {folder / 'cameras.txt'}")
        if name in names:
            raise FormatError(f"{where}: image {name!r} given twice")
        names.add(name)
        try:
            pose = Pose.from_poselib(q, t, tol=quaternion_tolerance)
        except ValueError as exc:
            raise FormatError(f"{where}: QW QX QY QZ: {exc}") from None
        if lineno >= len(lines):
            raise FormatError(f"{where}: end of file: the line of 2-D points is missing")
        pts = lines[lineno].split()
        lineno += 1
        where = f"{images_txt}:{lineno}"
        if len(pts) % 3:
            raise FormatError(f"{where}: expected X Y POINT3D_ID triples, got {len(pts)} fields")
        meas, objs, ids = [], [], []
        for k in range(0, len(pts), 3):
            x = number(pts[k], where, "X")
            y = number(pts[k + 1], where, "Y")
            pid = integer(pts[k + 2], where, "POINT3D_ID")
            if pid == -1:
                continue
            if pid not in points:
                raise FormatError(f"{where}: POINT3D_ID {pid} is not in points3D.txt")
            meas.append((x, y))
            objs.append(points[pid])
            ids.append(pid)
        out.append(image_data(name, cameras[cid], meas, objs, ids, pose, where))
    return out
