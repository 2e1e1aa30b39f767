"""Process-tree sampling (CPU time, peak memory, CPU load) of a real process tree."""

from __future__ import annotations

import subprocess
import sys

import pytest

from slam_bench.orchestration.resources import ProcessTreeSampler

pytestmark = pytest.mark.e2e


def test_process_tree_sampler_counts_children_that_exited() -> None:
    """A parent that sleeps while a child burns ~1 s CPU and allocates 60 MB, then exits."""
    child = (
        "import time\nt = time.process_time()\n"
        "while time.process_time() - t < 1.0: pass\n"
        "b = bytearray(60_000_000)\nb[::4096] = b'x' * len(b[::4096])\ntime.sleep(0.6)\n"
    )
    parent = (
        f"import subprocess, sys, time; subprocess.run([sys.executable, '-c', {child!r}]);"
        " time.sleep(0.8)"
    )
    proc = subprocess.Popen([sys.executable, "-c", parent])
    sampler = ProcessTreeSampler(proc.pid, interval_s=0.1).start()
    proc.wait()
    stats = sampler.stop()
    assert 0.9 <= stats["cpu_seconds"] <= 3.0  # 1 s of work + two interpreter start-ups
    assert stats["peak_rss_bytes"] > 60_000_000
    series = stats["cpu_percent"]
    assert len(series) >= 10 and max(p for _, p in series) > 20  # a busy child, even when shared
    assert all(t2 > t1 for (t1, _), (t2, _) in zip(series, series[1:]))
