"""One orchestrator per results folder.

A second orchestrate on the same --output would clear the first one's run folders as it starts
its own runs (and rewrite its results.json), so the folder is locked for the whole benchmark:
an flock on DIR/.orchestrate.lock, which the kernel drops when the holder exits however it
exits (SIGKILL included), so a stale lock can never keep the folder closed. The holder writes
its PID into the file for the second orchestrator's error line.
"""

from __future__ import annotations

import fcntl
import os
import time
from pathlib import Path
from types import TracebackType

from slam_bench.errors import ConfigError
from slam_bench.results import layout

PID_WAIT_S = 1.0  # the holder writes its PID just after taking the lock


class OutputLock:
    """`with OutputLock(root):` holds the folder or raises ConfigError naming the holder."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.path = self.root / layout.OUTPUT_LOCK
        self._fd: int | None = None

    def acquire(self) -> None:
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise ConfigError(
                f"--output {self.root}: cannot create the lock file {self.path}"
                f" ({exc.strerror or exc})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder_pid(fd)
            os.close(fd)
            who = f"PID {holder}" if holder else "another process"
            raise ConfigError(
                f"--output {self.root}: already in use by another orchestrate"
                f" ({who}); wait for it to end or choose another folder"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def still_held(self) -> bool:
        """The folder and its lock file are still the ones locked: False once the folder was
        deleted (or the lock file replaced) under the running benchmark, when writing on
        would only recreate a folder without its run index and lock."""
        if self._fd is None:
            return False
        try:
            held, there = os.fstat(self._fd), os.stat(self.path)
        except OSError:
            return False
        return (held.st_dev, held.st_ino) == (there.st_dev, there.st_ino)

    def release(self) -> None:
        """The file stays: unlinking it would let a third orchestrator lock a new file while
        a second still waits on the old one."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()


def _holder_pid(fd: int) -> int | None:
    """The PID the holder wrote; it may not have written it yet, so wait a moment."""
    deadline = time.monotonic() + PID_WAIT_S
    while True:
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
        if text.isdigit():
            return int(text)
        if time.monotonic() > deadline:
            return None
        time.sleep(0.02)
