"""Fast DDS shared-memory files whose owners died: removed when the next benchmark starts.

A run removes what its own processes leave (processes.clean_fastdds_shm), but an orchestrator
killed with SIGKILL cleans nothing, and its runs' processes, killed by their parent-death
signal, cannot either: their segments stay in /dev/shm for good (4 after one such kill). So
every orchestrate starts by removing the Fast DDS files of dead owners, and never a file of a
live process. A file set (a segment `fastrtps_<id>`, its lock `fastrtps_<id>_el`, a port
`fastrtps_port<N>` with its `_el`/`_sl` locks and `sem.fastrtps_port<N>_mutex`) is stale when:

- no live process has any file of the set mapped or open (/proc/<pid>/maps and fd);
- no lock file of the set is locked: Fast DDS holds an flock on `_el`/`_sl` for as long as the
  owner lives, and the kernel drops it when the owner dies;
- every file of the set is ours (same uid; other users' processes cannot all be inspected,
  and /dev/shm's sticky bit would refuse the unlink anyway) and older than MIN_AGE_S (a
  process may be creating it right now, between creating and mapping it).
"""

from __future__ import annotations

import fcntl
import os
import time
from pathlib import Path

from slam_bench.orchestration.processes import SHM_DIR, shm_files_in_use

MIN_AGE_S = 10.0
LOCK_SUFFIXES = ("_el", "_sl")
PREFIXES = ("fastrtps_", "sem.fastrtps_")


def file_set(name: str) -> str:
    """The segment or port a Fast DDS file belongs to: `sem.fastrtps_port7000_mutex`,
    `fastrtps_port7000_el` and `fastrtps_port7000` are one set."""
    base = name.removeprefix("sem.")
    for suffix in (*LOCK_SUFFIXES, "_mutex"):
        base = base.removesuffix(suffix)
    return base


def _lock_held(path: Path) -> bool:
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return True  # cannot tell: treat as live
    finally:
        os.close(fd)  # closing drops the lock we may have taken
    return False


def stale_fastdds_files(shm_dir: Path = SHM_DIR, min_age_s: float = MIN_AGE_S) -> list[Path]:
    """The Fast DDS files in `shm_dir` whose owners are all dead (see the module docstring)."""
    try:
        entries = [p for p in shm_dir.iterdir() if p.name.startswith(PREFIXES)]
    except OSError:
        return []
    if not entries:
        return []
    sets: dict[str, list[Path]] = {}
    for p in entries:
        sets.setdefault(file_set(p.name), []).append(p)
    used = shm_files_in_use()
    uid, now = os.getuid(), time.time()
    stale: list[Path] = []
    for members in sets.values():
        if _live(members, used, uid, now, min_age_s):
            continue
        stale.extend(members)
    return sorted(stale)


def _live(members: list[Path], used: set[str], uid: int, now: float, min_age_s: float) -> bool:
    for p in members:
        if str(p) in used:
            return True
        try:
            st = p.stat()
        except OSError:
            continue  # already gone
        if st.st_uid != uid or now - st.st_mtime < min_age_s:
            return True
        if p.name.endswith(LOCK_SUFFIXES) and _lock_held(p):
            return True
    return False


def clean_stale_fastdds_shm(shm_dir: Path = SHM_DIR, min_age_s: float | None = None) -> list[str]:
    """Remove the stale files; returns their names."""
    removed = []
    for path in stale_fastdds_files(shm_dir, MIN_AGE_S if min_age_s is None else min_age_s):
        try:
            path.unlink()
            removed.append(path.name)
        except OSError:
            continue
    return removed
