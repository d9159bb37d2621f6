"""Reading numeric text tables line by line, so that every error names the file and the line."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from numpy.typing import NDArray


def where(path: Path, line: int | None = None) -> str:
    """``path line N`` for error messages (line numbers count from 1)."""
    return f"{path}" if line is None else f"{path} line {line}"


def read_lines(path: Path) -> list[str]:
    """The lines of a UTF-8 text file; an unreadable file is a ValueError naming it."""
    try:
        return path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a UTF-8 text file ({exc})") from None


def parse_number(token: str, path: Path, line: int) -> float:
    """One finite number, or ValueError naming the file, the line and the token."""
    try:
        value = float(token)
    except ValueError:
        raise ValueError(f"{where(path, line)}: not a number: {token!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{where(path, line)}: not finite: {token!r}")
    return value


def parse_integer(token: str, path: Path, line: int, what: str) -> int:
    """A whole number written as ``7`` or ``7.0`` (the published files use both)."""
    value = parse_number(token, path, line)
    if not value.is_integer():
        raise ValueError(f"{where(path, line)}: {what} must be a whole number, got {token!r}")
    return int(value)


def numbered_rows(
    path: Path, ncols: int, *, sep: str | None = None, what: str = "numbers"
) -> Iterator[tuple[int, list[str]]]:
    """(line number, fields) for each non-blank line, which must have exactly `ncols` fields.

    `sep` None splits on any whitespace (tabs and spaces); blank and whitespace-only lines are
    skipped. Lines that have fields but the wrong number of them are an error naming the line.
    """
    for number, text in enumerate(read_lines(path), start=1):
        if not text.strip():
            continue
        fields = text.split() if sep is None else [f.strip() for f in text.split(sep)]
        if len(fields) != ncols:
            shown = text.strip() if len(text.strip()) <= 80 else text.strip()[:77] + "..."
            raise ValueError(
                f"{where(path, number)}: expected {ncols} {what}, got {len(fields)}: {shown!r}"
            )
        yield number, fields


def read_table(
    path: Path, ncols: int, *, sep: str | None = None
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """(R, ncols) finite float64 values and (R,) the line number of each row."""
    values: list[list[float]] = []
    lines: list[int] = []
    for number, fields in numbered_rows(path, ncols, sep=sep):
        values.append([parse_number(f, path, number) for f in fields])
        lines.append(number)
    table = np.array(values, dtype=np.float64).reshape(len(values), ncols)
    return table, np.array(lines, dtype=np.int64)
