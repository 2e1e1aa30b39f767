"""Machine-wide ROS_DOMAIN_ID leases: two benchmarks on one machine never share a domain.

Each orchestrator's DomainPool keeps its own concurrent runs apart, but two orchestrators with
the same `domain_base` (the default) would hand out the same ids and their runs would hear each
other (both "ok", ATE ~94 m instead of ~0.02 m). So before its runs start an orchestrator leases
its ids here: one lock file per id under the system temp dir, taken with flock. The kernel drops
the lock when the holder exits, however it exits, so a crashed benchmark never keeps an id.

The search starts at the configured base and skips ids that are leased, up to DOMAIN_ID_MAX; it
never goes below the base (a host may keep the low ids for other ROS work). The lock file holds
the holder's PID and output folder, so a person (or `slam-bench monitor`) can see who has what.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import DOMAIN_ID_MAX

LEASE_DIR_NAME = "slam_bench-domains"


def lease_dir() -> Path:
    """/tmp itself rather than $TMPDIR: a per-user TMPDIR would hide other users' leases."""
    base = Path("/tmp")
    if not base.is_dir():
        base = Path(tempfile.gettempdir())
    return base / LEASE_DIR_NAME


def _open_lock_file(path: Path) -> int:
    """Opened for writing where possible (to record the holder); read-only is enough to flock
    a file another user created."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
        os.fchmod(fd, 0o666)  # the umask must not lock other users out of this id
        return fd
    except FileExistsError:
        pass
    try:
        return os.open(path, os.O_RDWR | os.O_CLOEXEC)
    except PermissionError:
        return os.open(path, os.O_RDONLY | os.O_CLOEXEC)


def _ensure_dir(folder: Path) -> None:
    if folder.is_dir():
        return
    try:
        folder.mkdir(mode=0o1777)
        os.chmod(folder, 0o1777)  # shared by every user, like /tmp (the umask narrowed it)
    except FileExistsError:
        pass


@dataclass
class DomainLease:
    """Up to `count` ids from `base` upward that no other holder on this machine has.

    `acquire` returns the ids it got (at least one, else ConfigError); fewer than `count` when
    the range is crowded, and the caller then runs fewer runs at once.
    """

    base: int
    count: int
    owner: str = ""  # what holds it, for people reading the lock files (the output folder)
    max_id: int = DOMAIN_ID_MAX
    folder: Path = field(default_factory=lease_dir)
    ids: list[int] = field(default_factory=list)
    _fds: dict[int, int] = field(default_factory=dict)

    def acquire(self) -> list[int]:
        _ensure_dir(self.folder)
        for domain in range(self.base, self.max_id + 1):
            if len(self._fds) >= self.count:
                break
            fd = _open_lock_file(self.folder / f"{domain}.lock")
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                continue
            self._fds[domain] = fd
            _write_holder(fd, self.owner)
        self.ids = sorted(self._fds)
        if not self.ids:
            raise ConfigError(
                f"no free ROS_DOMAIN_ID in {self.base}..{self.max_id}: other benchmarks on this"
                f" machine hold them all (see {self.folder}); lower domain_base or wait"
            )
        return list(self.ids)

    def release(self) -> None:
        """Lock files stay (unlinking one could let two holders lock different files of the
        same id); only the locks go."""
        for fd in self._fds.values():
            os.close(fd)
        self._fds.clear()
        self.ids = []

    def __enter__(self) -> list[int]:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def _write_holder(fd: int, owner: str) -> None:
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {owner}\n".encode(), 0)
    except OSError:  # a read-only lock file (another user's): the lock alone is what counts
        pass


def holders(folder: Path | None = None) -> dict[int, str]:
    """Ids leased right now -> what the lock file says about the holder ("PID OUTPUT")."""
    folder = folder or lease_dir()
    out: dict[int, str] = {}
    try:
        entries = list(folder.iterdir())
    except OSError:
        return out
    for path in entries:
        stem = path.name.removesuffix(".lock")
        if not stem.isdigit() or not path.name.endswith(".lock"):
            continue
        try:
            fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
        except OSError:
            continue
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
                fcntl.flock(fd, fcntl.LOCK_UN)  # nobody holds it
            except BlockingIOError:
                out[int(stem)] = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip()
        finally:
            os.close(fd)
    return out
