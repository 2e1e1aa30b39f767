"""open_sequence: any supported input -> Sequence, the format chosen by CONTENT, not name.

Recognised by their first bytes: ROS 1 bag ('#ROSBAG V2.0'), ROS 2 sqlite3 storage
('SQLite format 3'), MCAP (0x89 'MCAP0'), a ROS 2 bag directory (metadata.yaml), gzip
(whose content must be a CARMEN log) and CARMEN text. A directory without metadata.yaml is
a dataset folder: its one laser log, plus a `*.tum` reference and a `*.relations` file if
present (e.g. intel/). Every file used is hashed into meta.sources.
"""

from __future__ import annotations

import gzip
import zlib
from dataclasses import dataclass
from pathlib import Path

from slam_bench.core.input_files import check_input
from slam_bench.core.types import Sequence, SourceFile
from slam_bench.datasets.carmen import is_carmen_text, read_carmen
from slam_bench.datasets.hashing import source_files
from slam_bench.datasets.presets import get_preset
from slam_bench.datasets.relations import read_relations
from slam_bench.datasets.rosbag_reader import BagOptions, read_bag
from slam_bench.datasets.tum import read_tum
from slam_bench.errors import InputError

_SNIFF = 64 * 1024
ROS1_MAGIC = b"#ROSBAG V2.0"
SQLITE_MAGIC = b"SQLite format 3\x00"
MCAP_MAGIC = b"\x89MCAP0\r\n"
GZIP_MAGIC = b"\x1f\x8b"


@dataclass(frozen=True)
class Sniffed:
    kind: str  # "ros1bag" | "ros2bag" | "carmen"
    storage_suffix: str = ""  # ROS 2 bare storage file: ".db3" or ".mcap"


def _gunzip_head(path: Path) -> bytes:
    try:
        with gzip.open(path, "rb") as fh:
            return fh.read(_SNIFF)
    except (OSError, EOFError, zlib.error) as exc:
        raise InputError(f"{path}: gzip file does not decompress ({exc})") from None


def sniff(path: Path) -> Sniffed | None:
    """The laser-log kind of a file or bag directory, or None if it is not one."""
    if path.is_dir():
        if not (path / "metadata.yaml").exists():
            return None
        for entry in path.iterdir():  # rosbags opens its files: none may be a FIFO
            if not entry.is_dir():
                check_input(entry, "ROS 2 bag file")
        return Sniffed("ros2bag")
    try:
        with open(path, "rb") as fh:
            head = fh.read(_SNIFF)
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if head.startswith(ROS1_MAGIC):
        return Sniffed("ros1bag")
    if head.startswith(b"#ROSBAG V"):
        version = head[1:12].decode("ascii", "replace")
        raise InputError(f"{path}: ROS bag format {version!r} is not supported (only V2.0)")
    if head.startswith(SQLITE_MAGIC):
        return Sniffed("ros2bag", ".db3")
    if head.startswith(MCAP_MAGIC):
        return Sniffed("ros2bag", ".mcap")
    if head.startswith(GZIP_MAGIC):
        return Sniffed("carmen") if is_carmen_text(_gunzip_head(path)) else None
    if head and is_carmen_text(head):
        return Sniffed("carmen")
    return None


def _pick_one(folder: Path, found: list[Path], what: str) -> Path | None:
    if len(found) > 1:
        names = ", ".join(p.name for p in found)
        raise InputError(f"{folder}: more than one {what} ({names}); pass the file itself")
    return found[0] if found else None


def _resolve_folder(folder: Path) -> tuple[Path, Sniffed, Path | None, Path | None]:
    """The dataset folder's laser log, reference (*.tum) and relations (*.relations)."""
    entries = sorted(p for p in folder.iterdir() if not p.name.startswith("."))
    tum = [p for p in entries if p.is_file() and p.suffix == ".tum"]
    rel = [p for p in entries if p.is_file() and p.suffix == ".relations"]
    logs: list[tuple[Path, Sniffed]] = []
    for p in entries:
        if p in tum or p in rel or not (p.is_file() or p.is_dir()):
            continue
        s = sniff(p)
        if s is not None:
            logs.append((p, s))
    if not logs:
        raise InputError(f"{folder}: no laser log in the folder (no ROS bag, MCAP or CARMEN file)")
    log = _pick_one(folder, [p for p, _ in logs], "laser log")
    assert log is not None
    return (
        log,
        dict(logs)[log],
        _pick_one(folder, tum, "*.tum reference"),
        _pick_one(folder, rel, "*.relations file"),
    )


def open_sequence(
    path: Path | str,
    *,
    preset: str | None = None,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    odom_frame: str | None = None,
    base_frame: str | None = None,
    laser_frame: str | None = None,
    reference: Path | str | None = None,
    relations: Path | str | None = None,
    name: str | None = None,
    max_range: float | None = None,
    hash_sources: bool = True,
) -> Sequence:
    """Open any supported laser log (file, ROS 2 bag directory or dataset folder).

    Topic/frame arguments apply to bags, `max_range` (metres) replaces every scan's
    range_max, `reference` (TUM) and `relations` override the ones found in a folder.
    `hash_sources=False` leaves the sha256 of meta.sources empty (for replays).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file or directory")
    check_input(path, "sequence", allow_dir=True)  # before any open(): a FIFO would block
    ref_path = Path(reference) if reference is not None else None
    rel_path = Path(relations) if relations is not None else None
    sniffed = sniff(path)
    log = path
    if sniffed is None and path.is_dir():
        log, sniffed, found_ref, found_rel = _resolve_folder(path)
        ref_path = ref_path or found_ref
        rel_path = rel_path or found_rel
    if sniffed is None:
        raise InputError(f"{path}: unrecognised format (not a ROS 1/ROS 2 bag, MCAP or CARMEN log)")
    used = [log] + [p for p in (ref_path, rel_path) if p is not None]
    # A replay needs the streams, not the digests: the orchestrator already recorded them.
    sources = source_files(used) if hash_sources else [SourceFile(str(p), "") for p in used]
    seq_name = name or (path.name if path.is_dir() else path.name.split(".")[0]) or path.name
    if sniffed.kind == "carmen":
        seq = read_carmen(log, name=seq_name, sources=sources, max_range=max_range)
    else:
        opts = BagOptions(
            scan_topic=scan_topic,
            odom_topic=odom_topic,
            odom_frame=odom_frame,
            base_frame=base_frame,
            laser_frame=laser_frame,
            max_range=max_range,
            preset=get_preset(preset) if preset else None,
        )
        seq = read_bag(
            log,
            sniffed.kind,
            opts,
            name=seq_name,
            sources=sources,
            storage_suffix=sniffed.storage_suffix,
            want_reference=ref_path is None,
        )
    if ref_path is not None:
        seq.reference = read_tum(ref_path)
        seq.meta.notes.append(f"reference trajectory from {ref_path.name}")
    if rel_path is not None:
        seq.relations = read_relations(rel_path)
        seq.meta.notes.append(f"{len(seq.relations)} relations from {rel_path.name}")
    return seq
