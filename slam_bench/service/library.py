"""The sequence library and each user's uploads, described by slam_bench's own readers.

Every entry is opened with datasets.open.open_sequence (format by content) and read through
once: scans, duration, length of the path (the reference's where there is one, else the
odometry's), reference and relations present. Reading a real log takes seconds, so entries are
described once per (path, size, mtime) in a background thread and cached; a listing shows what
is known and `pending` for the rest.
"""

from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from slam_bench.datasets.open import open_sequence
from slam_bench.errors import SlamBenchError
from slam_bench.service.paths import NAME_RE, check_name, contained, has_symlink_inside

__all__ = ["LIBRARY", "UPLOADS", "SequenceInfo", "describe", "Catalog"]

LIBRARY = "library"
UPLOADS = "uploads"


@dataclass(frozen=True)
class SequenceInfo:
    ref: str  # what a job names it by: library/NAME or uploads/NAME
    name: str
    format: str | None = None
    scans: int | None = None
    duration_s: float | None = None
    path_length_m: float | None = None
    path_length_from: str | None = None  # "reference" or "odometry"
    reference: bool = False
    relations: bool = False
    size_bytes: int = 0
    error: str | None = None  # unreadable: why
    pending: bool = False  # not described yet


def _length(xy: Any) -> float:
    import numpy as np

    xy = np.asarray(xy, dtype=float)
    if len(xy) < 2:
        return 0.0
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())


def describe(path: Path, ref: str, name: str) -> SequenceInfo:
    """Open and read `path` through once; an unreadable sequence gets its one-line reason."""
    size = _size(path)
    if path.is_symlink() or (path.is_dir() and has_symlink_inside(path) is not None):
        return SequenceInfo(ref, name, size_bytes=size, error="symlinks are not served")
    try:
        seq = open_sequence(path, hash_sources=False)
        stamps = [s.stamp for s in seq.scans()]
        odom = [(o.x, o.y) for o in seq.odometry()] if seq.reference is None else []
    except (SlamBenchError, OSError, ValueError, KeyError, IndexError, EOFError) as exc:
        return SequenceInfo(ref, name, size_bytes=size, error=" ".join(str(exc).split()))
    if seq.reference is not None and len(seq.reference):
        length, source = _length(seq.reference.xy), "reference"
    elif odom:
        length, source = _length(odom), "odometry"
    else:
        length, source = None, None
    duration = (max(stamps) - min(stamps)) if stamps else 0.0
    return SequenceInfo(
        ref,
        name,
        format=seq.meta.format,
        scans=len(stamps),
        duration_s=round(duration, 3) if math.isfinite(duration) else None,
        path_length_m=None if length is None else round(length, 3),
        path_length_from=source,
        reference=seq.reference is not None,
        relations=bool(seq.relations),
        size_bytes=size,
    )


def _size(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    total = 0
    for dirpath, _, files in os.walk(path):
        for f in files:
            try:
                total += os.lstat(os.path.join(dirpath, f)).st_size
            except OSError:
                pass
    return total


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_mtime_ns, st.st_size


class Catalog:
    """The library folder (every user's) and DIR/uploads/<user>/ (that user's own)."""

    def __init__(self, library: Path, uploads: Path) -> None:
        self.library, self.uploads = Path(library), Path(uploads)
        self._lock = threading.Lock()
        self._cache: dict[str, tuple[tuple[int, int], SequenceInfo]] = {}
        self._busy: set[str] = set()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="catalog")

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)

    def user_dir(self, user: str) -> Path:
        return contained(self.uploads, check_name(user, "user"), "uploads folder")

    def entries(self, user: str | None) -> list[SequenceInfo]:
        out = [self._info(p, f"{LIBRARY}/{p.name}") for p in _children(self.library)]
        if user is not None:
            out += [self._info(p, f"{UPLOADS}/{p.name}") for p in _children(self.user_dir(user))]
        return out

    def resolve(self, ref: str, user: str | None) -> Path:
        """The file a job may read for `ref`: library/NAME[/...] or uploads/NAME[/...] of
        `user`'s own uploads. Anything else is refused (PathRefused)."""
        from slam_bench.service.paths import PathRefused

        head, _, rest = str(ref).partition("/")
        if head == LIBRARY and rest:
            return contained(self.library, rest, "sequence")
        if head == UPLOADS and rest and user is not None:
            return contained(self.user_dir(user), rest, "upload")
        raise PathRefused(
            f"{ref!r} refused: a job reads only '{LIBRARY}/NAME' (the library)"
            f" or '{UPLOADS}/NAME' (your own uploads)"
        )

    def scans_of(self, path: Path) -> int | None:
        """The scan count of an entry already described (None while unknown)."""
        with self._lock:
            hit = self._cache.get(str(path))
        return hit[1].scans if hit is not None else None

    def remember(self, path: Path, info: SequenceInfo) -> None:
        with self._lock:
            self._cache[str(path)] = (_stamp(path), info)

    def _info(self, path: Path, ref: str) -> SequenceInfo:
        key = str(path)
        try:
            stamp = _stamp(path)
        except OSError as exc:
            return SequenceInfo(ref, path.name, error=exc.strerror or str(exc))
        with self._lock:
            hit = self._cache.get(key)
            if hit is not None and hit[0] == stamp:
                return hit[1]
            if key not in self._busy:
                self._busy.add(key)
                self._pool.submit(self._describe, path, ref, stamp)
        return SequenceInfo(ref, path.name, pending=True)

    def _describe(self, path: Path, ref: str, stamp: tuple[int, int]) -> None:
        try:
            info = describe(path, ref, path.name)
        finally:
            with self._lock:
                self._busy.discard(str(path))
        with self._lock:
            self._cache[str(path)] = (stamp, info)


def _children(folder: Path) -> list[Path]:
    """Entries with plain names; symlinks are never followed (they are refused on use too)."""
    if not folder.is_dir():
        return []
    return sorted(
        p
        for p in folder.iterdir()
        if NAME_RE.fullmatch(p.name) and not p.is_symlink() and (p.is_file() or p.is_dir())
    )
