"""``python -m derivations eliminate --method M --points FILE``: the exact λ1 eliminant.

FILE is JSON::

    {"image": [[x, y], [x, y], [x, y]],
     "object": [[X, Y, Z], [X, Y, Z], [X, Y, Z]],
     "camera_constant": z}

Numbers are read exactly, as rationals: JSON integers, or strings holding an integer, a
decimal ("0.1" is 1/10 exactly, exponents allowed: "1e-3") or a fraction "p/q". JSON floats
(``0.1`` without quotes) are rejected: the JSON parser has already rounded them to binary,
so they are not the number written; quote them. Numerators and denominators above 10¹⁰⁰ are
rejected (exact elimination with such numbers takes minutes). Output (stdout, one line)::

    {"variable": "lambda1", "degree": 8, "coefficients": ["p/q", ...]}

the monic eliminant in λ1 of the derived eq. 12, highest degree first, exact. The degree is 8
for generic data; it drops where the leading coefficient vanishes (degenerate image data, e.g.
two image points equal). Bad input — an
unreadable or non-JSON file, missing or extra keys, wrong shapes, non-numeric entries,
coincident or collinear object points, a zero or negative camera constant, numbers too large —
and data on which eq. 12 has no eliminant (a curve of solutions) give one line ``error: ...``
on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import signal
import sys
from fractions import Fraction

METHODS = ("groebner", "dixon", "sylvester", "grunert")
_MAX_DIGITS = 100
#: Largest points file read (bytes): three points of 100-digit rationals need a few KB.
MAX_BYTES = 2**20
#: JSON nesting accepted (the file needs 3: object, list of points, point).
MAX_DEPTH = 20
#: Default time limit of the elimination (seconds; ``--time-limit``).
TIME_LIMIT = 60.0
#: Largest --time-limit (seconds, about 11.6 days).
MAX_TIME_LIMIT = 1e6
_DECIMAL = re.compile(r"([+-]?)(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?")
_RATIO = re.compile(r"([+-]?\d+)/([+-]?\d+)")


class InputError(ValueError):
    """A problem with the points file (reported on one line, exit 2)."""


class _JsonInt(str):
    """A JSON integer kept as its text (Python refuses int() of more than 4,300 digits)."""


class _JsonFloat(str):
    """A JSON float kept as its text (refused: the writer's binary rounding is not exact)."""


def _too_large(where: str, value: str) -> InputError:
    shown = value if len(value) <= 40 else f"{value[:20]}…{value[-8:]} ({len(value)} characters)"
    return InputError(f"{where}: {shown!r} is too large (limit 10^{_MAX_DIGITS})")


def _bounded(q: Fraction, where: str, text: str) -> Fraction:
    if max(abs(q.numerator), q.denominator) > 10**_MAX_DIGITS:
        raise _too_large(where, text)
    return q


def _integer(digits: str, where: str, text: str) -> int:
    """int of a digit string whose value is within the limit (checked before conversion)."""
    digits = digits.lstrip("0") or "0"
    if len(digits) > _MAX_DIGITS + 1:
        raise _too_large(where, text)
    return int(digits)


def _decimal(text: str, where: str) -> Fraction | None:
    """The exact value of a decimal ("37.75", "1e-3", "-.5"), or None if ``text`` is none."""
    m = _DECIMAL.fullmatch(text)
    if m is None or not (m.group(2) or m.group(3)):
        return None
    sign, whole, frac, exp = m.group(1), m.group(2), (m.group(3) or "").rstrip("0"), m.group(4)
    if exp is not None:
        exp_digits = exp.lstrip("+-").lstrip("0") or "0"
        if len(exp_digits) > 6:  # (a million-digit power of ten is never within the limit)
            raise _too_large(where, text)
        shift = int(exp)
    else:
        shift = 0
    mantissa = (whole + frac).lstrip("0")
    shift -= len(frac)
    significant = mantissa.rstrip("0")
    shift += len(mantissa) - len(significant)
    mantissa = significant or "0"
    # value = mantissa · 10^shift; beyond these bounds it is outside 10^±limit after reduction
    if len(mantissa) > 2 * _MAX_DIGITS + 2 or abs(shift) > 2 * _MAX_DIGITS + len(mantissa) + 2:
        if mantissa != "0":
            raise _too_large(where, text)
        shift = 0
    q = Fraction(int(mantissa)) * Fraction(10) ** shift
    return _bounded(-q if sign == "-" else q, where, text)


def _number(value: object, where: str) -> Fraction:
    if isinstance(value, bool):
        raise InputError(f"{where}: expected a number, got {json.dumps(value)}")
    if isinstance(value, _JsonFloat):
        text = value[:40]
        raise InputError(
            f'{where}: JSON float {text} is not exact; write it as a string, e.g. "{text}"'
        )
    if isinstance(value, _JsonInt | int):
        text = str(value)
        q = Fraction(-1 if text.startswith("-") else 1) * _integer(text.lstrip("-"), where, text)
        return _bounded(q, where, text)
    if isinstance(value, str):
        text = value.strip()
        m = _RATIO.fullmatch(text)
        if m:
            p = _integer(m.group(1).lstrip("+-"), where, text)
            q = _integer(m.group(2).lstrip("+-"), where, text)
            if q == 0:
                raise InputError(f"{where}: zero denominator in {value!r}")
            sign = (-1) ** ((m.group(1)[0] == "-") + (m.group(2)[0] == "-"))
            return _bounded(Fraction(sign * p, q), where, text)
        q = _decimal(text, where)
        if q is not None:
            return q
    shown = json.dumps(value)
    raise InputError(
        f"{where}: expected a number (integer, decimal or p/q string), got {shown[:60]}"
    )


def _rows(data: dict, key: str, width: int) -> tuple[tuple[Fraction, ...], ...]:
    rows = data[key]
    if not isinstance(rows, list) or len(rows) != 3:
        raise InputError(f"{key}: expected a list of 3 points")
    out = []
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != width:
            raise InputError(f"{key}[{i}]: expected {width} coordinates")
        out.append(tuple(_number(v, f"{key}[{i}][{k}]") for k, v in enumerate(row)))
    return tuple(out)


def _depth_ok(text: str) -> bool:
    """Whether the JSON ``text`` nests at most :data:`MAX_DEPTH` deep (brackets outside
    strings counted; the parser itself recurses and would overflow at 10⁵)."""
    depth, in_string, escaped = 0, False, False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                return False
        elif ch in "]}":
            depth -= 1
    return True


def _read_text(path: str) -> str:
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.__class__.__name__}: {err})") from None
    if len(raw) > MAX_BYTES:
        raise InputError(f"{path}: larger than the input limit of {MAX_BYTES} bytes")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: not UTF-8 text (byte {err.start})") from None


def read_points(path: str):
    """(image, objects, camera_constant) as Fractions, validated; InputError otherwise."""
    text = _read_text(path)
    if not _depth_ok(text):
        raise InputError(f"{path}: JSON nested deeper than {MAX_DEPTH} levels")
    try:
        data = json.loads(text, parse_int=_JsonInt, parse_float=_JsonFloat)
    except json.JSONDecodeError as err:
        raise InputError(f"{path}: not valid JSON ({err})") from None
    except RecursionError:  # (not reached after _depth_ok; kept as a guard)
        raise InputError(f"{path}: JSON nested too deeply") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object")
    keys = {"image", "object", "camera_constant"}
    if missing := sorted(keys - data.keys()):
        raise InputError(f"{path}: missing key(s) {', '.join(missing)}")
    if extra := sorted(data.keys() - keys):
        raise InputError(f"{path}: unknown key(s) {', '.join(extra)}")
    image = _rows(data, "image", 2)
    objects = _rows(data, "object", 3)
    z = _number(data["camera_constant"], "camera_constant")
    if z <= 0:
        raise InputError(f"{path}: camera_constant: must be positive, got {z}")
    p = [tuple(c) for c in objects]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        if p[i] == p[j]:
            raise InputError(f"{path}: object: points {i + 1} and {j + 1} coincide")
    u = [p[1][k] - p[0][k] for k in range(3)]
    w = [p[2][k] - p[0][k] for k in range(3)]
    cross = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    if cross == (0, 0, 0):
        raise InputError(f"{path}: object: the three points are collinear")
    return image, objects, z


def _fmt(q) -> str:
    q = Fraction(int(q.p), int(q.q))
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"


class _TimeLimit(BaseException):  # (not an Exception: no library handler swallows it)
    """The elimination ran past ``--time-limit``."""


def _alarm(signum, frame):
    raise _TimeLimit


def _time_limit(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be finite and positive, got {text!r}")
    if value > MAX_TIME_LIMIT:  # (the interval timer cannot hold much more)
        raise argparse.ArgumentTypeError(f"at most {MAX_TIME_LIMIT:g} s, got {text!r}")
    return value


def _eliminate(method: str, values, seconds: float):
    """The instance eliminant, ended by SIGALRM after ``seconds`` (where the platform has
    it, in the main thread; elsewhere unbounded)."""
    from derivations.elimination import eliminant

    armed = hasattr(signal, "setitimer") and _in_main_thread()
    if armed:
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return eliminant.instance_eliminant(method, values)
    finally:
        if armed:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


def _in_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m derivations eliminate",
        description="Exact eliminant in λ1 of eq. 12 for three points.",
    )
    parser.add_argument("--method", choices=METHODS, required=True)
    parser.add_argument("--points", required=True, help="JSON file (see module docstring)")
    parser.add_argument(
        "--time-limit",
        type=_time_limit,
        default=TIME_LIMIT,
        metavar="SECONDS",
        help=f"stop with an error after this long (default {TIME_LIMIT:g})",
    )
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse prints its own one-line usage error
        return 2 if exc.code else 0
    try:
        image, objects, z = read_points(args.points)
    except InputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from derivations.elimination import systems

    values = systems.instance_values(image, objects, z)
    try:
        coeffs = _eliminate(args.method, values, args.time_limit)
    except _TimeLimit:
        print(
            f"error: {args.points}: --method {args.method} found no eliminant within "
            f"{args.time_limit:g} s (--time-limit)",
            file=sys.stderr,
        )
        return 2
    except (ValueError, RuntimeError) as err:  # degenerate data: no eliminant of eq. 12
        print(f"error: {args.points}: no eliminant ({err})".replace("\n", " "), file=sys.stderr)
        return 2
    limit = getattr(sys, "get_int_max_str_digits", lambda: 0)()
    if limit:  # exact coefficients may have more digits than Python prints by default
        sys.set_int_max_str_digits(0)
    try:
        out = {
            "variable": "lambda1",
            "degree": len(coeffs) - 1,
            "coefficients": [_fmt(c) for c in coeffs],
        }
    finally:
        if limit:
            sys.set_int_max_str_digits(limit)
    print(json.dumps(out))
    return 0
