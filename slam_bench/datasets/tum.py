"""TUM trajectories (`t x y z qx qy qz qw`), the format evo and most SLAM tools exchange.

Planar only: z, roll and pitch are dropped on reading and written as 0. A stamp may appear
once; a repeated line with the same pose is read once, one with another pose is an error.
Stamps are written with 9 decimals (nanoseconds); positions and quaternions with the shortest
text that reads back to the same float64, so a write/read round trip is exact.

Reading has two paths with one result. A plain file (digits, signs, points, exponents, spaces,
tabs and newlines only; eight fields a line; finite; no zero quaternion; no repeated stamp) is
parsed whole: by numpy.loadtxt, 8x faster on 100,000 poses than line by line, or from 256 kB on
by pandas' C reader, 3-4x faster again (loadtxt's correctly rounded conversion takes a
big-integer slow path on every number of 16 or more digits; pandas' is correctly rounded too,
test/datasets/test_tum_large.py checks it against float() on random and near-halfway spellings).
Anything else goes the line-by-line way, which names the file and line of every problem and
merges repeated poses.
All parse with a correctly rounded decimal-to-float conversion and take yaw with the C
library's atan2 (math.atan2), so they give the same floats
(test/datasets/test_tum_fast.py checks it).
"""

from __future__ import annotations

import io
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from slam_bench.core.geometry import quaternion_to_yaw, yaw_to_quaternion
from slam_bench.core.input_files import check_input
from slam_bench.core.types import Trajectory
from slam_bench.core.wire import NS_PER_S
from slam_bench.datasets._text import numeric_rows
from slam_bench.errors import InputError
from slam_bench.results.atomic import write_text

# Two lines with one stamp are "the same pose" within the precision TUM text is written with.
SAME_POSE_M = 1e-6
SAME_POSE_RAD = 1e-6
UTF8_BOM = b"\xef\xbb\xbf"


# Bytes a plain TUM file is made of, after its leading comment lines (a header such as the
# synthetic generator's ground truth writes): anything else (a comment further down, commas,
# "nan", \r, non-ASCII) takes the line-by-line path.
_PLAIN_BYTES = b"0123456789.+-eE \t\n"
# From this size on (about 2,500 poses) a plain file is parsed by pandas, once pandas pays: it
# parses several times faster than numpy.loadtxt but costs a long import, so it parses only in a
# process that has it already, or once the plain bytes this process has parsed reach
# PANDAS_PAYS_BYTES, where the import has paid for itself; a run's final evaluation never
# imports it (the figures: docs/performance.md, "TUM files").
FAST_PARSE_MIN_BYTES = 256 * 1024
PANDAS_PAYS_BYTES = 16 * 1024 * 1024
_parsed_bytes = 0  # plain TUM bytes this process has parsed


def _use_pandas(size: int) -> bool:
    global _parsed_bytes
    _parsed_bytes += size
    if size < FAST_PARSE_MIN_BYTES:
        return False
    return "pandas" in sys.modules or _parsed_bytes >= PANDAS_PAYS_BYTES


def read_tum(path: Path | str) -> Trajectory:
    """The planar trajectory in a TUM file, in file order (yaw from the quaternion)."""
    path = Path(path)
    fast = _read_plain(path)
    return fast if fast is not None else _read_lines(path)


def _read_plain(path: Path) -> Trajectory | None:
    """The whole-file path, or None when the file is not plain (then _read_lines decides)."""
    check_input(path, "TUM file")  # before reading: a FIFO would block
    try:
        data = path.read_bytes()
    except OSError:
        return None  # _read_lines reports it
    data = data.removeprefix(UTF8_BOM)  # a byte-order mark is not a field (as _read_lines)
    data = data[_header_end(data) :]
    if data.translate(None, _PLAIN_BYTES):
        return None
    rows = _parse_big(data) if _use_pandas(len(data)) else None
    if rows is None:
        try:
            with warnings.catch_warnings():  # "input contained no data": the line path says so
                warnings.simplefilter("ignore", UserWarning)
                rows = np.loadtxt(io.BytesIO(data), dtype=np.float64, ndmin=2)
        except ValueError:  # a malformed number or a line of another length
            return None
    if rows.shape[0] == 0 or rows.shape[1] != 8 or not np.isfinite(rows).all():
        return None
    t, x, y, _z, qx, qy, qz, qw = rows.T
    if np.any(qx * qx + qy * qy + qz * qz + qw * qw < 1e-12):
        return None
    ordered = t if np.all(t[1:] > t[:-1]) else np.sort(t)  # files are usually in time order
    if np.any(ordered[1:] == ordered[:-1]):
        return None  # a repeated stamp: same pose (merged) or an error, line by line
    # Element-wise IEEE operations in quaternion_to_yaw's order, then its math.atan2 (numpy's
    # vectorised arctan2 may round differently in the last bit). A loop: a numba kernel would
    # cost more to import and set up in every process that reads a file than the loop takes.
    num = 2.0 * (qw * qz + qx * qy)
    den = 1.0 - 2.0 * (qy * qy + qz * qz)
    yaw = np.fromiter(map(math.atan2, num.tolist(), den.tolist()), dtype=np.float64, count=len(num))
    return Trajectory(t.copy(), np.column_stack([x, y]), yaw)


def _header_end(data: bytes) -> int:
    """The offset after the file's leading blank and `#` comment lines, which the line path
    skips too, so a header does not send the whole file down that slower path."""
    pos = 0
    while pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end + 1
        line = data[pos:end].strip()
        if line and not line.startswith(b"#"):
            break
        pos = end
    return pos


def _parse_big(data: bytes) -> np.ndarray | None:
    """The rows of a large plain file by pandas' C reader (the same floats as loadtxt's, a
    quarter of its CPU); None when pandas cannot read it as numbers (loadtxt decides)."""
    import pandas as pd

    try:
        frame = pd.read_csv(io.BytesIO(data), sep=r"\s+", header=None, dtype=np.float64, engine="c")
    except (ValueError, pd.errors.ParserError):  # EmptyDataError is a ValueError
        return None
    return frame.to_numpy()


def _read_lines(path: Path) -> Trajectory:
    """Line by line, naming file:line of any problem; repeated same poses are read once."""
    stamps: list[float] = []
    xy: list[tuple[float, float]] = []
    yaw: list[float] = []
    seen: dict[float, tuple[int, int]] = {}  # stamp -> (line, index of its pose)
    for lineno, (t, x, y, _z, qx, qy, qz, qw) in numeric_rows(path, 8, "TUM"):
        if qx * qx + qy * qy + qz * qz + qw * qw < 1e-12:
            raise InputError(f"{path}:{lineno}: TUM line has a zero quaternion")
        a = quaternion_to_yaw(qx, qy, qz, qw)
        if t in seen:
            first, i = seen[t]
            _same_pose(path, lineno, first, t, xy[i], yaw[i], (x, y), a)
            continue  # the same pose written twice: keep one
        seen[t] = (lineno, len(stamps))
        stamps.append(t)
        xy.append((x, y))
        yaw.append(a)
    if not stamps:
        raise InputError(f"{path}: TUM file holds no poses")
    return Trajectory(np.array(stamps), np.array(xy), np.array(yaw))


def tum_line(stamp: str, x: float, y: float, qz: float, qw: float) -> str:
    """One TUM line of a planar pose (z = qx = qy = 0); `stamp` is already text, so a caller
    with integer nanoseconds writes them exactly (ns_stamp_text) rather than through a float."""
    return f"{stamp} {float(x)!r} {float(y)!r} 0 0 0 {float(qz)!r} {float(qw)!r}\n"


def pose_line(ns: int, x: float, y: float, yaw: float) -> str:
    """The TUM line of a planar pose stamped in integer nanoseconds (parse_tum_line reads it)."""
    qz, qw = yaw_to_quaternion(float(yaw))
    return tum_line(ns_stamp_text(ns), x, y, qz, qw)


def ns_stamp_text(ns: int) -> str:
    """Integer nanoseconds as TUM stamp text, exactly (no float rounding)."""
    return f"{ns // NS_PER_S}.{ns % NS_PER_S:09d}"


def parse_tum_line(line: str) -> tuple[float, float, float, float] | None:
    """(stamp, x, y, yaw) of one TUM line; None for a comment, a blank or a malformed line
    (for followers of a file being written; read_tum reports such lines instead)."""
    f = line.split()
    if len(f) != 8 or f[0].startswith("#"):
        return None
    try:
        t, x, y, _z, qx, qy, qz, qw = (float(v) for v in f)
    except ValueError:
        return None
    return t, x, y, quaternion_to_yaw(qx, qy, qz, qw)


def _same_pose(
    path: Path,
    lineno: int,
    first: int,
    t: float,
    xy0: tuple[float, float],
    yaw0: float,
    xy1: tuple[float, float],
    yaw1: float,
) -> None:
    """Two poses at one stamp: harmless if equal, else the file contradicts itself and any
    metric would depend on which one an association happens to pick (70 m ATE, measured)."""
    d = math.hypot(xy1[0] - xy0[0], xy1[1] - xy0[1])
    dyaw = abs(math.remainder(yaw1 - yaw0, math.tau))
    if d > SAME_POSE_M or dyaw > SAME_POSE_RAD:
        raise InputError(
            f"{path}:{lineno}: stamp {t:.9f} is already on line {first} with a different pose"
            f" ({d:.3f} m, {math.degrees(dyaw):.2f} deg apart); a trajectory needs one pose"
            " per stamp"
        )


def format_tum(traj: Trajectory) -> str:
    """The TUM text of a trajectory (one line per pose)."""
    qz, qw = yaw_to_quaternion(traj.yaw)
    return "".join(
        tum_line(f"{t:.9f}", x, y, a, b)
        for t, (x, y), a, b in zip(traj.stamps, traj.xy, np.atleast_1d(qz), np.atleast_1d(qw))
    )


def write_tum(path: Path | str, traj: Trajectory) -> None:
    """Write atomically: the file is either the old one or the complete new one."""
    write_text(Path(path), format_tum(traj))
