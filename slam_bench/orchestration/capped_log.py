"""A child's stdout or stderr, captured through a pipe into its log file with a size cap, so a
SLAM that prints without end can neither fill the disk nor stop the benchmark.

The file gets the first half of the cap as the output comes (readable while the run goes on);
past it, only the last half is kept, in memory, and written at the end after one line saying
how many bytes were dropped between the two. A thread per stream copies the pipe: the child's
output costs the orchestrator a read and a write per chunk, as it cost the kernel before.
"""

from __future__ import annotations

import collections
import fcntl
import os
import select
import threading
import time
from pathlib import Path

READ_BYTES = 1 << 16
PIPE_BYTES = 1 << 20  # a larger pipe: a burst of output does not block the child on our thread
RECENT_BYTES = 8192  # what recent() returns (a run's reason quotes the last lines of stderr)
POLL_S = 0.2  # how often the copying thread looks whether it is asked to stop
F_SETPIPE_SZ = getattr(fcntl, "F_SETPIPE_SZ", 1031)
DROPPED_MARK = "[slam_bench: {n} bytes of output dropped here (limits.max_log_mb)]"


class CappedLog:
    """`write_fd` goes to the child (the parent closes it after the spawn: close_child_end);
    `close()` once the child's process group has ended writes the tail and reports sizes."""

    def __init__(self, path: Path, limit_bytes: int) -> None:
        self.path = path
        self.head_limit = max(0, limit_bytes // 2)
        self.tail_limit = max(0, limit_bytes - self.head_limit)
        self.total = 0  # bytes the child wrote
        self.written_head = 0
        self.tail: collections.deque[bytes] = collections.deque()
        self.tail_bytes = 0
        self.dropped = 0
        self.recent_buf = bytearray()  # the last RECENT_BYTES, whatever the cap
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._stop_by = 0.0  # monotonic s: after close() asked, read no longer than this
        self.read_fd, self.write_fd = os.pipe()
        try:
            fcntl.fcntl(self.read_fd, F_SETPIPE_SZ, PIPE_BYTES)
        except OSError:
            pass  # above /proc/sys/fs/pipe-max-size: the default pipe works too
        self.file = open(path, "wb", buffering=0)
        self.thread = threading.Thread(target=self._copy, name=f"log-{path.name}", daemon=True)
        self.thread.start()

    def close_child_end(self) -> None:
        """After the spawn: only the child holds the write end, so its exit is our EOF."""
        if self.write_fd >= 0:
            os.close(self.write_fd)
            self.write_fd = -1

    def _copy(self) -> None:
        try:
            while True:
                ready, _, _ = select.select([self.read_fd], [], [], POLL_S)
                if self._stop.is_set() and (not ready or time.monotonic() > self._stop_by):
                    break  # a daemon of the child still holds the pipe: it is ended anyway
                if not ready:
                    continue
                chunk = os.read(self.read_fd, READ_BYTES)
                if not chunk:
                    break
                self._take(chunk)
        except OSError:
            pass
        finally:
            self._finish()

    def _take(self, chunk: bytes) -> None:
        with self._lock:
            self.total += len(chunk)
            self.recent_buf += chunk
            if len(self.recent_buf) > 2 * RECENT_BYTES:
                del self.recent_buf[:-RECENT_BYTES]
            room = self.head_limit - self.written_head
            if room > 0:
                head, chunk = chunk[:room], chunk[room:]
                try:
                    self.file.write(head)
                except OSError:
                    pass  # a full disk: the run's own writes report it
                self.written_head += len(head)
            if not chunk:
                return
            self.tail.append(chunk)
            self.tail_bytes += len(chunk)
            while self.tail and self.tail_bytes - len(self.tail[0]) >= self.tail_limit:
                self.tail_bytes -= len(self.tail.popleft())

    def _finish(self) -> None:
        with self._lock:
            tail = b"".join(self.tail)
            if len(tail) > self.tail_limit:
                tail = tail[len(tail) - self.tail_limit :] if self.tail_limit else b""
            self.dropped = self.total - self.written_head - len(tail)
            try:
                if self.dropped:
                    mark = DROPPED_MARK.format(n=self.dropped)
                    self.file.write(f"\n{mark}\n".encode())
                self.file.write(tail)
            except OSError:
                pass
            self.tail.clear()
            self.file.close()
        os.close(self.read_fd)

    def settle(self, timeout_s: float) -> None:
        """Wait (at most timeout_s) for what the exited child wrote to be read."""
        self.thread.join(timeout_s)

    def recent(self) -> bytes:
        """The last RECENT_BYTES the child wrote (also those the file dropped)."""
        with self._lock:
            return bytes(self.recent_buf[-RECENT_BYTES:])

    def close(self, timeout_s: float = 2.0) -> None:
        """The child's group has ended: write the tail (after what is still in the pipe)."""
        self.close_child_end()
        self.thread.join(timeout_s)
        self._stop_by = time.monotonic() + 1.0
        self._stop.set()
        self.thread.join()

    def describe(self) -> dict[str, int]:
        with self._lock:
            return {"bytes": self.total, "dropped_bytes": self.dropped}
