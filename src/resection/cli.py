"""Command line: ``python -m resection solve FILE [--camera-constant Z]
[--principal-point X0 Y0] [--json]``.

Point file
----------
One point per line, ``id x y X Y Z`` — the point's name, its image coordinates (x, y) and its
object coordinates (X, Y, Z) — separated by whitespace and/or commas. ``#`` starts a comment
(whole line or after the data); blank lines are ignored. Two directives may appear as comment
lines::

    # camera_constant: 152.4
    # principal_point: 0.012 -0.008

(``=`` may replace ``:``; names are case-insensitive). ``--camera-constant`` and
``--principal-point`` override them. The principal point defaults to (0, 0); a camera
constant is required. Units: image coordinates, principal point and camera constant in one
unit (e.g. mm), object coordinates in another (e.g. m). Convention of eq. 1:
X = X0 + λ R (x − x0, y − y0, −z), R image → object.

Three points give every P3P solution (Závoti's method, :func:`resection.p3p`); four or more
give the n-point least-squares solution (:func:`resection.resect`) with residuals.

Output
------
A table by default; with ``--json`` one JSON object (see :func:`solution_json` and the
README): ``{"file", "method": "p3p" | "resect", "points", "ids", "camera_constant",
"principal_point", "solutions": [...]}``. Each solution has ``centre`` [X0, Y0, Z0],
``opk_degrees`` [ω, φ, κ], ``cayley`` [a, b, c] or ``null`` (undefined within 1e-6 rad of a
half turn), ``rotation`` (3×3, rows), ``scales`` (λ per point, file order; ``null`` beyond
the float range) and ``condition``
(``Pose.condition``: first-order error amplification, ``null`` if not available or
infinite, i.e. on the danger cylinder). ``resect``
solutions also have ``residuals`` [{"id", "vx", "vy"}] (observed − computed image
coordinates), ``sigma0`` (``null`` at redundancy 0), ``iterations`` and ``converged``.

Exit status
-----------
0 solved; 1 no valid solution (three points: no pose puts every point in front of the
camera; four or more: the refinement did not converge — the last iterate is still printed);
2 bad input: usage error, unreadable or malformed file (the message names the file and line),
no camera constant, or degenerate geometry refused by the solver (its ``ValueError``).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from resection import cli_model, rotations
from resection.pose import Pose
from resection.resect import resect
from resection.solver import p3p

EXIT_OK = 0
EXIT_NO_SOLUTION = 1
EXIT_BAD_INPUT = 2

FIELDS = ("id", "x", "y", "X", "Y", "Z")
_DIRECTIVE = re.compile(r"^\s*#\s*(camera[_ ]constant|principal[_ ]point)\s*[:=](.*)$", re.I)
_SPLIT = re.compile(r"[\s,]+")


class InputError(Exception):
    """Bad input; the message is printed as is (exit status 2)."""


@dataclass(frozen=True)
class PointFile:
    """The parsed content of a point file."""

    ids: list[str]
    image: np.ndarray  # (n, 2)
    objects: np.ndarray  # (n, 3)
    camera_constant: float | None
    principal_point: tuple[float, float] | None


def _number(text: str, where: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{where}: {what} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise InputError(f"{where}: {what} is not finite: {text!r}")
    return value


def _directive(key: str, value: str, where: str, found: dict[str, tuple[float, ...]]) -> None:
    key = key.lower().replace(" ", "_")
    fields = [f for f in _SPLIT.split(value.strip()) if f]
    want = 1 if key == "camera_constant" else 2
    if len(fields) != want:
        raise InputError(f"{where}: {key} needs {want} number(s), got {len(fields)}")
    if key in found:
        raise InputError(f"{where}: {key} given twice")
    numbers = tuple(_number(f, where, key) for f in fields)
    if key == "camera_constant" and not numbers[0] > 0:
        raise InputError(f"{where}: camera_constant must be positive, got {fields[0]}")
    found[key] = numbers


def parse(text: str, name: str) -> PointFile:
    """Parse a point file's ``text`` (``name`` for messages). Raises :class:`InputError`
    naming the file and line for malformed input."""
    ids: list[str] = []
    first_line: dict[str, int] = {}
    image: list[tuple[float, float]] = []
    objects: list[tuple[float, float, float]] = []
    found: dict[str, tuple[float, ...]] = {}
    lineno = 0
    for lineno, line in enumerate(text.splitlines(), start=1):
        where = f"{name}:{lineno}"
        m = _DIRECTIVE.match(line)
        if m:
            _directive(m.group(1), m.group(2), where, found)
            continue
        data = line.split("#", 1)[0].strip().strip(",")
        if not data:
            continue
        fields = _SPLIT.split(data)
        if len(fields) != len(FIELDS):
            raise InputError(
                f"{where}: expected {len(FIELDS)} fields ({' '.join(FIELDS)}), got {len(fields)}"
            )
        pid = fields[0]
        if pid in first_line:
            raise InputError(
                f"{where}: duplicate point id {pid!r} (first on line {first_line[pid]})"
            )
        values = [_number(f, where, w) for f, w in zip(fields[1:], FIELDS[1:], strict=True)]
        first_line[pid] = lineno
        ids.append(pid)
        image.append((values[0], values[1]))
        objects.append((values[2], values[3], values[4]))
    if len(ids) < 3:
        raise InputError(
            f"{name}:{lineno}: end of file after {len(ids)} point(s); at least 3 are needed"
        )
    cc = found.get("camera_constant")
    pp = found.get("principal_point")
    return PointFile(
        ids,
        np.array(image, dtype=float),
        np.array(objects, dtype=float),
        None if cc is None else cc[0],
        None if pp is None else (pp[0], pp[1]),
    )


# ----------------------------------------------------------------------------- output


def _cayley(pose: Pose) -> list[float] | None:
    abc = pose.cayley
    return None if abc is None else [float(v) for v in abc]


def _opk_degrees(rotation: np.ndarray) -> list[float]:
    return [float(v) for v in np.degrees(rotations.matrix_to_opk(rotation, tol=1e-6))]


def solution_json(pose: Pose) -> dict:
    """The JSON object of one solution (the keys listed in the module docstring)."""
    out = {
        "centre": [float(v) for v in pose.centre],
        "opk_degrees": _opk_degrees(pose.rotation),
        "cayley": _cayley(pose),
        "rotation": [[float(v) for v in row] for row in pose.rotation],
        # (a scale factor beyond the float range, e.g. 1e300 m seen with z = 1e-10, is null)
        "scales": None if pose.scales is None else [_json_number(v) for v in pose.scales],
        "condition": _condition(pose),
    }
    return out


def _json_number(value: float | None) -> float | None:
    """A JSON number, or null for None and non-finite values (JSON has no inf)."""
    return float(value) if value is not None and math.isfinite(value) else None


def _condition(pose: Pose) -> float | None:
    return _json_number(pose.condition)


def _resection_json(res, ids: list[str]) -> dict:
    out = solution_json(res)
    out["residuals"] = [
        {"id": pid, "vx": float(v[0]), "vy": float(v[1])}
        for pid, v in zip(ids, res.residuals, strict=True)
    ]
    out["sigma0"] = None if res.sigma0 is None else float(res.sigma0)
    out["iterations"] = int(res.iterations)
    out["converged"] = bool(res.converged)
    return out


def _fmt(v: float) -> str:
    return f"{v:.10g}"


def _pose_lines(pose: Pose, ids: list[str], lam_label: str) -> list[str]:
    opk = _opk_degrees(pose.rotation)
    abc = _cayley(pose)
    lines = [
        "  projection centre  X0 = {}  Y0 = {}  Z0 = {}".format(*map(_fmt, pose.centre)),
        "  ω φ κ (degrees)    ω = {}  φ = {}  κ = {}".format(*map(_fmt, opk)),
        "  Cayley (a, b, c)   "
        + ("undefined (half turn)" if abc is None else "  ".join(map(_fmt, abc))),
    ]
    if pose.scales is not None:
        lam = "  ".join(f"{pid}: {_fmt(v)}" for pid, v in zip(ids, pose.scales, strict=True))
        lines.append(f"  {lam_label:<19}{lam}")
    if pose.condition is not None:
        lines.append(f"  condition          {pose.condition:.3g}")
    return lines


def _header(pf: PointFile, name: str, z: float, pp: tuple[float, float]) -> list[str]:
    return [
        f"{name}: {len(pf.ids)} points, camera constant {_fmt(z)}, "
        f"principal point ({_fmt(pp[0])}, {_fmt(pp[1])})"
    ]


def _p3p_table(poses: list[Pose], pf: PointFile, name: str, z, pp) -> str:
    lines = _header(pf, name, z, pp)
    lines.append(
        f"three-point resection (Závoti): {len(poses)} solution(s), by increasing λ of {pf.ids[0]}"
    )
    for k, pose in enumerate(poses, start=1):
        lines.append("")
        lines.append(f"solution {k}")
        lines += _pose_lines(pose, pf.ids, "λ")
    return "\n".join(lines)


def _resect_table(res, pf: PointFile, name: str, z, pp) -> str:
    lines = _header(pf, name, z, pp)
    lines.append("n-point resection (P3P start, Gauss–Newton refinement)")
    lines += _pose_lines(res, pf.ids, "λ")
    sigma0 = "— (redundancy 0)" if res.sigma0 is None else _fmt(res.sigma0)
    lines.append(f"  σ0                 {sigma0}")
    state = "converged" if res.converged else "NOT converged"
    lines.append(f"  iterations         {res.iterations} ({state})")
    lines.append("")
    width = max(len("id"), *(len(p) for p in pf.ids))
    lines.append(f"  {'id':<{width}}  {'vx':>16}  {'vy':>16}")
    for pid, v in zip(pf.ids, res.residuals, strict=True):
        lines.append(f"  {pid:<{width}}  {v[0]:>16.6e}  {v[1]:>16.6e}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------ command


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m resection",
        description="Space resection from a point file (Závoti's three-point method; "
        "n-point least squares for four or more points).",
        epilog="exit status: 0 solved, 1 no valid solution, 2 bad input",
    )
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser(
        "solve",
        help="solve the resection of a point file",
        description="FILE: one point per line, 'id x y X Y Z' (whitespace or commas), '#' "
        "comments; optional directive lines '# camera_constant: Z' and "
        "'# principal_point: X0 Y0'.",
    )
    s.add_argument("file", metavar="FILE", help="point file ('-' for standard input)")
    s.add_argument("--camera-constant", metavar="Z", type=float, help="overrides the file")
    s.add_argument(
        "--principal-point", metavar=("X0", "Y0"), nargs=2, type=float, help="overrides the file"
    )
    s.add_argument("--json", action="store_true", help="machine-readable output")
    cli_model.add_parser(sub)
    return p


def _read(path: str, stdin: TextIO) -> tuple[str, str]:
    if path == "-":
        return stdin.read(), "<stdin>"
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read(), path
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None


def solve(args: argparse.Namespace, stdout: TextIO, stderr: TextIO, stdin: TextIO) -> int:
    """Run ``solve`` with parsed ``args``; returns the exit status (raises InputError)."""
    text, name = _read(args.file, stdin)
    pf = parse(text, name)
    z = pf.camera_constant
    if args.camera_constant is not None:
        z = args.camera_constant
        if not (math.isfinite(z) and z > 0):
            raise InputError(f"--camera-constant: must be finite and positive, got {z!r}")
    if z is None:
        raise InputError(
            f"{name}: no camera constant: give --camera-constant Z or a line "
            "'# camera_constant: Z' in the file"
        )
    pp = pf.principal_point if pf.principal_point is not None else (0.0, 0.0)
    if args.principal_point is not None:
        pp = (float(args.principal_point[0]), float(args.principal_point[1]))
        if not all(math.isfinite(v) for v in pp):
            raise InputError(f"--principal-point: must be finite, got {pp!r}")
    doc = {
        "file": name,
        "points": len(pf.ids),
        "ids": pf.ids,
        "camera_constant": z,
        "principal_point": list(pp),
    }
    try:
        if len(pf.ids) == 3:
            poses = p3p(pf.image, pf.objects, z, pp)
            status = EXIT_OK if poses else EXIT_NO_SOLUTION
            why = "no pose puts all three points in front of the camera"
            doc["method"] = "p3p"
            doc["solutions"] = [solution_json(p) for p in poses]
            table = _p3p_table(poses, pf, name, z, pp)
        else:
            res = resect(pf.image, pf.objects, z, pp)
            status = EXIT_OK if res.converged else EXIT_NO_SOLUTION
            why = f"the refinement did not converge in {res.iterations} iterations"
            doc["method"] = "resect"
            doc["solutions"] = [_resection_json(res, pf.ids)]
            table = _resect_table(res, pf, name, z, pp)
    except ValueError as exc:
        raise InputError(f"{name}: cannot solve: {exc}") from None
    stdout.write((json.dumps(doc, indent=2, allow_nan=False) if args.json else table) + "\n")
    if status == EXIT_NO_SOLUTION:
        stderr.write(f"{name}: no valid solution: {why}\n")
    return status


def main(
    argv: Sequence[str] | None = None,
    *,
    stdout: TextIO | None = None,
    stderr: TextIO | None = None,
    stdin: TextIO | None = None,
) -> int:
    """Entry point of ``python -m resection``; returns the exit status (0, 1 or 2)."""
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    stdin = sys.stdin if stdin is None else stdin
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # argparse has printed the usage message
        return EXIT_BAD_INPUT if exc.code else EXIT_OK
    if args.command == "model":
        return cli_model.run(args, stdout, stderr)
    try:
        return solve(args, stdout, stderr, stdin)
    except InputError as exc:
        stderr.write(f"error: {exc}\n")
        return EXIT_BAD_INPUT
