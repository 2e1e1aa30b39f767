"""Resource use of a SLAM under test: CPU seconds, peak memory and a CPU % series.

A SLAM executable may be a shell wrapper, a launcher or spawn helpers, so we sample the whole
process tree. Children that exit between samples would take their CPU time with them, so the
last CPU times seen for every (pid, create_time) are kept and summed at the end.

Peak memory: each process's kernel high-water mark (VmHWM in /proc/<pid>/status, exact since
its exec, between samples too) is kept, and the peak of the tree is the larger of the summed
high-water marks (exact for a one-process SLAM, an upper bound for a tree) and the largest
summed RSS sample. The high-water mark is read until the last sample only: a peak in the last
half second is missed here, and run.py takes wait4's ru_maxrss beside it where that is the
process's own (processes.py: on Linux a child inherits its parent's high-water mark at fork
and keeps it across exec, so ru_maxrss alone would report at least the orchestrator's size).
"""

from __future__ import annotations

import threading
import time
from typing import Any

import psutil

_ProcKey = tuple[int, float]  # (pid, create_time): a pid reused later is a different process


class ProcessTreeSampler:
    """Samples a process and all its descendants every `interval_s` in a daemon thread."""

    def __init__(self, pid: int, interval_s: float = 0.5) -> None:
        if interval_s <= 0:
            raise ValueError("interval_s must be > 0")
        self.pid = pid
        self.interval_s = interval_s
        self._cpu_seen: dict[_ProcKey, float] = {}
        self._peak_rss = 0
        self._hwm_seen: dict[_ProcKey, int] = {}
        self._series: list[list[float]] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = 0.0
        self._last_t = 0.0
        self._last_cpu = 0.0
        self._lock = threading.Lock()

    def start(self) -> ProcessTreeSampler:
        self._t0 = time.monotonic()
        self._last_t = self._t0
        self._sample()
        self._thread = threading.Thread(target=self._loop, name=f"sampler-{self.pid}", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> dict[str, Any]:
        """Stops sampling (one last sample first) and returns the totals."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._sample()
        with self._lock:
            return {
                "cpu_seconds": round(sum(self._cpu_seen.values()), 3),
                "peak_rss_bytes": int(max(self._peak_rss, sum(self._hwm_seen.values()))),
                "cpu_percent": [list(p) for p in self._series],
            }

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._sample()

    def _tree(self) -> list[psutil.Process]:
        try:
            root = psutil.Process(self.pid)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            return []
        try:
            children = root.children(recursive=True)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            children = []
        return [root, *children]

    def _sample(self) -> None:
        rss_total = 0
        with self._lock:
            for proc in self._tree():
                try:
                    with proc.oneshot():
                        key = (proc.pid, proc.create_time())
                        times = proc.cpu_times()
                        rss = proc.memory_info().rss
                except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
                    continue
                cpu = float(times.user + times.system)
                # Never go backwards (a zombie may report 0).
                self._cpu_seen[key] = max(cpu, self._cpu_seen.get(key, 0.0))
                self._hwm_seen[key] = max(
                    _high_water_mark(proc.pid) or rss, self._hwm_seen.get(key, 0)
                )
                rss_total += rss
            self._peak_rss = max(self._peak_rss, rss_total)
            now = time.monotonic()
            cpu_total = sum(self._cpu_seen.values())
            dt = now - self._last_t
            if dt >= 1e-3:
                pct = 100.0 * (cpu_total - self._last_cpu) / dt
                self._series.append([round(now - self._t0, 3), round(max(pct, 0.0), 1)])
                self._last_t = now
                self._last_cpu = cpu_total


def _high_water_mark(pid: int) -> int | None:
    """Peak resident set size of `pid` since its exec, in bytes (Linux), else None."""
    try:
        with open(f"/proc/{pid}/status", "rb") as fh:
            for line in fh:
                if line.startswith(b"VmHWM:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def machine_info() -> dict[str, Any]:
    """Where the benchmark ran: results from different machines are not comparable."""
    import os
    import platform

    info: dict[str, Any] = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "hostname": platform.node(),
        "cpu_count": os.cpu_count(),
        "cpu_count_physical": psutil.cpu_count(logical=False),
        "memory_bytes": psutil.virtual_memory().total,
        "cpu_model": _cpu_model(),
    }
    try:
        info["cpu_affinity"] = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        pass
    return info


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None
