"""Line-oriented text reading shared by the model readers: every error names file and line."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path


class FormatError(ValueError):
    """A malformed model file; the message is ``file:line: what is wrong``."""


def read_lines(path: Path) -> list[str]:
    """The lines of ``path`` (UTF-8); :class:`FormatError` ``path: cannot read`` otherwise."""
    try:
        return path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{path}: cannot read: {exc}") from None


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
