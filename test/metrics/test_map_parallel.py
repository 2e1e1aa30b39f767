"""metrics/maps/parallel.py: the parts cover the range once, in order; the caller runs the first."""

from __future__ import annotations

import threading

import pytest

from slam_bench.metrics.maps import parallel


@pytest.mark.parametrize(
    "n, max_parts, cpus", [(0, 4, 2), (1, 4, 2), (7, 4, 2), (100, 4, 8), (100, 1, 8), (3, 8, 8)]
)
def test_parts_cover_the_range_in_order(n: int, max_parts: int, cpus: int, monkeypatch) -> None:
    monkeypatch.setattr(parallel.os, "cpu_count", lambda: cpus)
    caller = threading.get_ident()
    got = parallel.in_parts(lambda a, b: (a, b, threading.get_ident()), n, max_parts)
    assert len(got) == max(1, min(cpus, max_parts, n))
    assert got[0][0] == 0 and got[-1][1] == n
    assert all(x[1] == y[0] for x, y in zip(got, got[1:]))
    assert got[0][2] == caller
