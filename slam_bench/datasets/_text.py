"""Line-oriented numeric text files (TUM, relations): one parser so every malformed line is
reported the same way, as `file:line: problem`."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

from slam_bench.core.input_files import check_input
from slam_bench.errors import InputError


def numeric_rows(path: Path, ncols: int, what: str) -> Iterator[tuple[int, list[float]]]:
    """(line number, values) for each data line; `#` comments and blank lines are skipped."""
    check_input(path, f"{what} file")  # before open(): a FIFO would block it
    try:
        # utf-8-sig: a leading byte-order mark (Windows editors write one) is not a field
        fh = open(path, encoding="utf-8-sig", errors="strict")
    except OSError as exc:
        raise InputError(f"{path}: cannot open {what} file ({exc.strerror or exc})") from None
    with fh:
        lineno = 0
        try:
            for lineno, line in enumerate(fh, start=1):
                text = line.strip()
                if not text or text.startswith("#"):
                    continue
                parts = text.replace(",", " ").split()
                if len(parts) != ncols:
                    raise InputError(
                        f"{path}:{lineno}: {what} line has {len(parts)} fields, expected {ncols}"
                    )
                yield lineno, parse_floats(path, lineno, what, parts)
        except UnicodeDecodeError:
            raise InputError(f"{path}:{lineno + 1}: not a text {what} file") from None


def parse_floats(path: Path, lineno: int, what: str, tokens: list[str]) -> list[float]:
    """The fields of one line as finite floats, or InputError naming file:line."""
    try:
        values = [float(t) for t in tokens]
    except ValueError:
        raise InputError(f"{path}:{lineno}: {what} line has a non-numeric field") from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{path}:{lineno}: {what} line has a non-finite value")
    return values
