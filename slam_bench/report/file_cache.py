"""Files the report draws more than once, read once per build while they are unchanged.

A run's final map appears on its run page (full size, and under its trajectory when the
sequence has no reference) and in the index's maps table; its trajectory on its run page and in
the sequence figure; a sequence's reference and floor plan on every run page of the sequence.
Keys include (mtime, size), so a file rewritten between builds is read again. Maps can be large
(a 4000² grid is 16 MB), so only a few are kept; trajectories are small.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from slam_bench.core.types import Trajectory
from slam_bench.datasets.tum import read_tum
from slam_bench.errors import InputError
from slam_bench.report.map_images import MapInfo, try_read_map

MAPS_KEPT = 8
TRAJECTORIES_KEPT = 512


def _stamp(path: Path) -> tuple[int, int]:
    """(mtime, size): a cache key that changes when the file does."""
    try:
        st = Path(path).stat()
        return st.st_mtime_ns, st.st_size
    except OSError:
        return 0, -1


def map_file(yaml_path: Path | None) -> tuple[MapInfo | None, str | None]:
    """try_read_map, cached: (map, None) or (None, why not)."""
    if yaml_path is None:
        return try_read_map(None)
    return _map(str(yaml_path), _stamp(yaml_path))


def trajectory_file(path: Path | None) -> tuple[Trajectory | None, str | None]:
    """(trajectory, None) or (None, why not) for a TUM file, cached."""
    if path is None:
        return None, "no trajectory.tum"
    return _trajectory(str(path), _stamp(path))


@lru_cache(maxsize=MAPS_KEPT)
def _map(path: str, _key: tuple[int, int]) -> tuple[MapInfo | None, str | None]:
    return try_read_map(Path(path))


@lru_cache(maxsize=TRAJECTORIES_KEPT)
def _trajectory(path: str, _key: tuple[int, int]) -> tuple[Trajectory | None, str | None]:
    try:
        return read_tum(path), None
    except InputError as exc:
        return None, str(exc)
