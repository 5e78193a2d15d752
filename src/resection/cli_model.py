"""``python -m resection model PATH [--format colmap|bundler|opk] [--threshold T] [--json]``.

Reads a model (:mod:`resection.formats`), resects every image with at least four
correspondences by :func:`resection.resect` with RANSAC (``--threshold`` in the image units
of eq. 1 — pixels for COLMAP and Bundler, the unit of the camera constant for ω-φ-κ lists;
default :data:`resection.n_point.THRESHOLD` × camera constant, 1 mrad of view angle) and
reports, per image, the points, the inliers, σ0, and the differences from the file's pose:
the distance between the projection centres (object units) and the angle of R_fileᵀ R
(degrees).

Exit status: 0 every image with four or more points resected and converged; 1 some image
did not (its line says why); 2 bad input — unreadable or malformed file (``file:line:
message``), unknown format, bad option. Output is written only once everything is read.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import TextIO

import numpy as np

from resection.formats import FORMATS, ImageData, read_model
from resection.n_point import resect

EXIT_OK, EXIT_SOME_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the ``model`` subcommand to the subparsers ``sub`` of the main parser."""
    m = sub.add_parser(
        "model",
        help="resect every image of a COLMAP, Bundler or ω-φ-κ model",
        description="Resect every image of a model (RANSAC) and compare with its poses.",
    )
    m.add_argument("path", metavar="PATH", help="COLMAP text model directory, bundle.out, or "
                   "directory with orientations.txt")  # fmt: skip
    m.add_argument("--format", choices=FORMATS, help="default: from the path")
    m.add_argument("--threshold", type=float, help="RANSAC inlier threshold, image units")
    m.add_argument("--json", action="store_true", help="machine-readable output")


def _angle_degrees(a: np.ndarray, b: np.ndarray) -> float:
    """Angle of the rotation aᵀb, as atan2(sin, cos) (acos of the trace alone loses all digits
    below ~1e-8 rad)."""
    m = a.T @ b
    sin = 0.5 * math.hypot(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])
    return math.degrees(math.atan2(sin, (np.trace(m) - 1.0) / 2.0))


def shown(text: str) -> str:
    """``text`` safe for a terminal: control, format (bidirectional) and separator characters
    other than the space written as Python escapes (``\\x1b``, ``\\u202e``)."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


def _distance(a: np.ndarray, b: np.ndarray) -> float | None:
    """|a − b| without overflow of the squares (``None`` where the difference itself is beyond
    float64, e.g. centres ±1e308 apart)."""
    d = [float(u) - float(v) for u, v in zip(a, b, strict=True)]
    return math.hypot(*d) if all(math.isfinite(v) for v in d) else None


def _one(img: ImageData, threshold: float | None) -> dict:
    row: dict = {"image": shown(img.name), "points": int(img.image_points.shape[0])}
    if row["points"] < 4:
        return {**row, "status": "skipped: fewer than 4 points"}
    try:
        res = resect(
            img.image_points, img.object_points, img.camera_constant, ransac=True,
            threshold=threshold,
        )  # fmt: skip
    except ValueError as exc:
        return {**row, "status": f"failed: {exc}"}
    return {
        **row,
        "status": "converged" if res.converged else "not converged",
        "inliers": int(res.inliers.sum()),
        "sigma0": None if res.sigma0 is None else float(res.sigma0),
        "centre_difference": _distance(res.centre, img.pose.centre),
        "rotation_difference_degrees": _angle_degrees(res.rotation, img.pose.rotation),
        "centre": [float(v) for v in res.centre],
    }


def _g(value: float | None) -> str:
    return "—" if value is None else f"{value:.3g}"


def _table(rows: list[dict], path: str) -> str:
    lines = [f"{path}: {len(rows)} images", ""]
    w = max([len("image")] + [len(r["image"]) for r in rows])
    lines.append(
        f"{'image':<{w}}  {'points':>6}  {'inliers':>7}  {'σ0':>10}  {'ΔX0':>10}  "
        f"{'ΔR (°)':>10}  status"
    )
    for r in rows:
        if "inliers" not in r:
            lines.append(f"{r['image']:<{w}}  {r['points']:>6}  {'':>7}  {'':>10}  {'':>10}  "
                         f"{'':>10}  {r['status']}")  # fmt: skip
            continue
        lines.append(
            f"{r['image']:<{w}}  {r['points']:>6}  {r['inliers']:>7}  {_g(r['sigma0']):>10}  "
            f"{_g(r['centre_difference']):>10}  {r['rotation_difference_degrees']:>10.3g}  "
            f"{r['status']}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``model`` with parsed ``args``; returns the exit status (never raises on bad
    input: the message goes to ``stderr`` as ``error: file:line: message``)."""
    if args.threshold is not None and not (math.isfinite(args.threshold) and args.threshold > 0):
        stderr.write(f"error: --threshold: must be finite and positive, got {args.threshold!r}\n")
        return EXIT_BAD_INPUT
    try:
        images = read_model(args.path, args.format)
    except ValueError as exc:
        stderr.write(f"error: {exc}\n")
        return EXIT_BAD_INPUT
    if not images:  # (a wrong folder or an empty reconstruction: nothing to resect)
        stderr.write(f"error: {shown(args.path)}: the model has no oriented images\n")
        return EXIT_BAD_INPUT
    with np.errstate(all="ignore"):  # (every number written is checked below; no warnings)
        rows = [_one(img, args.threshold) for img in images]
    path = shown(args.path)
    if args.json:  # (strict JSON: a non-finite number would be a ValueError here, not Infinity)
        stdout.write(json.dumps({"path": path, "images": rows}, indent=2, allow_nan=False) + "\n")
    else:
        stdout.write(_table(rows, path) + "\n")
    bad = [r for r in rows if r["status"] != "converged" and not r["status"].startswith("skip")]
    for r in bad:
        stderr.write(f"{path}: image {r['image']!r}: {shown(r['status'])}\n")
    return EXIT_SOME_FAILED if bad else EXIT_OK
