"""Which Fast DDS shared-memory files count as stale (no processes: files in a folder of our
own, locks held by this test). The real case, with processes killed outright, is in
test_run_isolation.py."""

from __future__ import annotations

import fcntl
import os
import time
from pathlib import Path

from slam_bench.orchestration.fastdds_shm import clean_stale_fastdds_shm, file_set


def _make(folder: Path, *names: str, age_s: float = 60.0) -> None:
    for name in names:
        path = folder / name
        path.write_bytes(b"")
        old = time.time() - age_s
        os.utime(path, (old, old))


def test_file_sets() -> None:
    assert file_set("fastrtps_ab12") == file_set("fastrtps_ab12_el") == "fastrtps_ab12"
    assert (
        file_set("sem.fastrtps_port7000_mutex")
        == file_set("fastrtps_port7000_sl")
        == "fastrtps_port7000"
    )


def test_only_sets_without_a_live_lock_that_are_old_enough_go(tmp_path: Path) -> None:
    _make(
        tmp_path,
        "fastrtps_dead",
        "fastrtps_dead_el",
        "fastrtps_port7410",
        "sem.fastrtps_port7410_mutex",
        "fastrtps_live",
        "fastrtps_live_el",
        "fastrtps_port7412",
        "fastrtps_port7412_sl",
        "not_fastdds",
    )
    _make(tmp_path, "fastrtps_young", "fastrtps_young_el", age_s=0.0)
    held = [
        os.open(tmp_path / n, os.O_RDONLY) for n in ("fastrtps_live_el", "fastrtps_port7412_sl")
    ]
    fcntl.flock(held[0], fcntl.LOCK_EX)  # a live owner's segment lock
    fcntl.flock(held[1], fcntl.LOCK_SH)  # a live listener's port lock
    try:
        removed = clean_stale_fastdds_shm(tmp_path, min_age_s=10.0)
    finally:
        for fd in held:
            os.close(fd)
    assert sorted(removed) == [
        "fastrtps_dead",
        "fastrtps_dead_el",
        "fastrtps_port7410",
        "sem.fastrtps_port7410_mutex",
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fastrtps_live",
        "fastrtps_live_el",
        "fastrtps_port7412",
        "fastrtps_port7412_sl",
        "fastrtps_young",
        "fastrtps_young_el",
        "not_fastdds",
    ]


def test_a_mapped_file_is_in_use(tmp_path: Path) -> None:
    """The in-use check reads /proc for files under /dev/shm only; a file of ours mapped
    there by this process is kept whatever its age."""
    import mmap

    shm = Path("/dev/shm")
    name = f"fastrtps_slam_bench_test_{os.getpid()}"
    path = shm / name
    path.write_bytes(b"\0" * 4096)
    old = time.time() - 60
    os.utime(path, (old, old))
    try:
        with open(path, "r+b") as fh, mmap.mmap(fh.fileno(), 4096):
            pass_one = clean_stale_fastdds_shm(shm, min_age_s=10.0)
            assert name not in pass_one and path.exists()
        # unmapped and closed: now it is stale
        assert name in clean_stale_fastdds_shm(shm, min_age_s=10.0)
    finally:
        path.unlink(missing_ok=True)
