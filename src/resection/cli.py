"""Command line: ``python -m resection solve FILE [--camera-constant Z]
[--principal-point X0 Y0] [--json]`` (user documentation: ``notebooks/cli.md``).

Point file
----------
One point per line, ``id x y X Y Z`` — the point's name, its image coordinates (x, y) and its
object coordinates (X, Y, Z) — separated by whitespace and/or commas. ``#`` starts a comment
(whole line or after the data); blank lines are ignored. Two directives may appear as comment
lines (a trailing ``# comment`` allowed)::

    # camera_constant: 152.4
    # principal_point: 0.012 -0.008

(``=`` may replace ``:``; names are case-insensitive). ``--camera-constant`` and
``--principal-point`` override them (negative values in any notation, ``-1e-3``). The
principal point defaults to (0, 0); a camera constant is required. Units: image coordinates,
principal point and camera constant in one unit (e.g. mm), object coordinates in another
(e.g. m). Convention of eq. 1: X = X0 + λ R (x − x0, y − y0, −z), R image → object.

UTF-8 text, a leading byte-order mark ignored; lines end at ``\n``, ``\r\n`` or ``\r``
only (the line numbers an editor shows). At most :data:`MAX_INPUT_BYTES` bytes and
:data:`MAX_POINTS` points: reading stops there with an error (``/dev/zero``, endless pipes).

Three points give every P3P solution (Závoti's method, :func:`resection.p3p`); four or more
give the n-point least-squares solution (:func:`resection.resect`) with residuals.

Output
------
A table by default; with ``--json`` one JSON object (see :func:`solution_json`):
``{"file", "method": "p3p" | "resect", "points", "ids", "camera_constant",
"principal_point", "solutions": [...]}``. Each solution has ``centre`` [X0, Y0, Z0],
``opk_degrees`` [ω, φ, κ], ``cayley`` [a, b, c] or ``null`` (undefined within 1e-6 rad of a
half turn), ``rotation`` (3×3, rows), ``scales`` (λ per point, file order) and ``condition``
(``Pose.condition``: first-order error amplification, at most 1/ε; ``null`` if not
available). ``resect`` solutions also have
``residuals`` [{"id", "vx", "vy"}] (observed − computed image coordinates), ``sigma0``,
``standard_deviations`` {"centre": [σX0, σY0, σZ0], "opk_degrees": [σω, σφ, σκ]} (from
resect's covariance, σ0² (AᵀA)⁻¹), ``iterations`` and ``converged``. Every number is finite
(the solvers never return a non-finite one; the output is checked). Point ids are escaped
(control and bidirectional characters) in the table and in messages.

Exit status
-----------
0 solved; 1 no valid solution (three points: no pose puts every point in front of the
camera; four or more: the refinement did not converge — the last iterate is still printed);
2 bad input: usage error, unreadable, non-UTF-8, too large or malformed file (the message
names the file and line), no camera constant, or input refused by the solver (its
``ValueError``). Every failure is one line on stderr, ``error: ...``; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import BinaryIO, TextIO

import numpy as np

from resection import cli_model, rotations
from resection.cli_model import shown
from resection.formats._text import split_lines
from resection.n_point import resect
from resection.pose import Pose
from resection.solver import p3p

EXIT_OK = 0
EXIT_NO_SOLUTION = 1
EXIT_BAD_INPUT = 2

#: Largest input accepted (bytes; about 10⁶ points of typical length): a larger file, an
#: endless pipe or ``/dev/zero`` ends with an error after reading this much.
MAX_INPUT_BYTES = 64 * 2**20
#: Largest number of points in one file.
MAX_POINTS = 1_000_000
_CHUNK = 2**20
#: Line breaks: the ones an editor shows (not str.splitlines's \f \v \x1c-\x1e \x85 \u2028).
_LINE_BREAK = re.compile(rb"\r\n|\r|\n")
_BOM = b"\xef\xbb\xbf"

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


def _numbers(fields: list[str], name: str, lineno: int) -> list[float]:
    """The five numbers of a point line; the first bad one named as :func:`_number` names it
    (the fast path builds no message: a million lines pay for none)."""
    try:
        values = [float(f) for f in fields]
    except ValueError:
        values = []
    if len(values) == len(fields) and all(map(math.isfinite, values)):
        return values
    where = f"{name}:{lineno}"
    return [_number(f, where, w) for f, w in zip(fields, FIELDS[1:], strict=True)]


def _directive(key: str, value: str, where: str, found: dict[str, tuple[float, ...]]) -> None:
    key = key.lower().replace(" ", "_")
    value = value.split("#", 1)[0]  # a trailing comment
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


def lines(data: bytes, name: str) -> Iterator[tuple[int, str]]:
    """(line number, text) of UTF-8 ``data``, numbered as an editor shows them: broken only
    at \\n, \\r\\n and \\r; a leading byte-order mark skipped. InputError naming the line
    for bytes that are not UTF-8."""
    if data.startswith(_BOM):
        data = data[len(_BOM) :]
    try:  # (the whole file at once; line by line only to name a line that is not UTF-8)
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        pass
    else:
        yield from enumerate(split_lines(text), start=1)
        return
    pieces = _LINE_BREAK.split(data)
    if pieces and pieces[-1] == b"":  # (the break that ends the last line)
        pieces.pop()
    for lineno, raw in enumerate(pieces, start=1):
        try:
            yield lineno, raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(
                f"{name}:{lineno}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at column "
                f"{exc.start + 1})"
            ) from None


def parse(data: bytes | str, name: str) -> PointFile:
    """Parse a point file's content (``name`` for messages). Raises :class:`InputError`
    naming the file and line for malformed input."""
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogateescape")
    ids: list[str] = []
    first_line: dict[str, int] = {}
    image: list[tuple[float, float]] = []
    objects: list[tuple[float, float, float]] = []
    found: dict[str, tuple[float, ...]] = {}
    lineno = 0
    for lineno, line in lines(data, name):
        if "#" in line:  # (a directive, or a comment after the data)
            m = _DIRECTIVE.match(line)
            if m:
                _directive(m.group(1), m.group(2), f"{name}:{lineno}", found)
                continue
            line = line.split("#", 1)[0]
        data_part = line.strip().strip(",")
        if not data_part:
            continue
        fields = _SPLIT.split(data_part)
        if len(fields) != len(FIELDS):
            raise InputError(
                f"{name}:{lineno}: expected {len(FIELDS)} fields ({' '.join(FIELDS)}), "
                f"got {len(fields)}"
            )
        pid = fields[0]
        if pid in first_line:
            raise InputError(
                f"{name}:{lineno}: duplicate point id {pid!r} (first on line {first_line[pid]})"
            )
        if len(ids) == MAX_POINTS:
            raise InputError(f"{name}:{lineno}: more than {MAX_POINTS} points (the limit)")
        values = _numbers(fields[1:], name, lineno)
        first_line[pid] = lineno
        ids.append(pid)
        image.append((values[0], values[1]))
        objects.append((values[2], values[3], values[4]))
    if lineno == 0:
        raise InputError(f"{name}: empty file: no points (at least 3 are needed)")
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
        "scales": None if pose.scales is None else [float(v) for v in pose.scales],
        "condition": _condition(pose),
    }
    return out


def _json_number(value: float | None) -> float | None:
    """A JSON number, or null for None and non-finite values (JSON has no inf)."""
    return float(value) if value is not None and math.isfinite(value) else None


def _condition(pose: Pose) -> float | None:
    return _json_number(pose.condition)


def standard_deviations(res) -> np.ndarray | None:
    """Standard deviations of (X0, Y0, Z0) (object units) and (ω, φ, κ) (degrees): the
    square roots of the diagonal of ``res.covariance`` (σ0² times the inverse normal
    matrix); ``None`` at redundancy 0."""
    std = res.standard_deviations
    if std is None:
        return None
    return np.concatenate([std[:3], np.degrees(std[3:])])


def _resection_json(res, ids: list[str]) -> dict:
    out = solution_json(res)
    out["residuals"] = [
        {"id": pid, "vx": float(v[0]), "vy": float(v[1])}
        for pid, v in zip(ids, res.residuals, strict=True)
    ]
    out["sigma0"] = None if res.sigma0 is None else float(res.sigma0)
    std = standard_deviations(res)
    out["standard_deviations"] = (
        None
        if std is None
        else {"centre": [float(v) for v in std[:3]], "opk_degrees": [float(v) for v in std[3:]]}
    )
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
        lam = "  ".join(f"{shown(pid)}: {_fmt(v)}" for pid, v in zip(ids, pose.scales, strict=True))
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
        f"three-point resection (Závoti): {len(poses)} solution(s), by increasing λ of "
        f"{shown(pf.ids[0])}"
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
    std = standard_deviations(res)
    if std is not None:
        lines.append("  σ X0 Y0 Z0         {}  {}  {}".format(*map(_fmt, std[:3])))
        lines.append("  σ ω φ κ (degrees)  {}  {}  {}".format(*map(_fmt, std[3:])))
    state = "converged" if res.converged else "NOT converged"
    lines.append(f"  iterations         {res.iterations} ({state})")
    lines.append("")
    ids = [shown(p) for p in pf.ids]
    width = max(len("id"), *(len(p) for p in ids))
    lines.append(f"  {'id':<{width}}  {'vx':>16}  {'vy':>16}")
    for pid, v in zip(ids, res.residuals, strict=True):
        lines.append(f"  {pid:<{width}}  {v[0]:>16.6e}  {v[1]:>16.6e}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------ command

#: A negative number as an option value (argparse takes "-1e-3" for an option otherwise).
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$", re.I)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (raised, printed by :func:`main`) and negative numbers
    in every notation accepted as option values."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str):
        usage = " ".join(self.format_usage().split())
        raise InputError(f"{message} ({usage})")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m resection",
        description="Space resection from a point file (Závoti's three-point method; "
        "n-point least squares for four or more points).",
        epilog="exit status: 0 solved, 1 no valid solution, 2 bad input",
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser(
        "solve",
        help="solve the resection of a point file",
        description="FILE: one point per line, 'id x y X Y Z' (whitespace or commas), '#' "
        "comments; optional directive lines '# camera_constant: Z' and "
        f"'# principal_point: X0 Y0'. At most {MAX_INPUT_BYTES // 2**20} MiB and "
        f"{MAX_POINTS} points.",
    )
    s.add_argument("file", metavar="FILE", help="point file ('-' for standard input)")
    s.add_argument("--camera-constant", metavar="Z", type=float, help="overrides the file")
    s.add_argument(
        "--principal-point", metavar=("X0", "Y0"), nargs=2, type=float, help="overrides the file"
    )
    s.add_argument("--json", action="store_true", help="machine-readable output")
    cli_model.add_parser(sub)
    return p


def read_limited(stream: BinaryIO | TextIO, name: str, limit: int | None = None) -> bytes:
    """All of ``stream`` (bytes; text streams encoded as UTF-8), at most ``limit`` bytes
    (default :data:`MAX_INPUT_BYTES`): InputError beyond that (so ``/dev/zero`` or an endless
    pipe end promptly)."""
    limit = MAX_INPUT_BYTES if limit is None else limit
    chunks: list[bytes] = []
    total = 0
    while True:
        try:
            chunk = stream.read(_CHUNK)
        except (OSError, ValueError) as exc:  # (ValueError: a closed file)
            raise InputError(f"{name}: cannot read: {exc}") from None
        if not chunk:
            return b"".join(chunks)
        if isinstance(chunk, str):
            chunk = chunk.encode("utf-8", "surrogateescape")
        total += len(chunk)
        if total > limit:
            raise InputError(f"{name}: larger than the input limit of {limit} bytes")
        chunks.append(chunk)


def _read(path: str, stdin: TextIO | None) -> tuple[bytes, str]:
    if path == "-":
        if stdin is None or getattr(stdin, "closed", False):
            raise InputError("<stdin>: standard input is closed")
        return read_limited(getattr(stdin, "buffer", stdin), "<stdin>"), "<stdin>"
    name = shown(path)
    try:
        with open(path, "rb") as fh:
            return read_limited(fh, name), name
    except OSError as exc:
        raise InputError(f"{name}: cannot read: {exc.strerror or exc}") from None


def _solve(pf: PointFile, z: float, pp: tuple[float, float], name: str, stderr: TextIO):
    """(status, why, document, table) of the solution; numpy's RuntimeWarnings are not the
    user's concern (every returned number is checked finite), other warnings go to stderr."""
    with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
        warnings.simplefilter("always")
        if len(pf.ids) == 3:
            poses = p3p(pf.image, pf.objects, z, pp)
            out = (
                EXIT_OK if poses else EXIT_NO_SOLUTION,
                "no pose puts all three points in front of the camera",
                {"method": "p3p", "solutions": [solution_json(p) for p in poses]},
                _p3p_table(poses, pf, name, z, pp),
            )
        else:
            res = resect(pf.image, pf.objects, z, pp)
            out = (
                EXIT_OK if res.converged else EXIT_NO_SOLUTION,
                f"the refinement did not converge in {res.iterations} iterations",
                {"method": "resect", "solutions": [_resection_json(res, pf.ids)]},
                _resect_table(res, pf, name, z, pp),
            )
    for w in caught:
        if not issubclass(w.category, RuntimeWarning):
            stderr.write(f"{name}: warning: {shown(str(w.message))}\n")
    return out


def solve(args: argparse.Namespace, stdout: TextIO, stderr: TextIO, stdin: TextIO | None) -> int:
    """Run ``solve`` with parsed ``args``; returns the exit status (raises InputError)."""
    data, name = _read(args.file, stdin)
    pf = parse(data, name)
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
        status, why, result, table = _solve(pf, z, pp, name, stderr)
        doc |= result
        # (also proves every number finite; without indent the C encoder does it, ten times
        # faster, where only the table is wanted)
        text = json.dumps(doc, indent=2 if args.json else None, allow_nan=False)
    except ValueError as exc:
        raise InputError(f"{name}: cannot solve: {shown(str(exc))}") from None
    stdout.write((text if args.json else table) + "\n")
    if status == EXIT_NO_SOLUTION:
        stderr.write(f"{name}: no valid solution: {why}\n")
    return status


def _drop_output(stdout: TextIO) -> None:
    """Point ``stdout`` at the null device (where it has a file descriptor), so that what is
    still buffered cannot fail again at exit: after a reader went away or a write failed."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def guarded(run: Callable[[], int], stdout: TextIO, stderr: TextIO) -> int:
    """``run()``'s exit status, its output flushed; for the command lines of the package. A
    reader that went away (``| head -1``) ends it quietly with 0; output that cannot be
    written (a full disk, ``/dev/full``) is one line ``error: cannot write the output`` and 2;
    a file named on the command line that cannot be opened, ``error: FILE: reason`` and 2."""
    try:
        status = run()
        stdout.flush()  # (a write error at exit would be a traceback)
        return status
    except BrokenPipeError:  # not an error of ours
        _drop_output(stdout)
        return EXIT_OK
    except OSError as exc:
        if exc.filename is not None:
            stderr.write(f"error: {exc.filename}: {exc.strerror or exc}\n")
            return EXIT_BAD_INPUT
        _drop_output(stdout)
        stderr.write(f"error: cannot write the output: {exc.strerror or exc}\n")
        return EXIT_BAD_INPUT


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
    for stream in (stdout, stderr):  # a terminal that cannot show λ gets \u03bb, no traceback
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    try:
        args = _parser().parse_args(argv)
        if args.command is None:  # pragma: no cover  (argparse requires it)
            raise InputError("a command is required")
    except SystemExit as exc:  # --help has been printed
        return EXIT_BAD_INPUT if exc.code else EXIT_OK
    except InputError as exc:
        stderr.write(f"error: {exc}\n")
        return EXIT_BAD_INPUT

    def command() -> int:
        if args.command == "model":
            return cli_model.run(args, stdout, stderr)
        try:
            return solve(args, stdout, stderr, stdin)
        except InputError as exc:
            stderr.write(f"error: {exc}\n")
            return EXIT_BAD_INPUT

    return guarded(command, stdout, stderr)
