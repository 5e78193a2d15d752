"""Line-oriented text reading shared by the model readers: every error names file and line."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path


class FormatError(ValueError):
    """A malformed model file; the message is ``file:line: what is wrong``."""


#: Largest model file read (bytes): a bound on what ``/dev/zero`` or an endless pipe can cost.
MAX_FILE_BYTES = 512 * 2**20
#: Line ends of the formats: LF, CRLF, CR. (str.splitlines also splits at U+2028, U+0085 …,
#: which may stand inside a comment or an image name.)
_LINE_END = re.compile(r"\r\n|\r|\n")


def split_lines(text: str) -> list[str]:
    """``text`` split at LF, CRLF and CR only, the break that ends the last line dropping no
    empty line after it (as an editor numbers lines)."""
    lines = _LINE_END.split(text)
    return lines[:-1] if lines and lines[-1] == "" else lines


def read_lines(path: Path) -> list[str]:
    """The lines of ``path`` (UTF-8, a byte-order mark dropped; :func:`split_lines`);
    :class:`FormatError` ``path: …`` if it cannot be read, is not UTF-8 or is larger than
    :data:`MAX_FILE_BYTES`."""
    limit = MAX_FILE_BYTES
    try:
        with path.open("rb") as stream:
            data = stream.read(limit + 1)
    except OSError as exc:
        raise FormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise FormatError(f"{path}: larger than the limit of {limit} bytes for a model file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{path}: cannot read: not UTF-8 ({exc})") from None
    return split_lines(text)


def data_lines(path: Path, lines: list[str], comment: str = "#") -> Iterator[tuple[str, list[str]]]:
    """(``file:line``, fields) of the lines that are neither blank nor comments."""
    for lineno, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith(comment):
            continue
        yield f"{path}:{lineno}", text.split()


def number(text: str, where: str, what: str) -> float:
    """A finite float, or :class:`FormatError` naming ``where`` and ``what``."""
    try:
        value = float(text)
    except ValueError:
        raise FormatError(f"{where}: {what} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise FormatError(f"{where}: {what} is not finite: {text!r}")
    return value


def integer(text: str, where: str, what: str) -> int:
    """An integer, or :class:`FormatError` naming ``where`` and ``what``."""
    try:
        return int(text)
    except ValueError:
        raise FormatError(f"{where}: {what} is not an integer: {text!r}") from None


def count(fields: list[str], want: int, where: str, layout: str, at_least: bool = False) -> None:
    """:class:`FormatError` unless there are ``want`` fields (or at least ``want``)."""
    if len(fields) < want or (not at_least and len(fields) != want):
        need = f"at least {want}" if at_least else str(want)
        raise FormatError(f"{where}: expected {need} fields ({layout}), got {len(fields)}")
