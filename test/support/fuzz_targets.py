"""Fuzzing every reader from a valid seed: what test_fuzz_readers.py (a few hundred cases per
reader, in CI) and benchmarks/fuzz_readers.py (10,000 per reader) share.

Each Target owns a small valid seed file (built once, in code: no binary fixtures) and a
reader call that consumes the whole input, as the harness would (every scan and odometry
sample of a sequence, the image of a map YAML). `mutations(seed)` is a Hypothesis strategy of
1-4 edits: bytes flipped, inserted, deleted or duplicated, a truncation, a 4-byte field
overwritten with a boundary integer (binary length and count fields), and for text formats a
token replaced by a hostile number ("nan", "1e999", "-1", huge integers) or a line repeated or
dropped. The property (`outcome`): the reader either succeeds or raises slam_bench's own
SlamBenchError with one line that names the file; anything else is a failure.
"""

from __future__ import annotations

import math
import re
import shutil
import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import strategies as st

from slam_bench.errors import SlamBenchError

HOSTILE_TOKENS = (
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e999",
    "-1",
    "0",
    "-0",
    "1e-320",
    "",
    "x",
    "99999999999999999999",
    "4294967296",
    "2147483648",
    "1.5",
    "0x10",
    "#",
    "\x00",
)
BOUNDARY_INTS = (
    0,
    1,
    0x7F,
    0x80,
    0xFF,
    0x7FFF,
    0xFFFF,
    0x7FFFFFFF,
    0x80000000,
    0xFFFFFFFF,
    0xFFFFFFF0,
    65536,
    1 << 24,
)


@dataclass
class Target:
    """One reader: `write_seed(folder)` makes the valid input in `folder` and returns the file
    that is mutated; `read(path)` is the reader call."""

    name: str
    text: bool
    write_seed: Callable[[Path], Path]
    read: Callable[[Path], Any]


# --- mutations ------------------------------------------------------------------------------


def _apply(seed: bytes, ops: list[tuple]) -> bytes:
    data = bytearray(seed)
    for op in ops:
        n = len(data)
        kind = op[0]
        if kind == "flip" and n:
            data[op[1] % n] ^= op[2]
        elif kind == "insert":
            at = op[1] % (n + 1)
            data[at:at] = op[2]
        elif kind == "delete" and n:
            at = op[1] % n
            del data[at : at + op[2]]
        elif kind == "truncate":
            del data[op[1] % (n + 1) :]
        elif kind == "dup" and n:
            at = op[1] % n
            chunk = data[at : at + op[2]]
            to = op[3] % (n + 1)
            data[to:to] = chunk
        elif kind == "int" and n >= 4:
            at = op[1] % (n - 3)
            data[at : at + 4] = struct.pack("<I", op[2])
        elif kind == "token":
            data = bytearray(_replace_token(bytes(data), op[1], op[2]))
        elif kind == "line":
            data = bytearray(_edit_line(bytes(data), op[1], op[2]))
    return bytes(data)


def _replace_token(data: bytes, index: int, token: str) -> bytes:
    spans = [m.span() for m in re.finditer(rb"[^\s:,\[\]{}]+", data)]
    if not spans:
        return data
    a, b = spans[index % len(spans)]
    return data[:a] + token.encode() + data[b:]


def _edit_line(data: bytes, index: int, how: str) -> bytes:
    lines = data.split(b"\n")
    i = index % len(lines)
    if how == "repeat":
        lines.insert(i, lines[i])
    elif how == "drop":
        del lines[i]
    else:  # swap with the next
        j = (i + 1) % len(lines)
        lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines)


def mutations(seed: bytes, text: bool) -> st.SearchStrategy[bytes]:
    pos = st.integers(0, max(len(seed), 1) * 2)
    ops = [
        st.tuples(st.just("flip"), pos, st.integers(1, 255)),
        st.tuples(st.just("insert"), pos, st.binary(min_size=1, max_size=8)),
        st.tuples(st.just("delete"), pos, st.integers(1, 64)),
        st.tuples(st.just("truncate"), pos),
        st.tuples(st.just("dup"), pos, st.integers(1, 64), pos),
    ]
    if text:
        index = st.integers(0, 10_000)
        ops += [
            st.tuples(st.just("token"), index, st.sampled_from(HOSTILE_TOKENS)),
            st.tuples(st.just("line"), index, st.sampled_from(("repeat", "drop", "swap"))),
        ] * 2
    else:
        ops.append(st.tuples(st.just("int"), pos, st.sampled_from(BOUNDARY_INTS)))
    return st.lists(st.one_of(ops), min_size=1, max_size=4).map(lambda o: _apply(seed, o))


def outcome(target: Target, path: Path) -> str | None:
    """None if the reader behaved (success, or one SlamBenchError line naming the file),
    else a description of the failure."""
    try:
        target.read(path)
    except SlamBenchError as exc:
        msg = str(exc)
        if "\n" in msg:
            return f"SlamBenchError over several lines: {msg[:300]!r}"
        if str(path.parent) not in msg:
            return f"SlamBenchError not naming the file: {msg[:300]!r}"
        return None
    except RecursionError:
        return "RecursionError"
    except Exception as exc:  # noqa: BLE001 - exactly what the fuzzer is looking for
        return f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"
    return None


# --- seeds ------------------------------------------------------------------------------------


def _map_image() -> np.ndarray:
    img = np.full((24, 32), 205, np.uint8)
    img[4:20, 4:28] = 254
    img[4, 4:28] = img[19, 4:28] = img[4:20, 4] = img[4:20, 27] = 0
    return img


def _seed_pgm(folder: Path) -> Path:
    img = _map_image()
    path = folder / "map.pgm"
    path.write_bytes(b"P5\n# fuzz seed\n32 24\n255\n" + img.tobytes())
    return path


def _seed_pgm_ascii(folder: Path) -> Path:
    img = _map_image()[:8, :10]
    rows = "\n".join(" ".join(str(v) for v in row) for row in img)
    path = folder / "map.pgm"
    path.write_text(f"P2\n10 8\n255\n{rows}\n")
    return path


def _seed_png(folder: Path) -> Path:
    import cv2

    path = folder / "map.png"
    ok, buf = cv2.imencode(".png", _map_image())
    assert ok
    path.write_bytes(buf.tobytes())
    return path


def _seed_map_yaml(folder: Path) -> Path:
    _seed_pgm(folder)
    path = folder / "map.yaml"
    path.write_text(
        "image: map.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nstamp: 12.5\n"
    )
    return path


def _read_map(path: Path) -> Any:
    from slam_bench.metrics.maps import load_map

    return load_map(path)


def _seed_tum(folder: Path) -> Path:
    path = folder / "traj.tum"
    lines = ["# t x y z qx qy qz qw"]
    for i in range(12):
        a = 0.1 * i
        lines.append(
            f"{1.0 + 0.1 * i:.6f} {math.cos(a):.6f} {math.sin(a):.6f} 0 0 0 "
            f"{math.sin(a / 2):.6f} {math.cos(a / 2):.6f}"
        )
    path.write_text("\n".join(lines) + "\n")
    return path


def _read_tum(path: Path) -> Any:
    from slam_bench.datasets.tum import read_tum

    return read_tum(path)


def _seed_relations(folder: Path) -> Path:
    path = folder / "log.relations"
    path.write_text(
        "".join(f"{1.0 + i:.6f} {2.0 + i:.6f} 0.5 -0.1 0 0 0 {0.01 * i:.4f}\n" for i in range(8))
    )
    return path


def _read_relations(path: Path) -> Any:
    from slam_bench.datasets.relations import read_relations

    return read_relations(path)


def _seed_carmen(folder: Path) -> Path:
    lines = [
        "# CARMEN fuzz seed",
        "PARAM robot_front_laser_max 50.0 nohost 0",
        "PARAM laser_front_laser_resolution 1.0 nohost 0",
    ]
    for i in range(6):
        t = 100.0 + 0.2 * i
        x = 0.1 * i
        lines.append(f"ODOM {x:.3f} 0.000 0.000 0.1 0.0 0.0 {t:.3f} nohost {t:.3f}")
        ranges = " ".join(f"{1.0 + 0.1 * k:.2f}" for k in range(9))
        lines.append(
            f"FLASER 9 {ranges} {x + 0.1:.3f} 0.000 0.000 {x:.3f} 0.000 0.000 "
            f"{t + 0.05:.3f} nohost {t + 0.05:.3f}"
        )
    rl = " ".join(f"{2.0 + 0.1 * k:.2f}" for k in range(5))
    lines.append(
        f"ROBOTLASER1 0 -1.5708 3.1416 0.7854 30.0 0.01 0 5 {rl} 0 0.6 0 0 0.5 0 0 "
        "0.1 0.0 0.5 0.5 0.0 102.0 nohost 102.0"
    )
    lines.append("NEFF 12.0")
    path = folder / "log.clf"
    path.write_text("\n".join(lines) + "\n")
    return path


def _consume_sequence(path: Path) -> int:
    from slam_bench.datasets.open import open_sequence

    seq = open_sequence(path)
    n = 0
    for _event in seq.events():
        n += 1
    return n


def _seed_events() -> list:
    from slam_bench.core.types import LaserScan, OdomSample

    out: list = []
    for i in range(4):
        t = 1_300_000_000.0 + 0.1 * i
        out.append(OdomSample(t, 0.05 * i, 0.0, 0.01 * i))
        ranges = (1.0 + np.arange(16, dtype=np.float32) * 0.1).astype(np.float32)
        ranges[3] = np.inf
        out.append(LaserScan(t + 0.01, ranges, -1.0, 0.125, 0.02, 30.0, "base_laser_link"))
    return out


def _seed_ros1(folder: Path) -> Path:
    from slam_bench.core.types import Pose2D
    from slam_bench.datasets.stata_bag import write_stata_bag

    path = folder / "seq.bag"
    write_stata_bag(path, _seed_events(), Pose2D(0.2, 0.0, 0.0))
    return path


def _ros2_bag(folder: Path, storage: str) -> Path:
    from slam_bench.core.types import Sequence, SequenceMeta
    from slam_bench.datasets.convert import convert_to_bag

    events = _seed_events()
    scans = [e for e in events if hasattr(e, "ranges")]
    odom = [e for e in events if not hasattr(e, "ranges")]
    seq = Sequence(
        SequenceMeta("seed", "synthetic"),
        lambda: iter(scans),
        lambda: iter(odom),
        events=lambda: iter(events),
    )
    out = folder / f"bag_{storage}"
    convert_to_bag(seq, out, storage=storage)
    return out


def _seed_ros2_mcap(folder: Path) -> Path:
    bag = _ros2_bag(folder, "mcap")
    (storage,) = bag.glob("*.mcap")
    path = folder / "seq.mcap"
    shutil.move(storage, path)  # a bare storage file: read by content, like a .bag
    shutil.rmtree(bag)
    return path


def _seed_ros2_db3(folder: Path) -> Path:
    bag = _ros2_bag(folder, "sqlite3")
    (storage,) = bag.glob("*.db3")
    path = folder / "seq.db3"
    shutil.move(storage, path)
    shutil.rmtree(bag)
    return path


def _seed_ros2_metadata(folder: Path) -> Path:
    return _ros2_bag(folder, "mcap") / "metadata.yaml"


def _consume_bag_dir(path: Path) -> int:
    return _consume_sequence(path.parent)


def _seed_config(folder: Path) -> Path:
    (folder / "ref.tum").write_text("1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n")
    (folder / "rec.clf").write_text("FLASER 3 1 1 1 0 0 0 0 0 0 1.0 h 1.0\n")
    path = folder / "bench.yaml"
    path.write_text(
        "iterations: 2\njobs: 1\nrate: 0\ndomain_base: 20\n"
        "limits: {startup_timeout_s: 30, stall_timeout_sim_s: 30, wall_timeout_s: 600}\n"
        "metrics:\n  ate: {alignment: se2, max_gap_s: 0.5}\n  rpe: {delta: 1.0, delta_unit: m}\n"
        "  corners: {gaussian_sigma: 1.0}\n  enclosed_areas: {unknown_steps: 8}\n"
        "sequences:\n  - name: syn\n    synthetic: {length: 6, seed: 2}\n"
        "  - name: rec\n    path: rec.clf\n    reference: ref.tum\n    start_offset: 0.5\n"
        "    duration: 10\n    topics: {scan: /scan}\n"
        "algorithms:\n  - odom_slam\n  - name: tiny\n    builtin: tiny_slam\n"
        "    parameters: {resolution: 0.05}\n    pose: {topic: /slam/pose, type: PoseStamped}\n"
        "    env: {A: 1}\n"
    )
    return path


def _read_config(path: Path) -> Any:
    from slam_bench.orchestration.config import load_config

    return load_config(path)


TARGETS: dict[str, Target] = {
    t.name: t
    for t in (
        Target("pgm", False, _seed_pgm, _read_map),
        Target("pgm_ascii", True, _seed_pgm_ascii, _read_map),
        Target("png", False, _seed_png, _read_map),
        Target("map_yaml", True, _seed_map_yaml, _read_map),
        Target("tum", True, _seed_tum, _read_tum),
        Target("relations", True, _seed_relations, _read_relations),
        Target("carmen", True, _seed_carmen, _consume_sequence),
        Target("ros1_bag", False, _seed_ros1, _consume_sequence),
        Target("ros2_mcap", False, _seed_ros2_mcap, _consume_sequence),
        Target("ros2_sqlite3", False, _seed_ros2_db3, _consume_sequence),
        Target("ros2_metadata", True, _seed_ros2_metadata, _consume_bag_dir),
        Target("config", True, _seed_config, _read_config),
    )
}


class Case:
    """A target's seed folder, prepared once; each case rewrites the mutated file in place."""

    def __init__(self, target: Target, folder: Path) -> None:
        self.target = target
        folder.mkdir(parents=True, exist_ok=True)
        self.path = target.write_seed(folder)
        self.seed = self.path.read_bytes()
        assert outcome(target, self.path) is None, f"{target.name}: the seed itself fails"

    def strategy(self) -> st.SearchStrategy[bytes]:
        return mutations(self.seed, self.target.text)

    def run(self, data: bytes) -> str | None:
        self.path.write_bytes(data)
        try:
            return outcome(self.target, self.path)
        finally:
            self.path.write_bytes(self.seed)
