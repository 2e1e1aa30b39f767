"""The node's odometry pairing alone (no processes): OdomBuffer as a lockstep replay feeds it,
on a log whose stamps go back in time (like intel-raw-part), and pair_in_log_order, the offline
pairing the benchmarks use, which must give each scan the same odometry."""

from __future__ import annotations

import numpy as np
import pytest
from backwards_log import N_SCANS
from backwards_log import stamps as _stamps

from slam_bench.core.types import LaserScan, OdomSample, Pose2D
from slam_bench.slam.odom_pairing import OdomBuffer, pair_in_log_order


def _buffer_pairs(events: list, arrival_seed: int) -> list:
    """Feed OdomBuffer as the node sees a lockstep replay: the odometry sent so far arrives in
    order but at random points relative to the scans (another topic)."""
    rnd = np.random.default_rng(arrival_seed)
    buf, out = OdomBuffer(), []
    queue: list[tuple[float, Pose2D]] = []

    def arrive(n: int) -> None:
        for t, pose in queue[:n]:
            buf.add(t, pose)
        del queue[:n]

    for kind, t, pose in events:
        if kind == "odom":
            queue.append((t, pose))
            continue
        arrive(int(rnd.integers(0, len(queue) + 1)))
        p = buf.pair(t)
        while p is None:
            assert queue, f"no odometry pairs with the scan at {t}"
            arrive(1)
            p = buf.pair(t)
        out.append(p)
    return out


def test_buffer_pairs_each_scan_with_its_own_odom_line_whatever_the_arrival() -> None:
    events = []
    for k, t in enumerate(_stamps()):
        events += [("odom", t, Pose2D(0.1 * k, 0.0, 0.0)), ("scan", t, None)]
    for seed in range(20):
        assert [p.x for p in _buffer_pairs(events, seed)] == [0.1 * k for k in range(N_SCANS)]


def test_buffer_interpolates_at_the_scan_stamp_on_monotonic_logs() -> None:
    """Odometry at 100 Hz, scans at 40 Hz between the samples: interpolation as before."""
    events: list[tuple[str, float, Pose2D | None]] = [
        ("odom", 0.01 * k, Pose2D(0.01 * k, 0.0, 0.0)) for k in range(3)
    ]
    for k in range(3, 200):
        events.append(("odom", 0.01 * k, Pose2D(0.01 * k, 0.0, 0.0)))
        if k % 5 == 0:  # the scan between two odometry samples, sent after the one before it
            events.append(("scan", 0.01 * k - 0.005, None))
    for seed in range(5):
        xs = [p.x for p in _buffer_pairs(events, seed)]
        want = [0.01 * k - 0.005 for k in range(5, 200, 5)]
        assert np.allclose(xs, want, atol=1e-12)


def test_buffer_late_scan_is_interpolated_by_stamp() -> None:
    """A scan stamped before odometry that goes on forward (not a step back of the whole log)."""
    buf = OdomBuffer()
    for k in range(10):
        buf.add(0.1 * k, Pose2D(float(k), 0.0, 0.0))
    xs = [getattr(buf.pair(t), "x", None) for t in (0.55, 0.25, 0.65)]  # 0.25 is late:
    assert xs == pytest.approx([5.5, 2.5, 6.5])  # paired by stamp, the cursor stays


def test_offline_pairing_is_the_buffer_fed_in_log_order() -> None:
    """pair_in_log_order (benchmarks, offline checks) gives each scan the same odometry as the
    node's buffer whatever the arrival order; a scan after all odometry gets the buffer's
    fallback."""
    events: list[tuple[str, float, Pose2D | None]] = []
    seq_events: list[LaserScan | OdomSample] = []
    for k, t in enumerate(_stamps()):
        events += [("odom", t, Pose2D(0.1 * k, 0.0, 0.0)), ("scan", t, None)]
        seq_events += [
            OdomSample(t, 0.1 * k, 0.0, 0.0),
            LaserScan(t, np.ones(4, np.float32), 0.0, 0.1, 0.1, 10.0),
        ]
    stamps = _stamps()
    tail = max(stamps) + 1.0  # no odometry after it will come: the latest by stamp is held
    seq_events.append(LaserScan(tail, np.ones(4, np.float32), 0.0, 0.1, 0.1, 10.0))
    pairs = list(pair_in_log_order(seq_events))
    assert [s.stamp for s, _ in pairs] == [e.stamp for e in seq_events if isinstance(e, LaserScan)]
    xs = [getattr(o, "x", None) for _, o in pairs]
    assert xs[:-1] == [p.x for p in _buffer_pairs(events, 0)]
    assert xs[-1] == pytest.approx(0.1 * stamps.index(max(stamps)))


def test_offline_pairing_without_odometry_gives_none() -> None:
    scans = [LaserScan(0.1 * k, np.ones(4, np.float32), 0.0, 0.1, 0.1, 10.0) for k in range(250)]
    pairs = list(pair_in_log_order(scans))
    assert len(pairs) == 250 and all(o is None for _, o in pairs)
