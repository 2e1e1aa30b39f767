"""Netpbm greyscale (PGM, P5 binary and P2 ASCII) read/write.

Kept separate from io.py so map loading can report exactly which part of a header is wrong;
cv2.imread only returns None on a malformed file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slam_bench.core.input_files import check_input
from slam_bench.errors import InputError

_WHITESPACE = b" \t\r\n\v\f"


def _header_tokens(buf: bytes, count: int, path: Path) -> tuple[list[bytes], int]:
    """The first `count` header tokens and the offset just after the last one."""
    tokens: list[bytes] = []
    i, n = 0, len(buf)
    while len(tokens) < count:
        while i < n and buf[i] in _WHITESPACE:
            i += 1
        if i < n and buf[i] == ord("#"):
            while i < n and buf[i] not in b"\r\n":
                i += 1
            continue
        if i >= n:
            raise InputError(f"{path}: PGM header is truncated")
        start = i
        while i < n and buf[i] not in _WHITESPACE and buf[i] != ord("#"):
            i += 1
        tokens.append(buf[start:i])
    return tokens, i


def read_pgm(path: Path) -> tuple[np.ndarray, int]:
    """(image, maxval): uint8 or uint16 array in file order (top row first)."""
    path = check_input(path, "PGM")  # a FIFO would block the read
    try:
        buf = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read PGM ({exc.strerror or exc})") from exc
    magic = buf[:2]
    if magic not in (b"P5", b"P2"):
        raise InputError(f"{path}: not a greyscale PGM (magic {magic!r}, expected P5 or P2)")
    tokens, end = _header_tokens(buf, 4, path)
    try:
        width, height, maxval = (int(t) for t in tokens[1:4])
    except ValueError as exc:
        raise InputError(f"{path}: PGM header has a non-integer size or maxval") from exc
    if width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise InputError(f"{path}: PGM header has width={width} height={height} maxval={maxval}")
    dtype = np.uint8 if maxval < 256 else np.dtype(">u2")
    if magic == b"P5":
        start = end + 1  # exactly one whitespace byte separates header and raster
        nbytes = width * height * np.dtype(dtype).itemsize
        if len(buf) - start < nbytes:
            raise InputError(
                f"{path}: PGM raster is truncated ({len(buf) - start} of {nbytes} bytes)"
            )
        img = np.frombuffer(buf, dtype=dtype, count=width * height, offset=start)
    else:
        try:
            values = np.array(buf[end:].split(), dtype=np.int64)
        except (ValueError, OverflowError):  # OverflowError: a value beyond 64 bits
            raise InputError(f"{path}: P2 raster contains a value that is not a pixel") from None
        if values.size < width * height:
            raise InputError(
                f"{path}: P2 raster is truncated ({values.size} of {width * height} values)"
            )
        values = values[: width * height]
        if values.min() < 0 or values.max() > maxval:
            raise InputError(f"{path}: P2 raster has values outside 0..{maxval}")
        img = values.astype(np.uint8 if maxval < 256 else np.uint16)
    img = img.reshape(height, width)
    if img.dtype != np.uint8:
        img = img.astype(np.uint16)
    if maxval not in (255, 65535) and int(img.max()) > maxval:  # no pixel can exceed those
        raise InputError(f"{path}: PGM raster has values above maxval {maxval}")
    return img, maxval


def encode_pgm(img: np.ndarray) -> bytes:
    """Binary P5 bytes of a uint8 image (top row first)."""
    if img.dtype != np.uint8 or img.ndim != 2:
        raise ValueError("encode_pgm needs a 2-D uint8 array")
    h, w = img.shape
    return b"P5\n%d %d\n255\n" % (w, h) + np.ascontiguousarray(img).tobytes()
