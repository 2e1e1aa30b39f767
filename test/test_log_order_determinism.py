"""A log whose stamps go back in time (like intel-raw-part), through the harness with real ROS
processes in lockstep: every scan must be processed with the odometry the log pairs with it
(the ODOM line before its FLASER line, same stamp), whatever order /scan and /odom reach the
SLAM node in. Two hector_slam runs give the same trajectory.tum, equal to the core run offline
in log order; odom_slam's trajectory is exactly the paired odometry."""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from backwards_log import N_SCANS, write_clf
from backwards_log import stamps as _stamps

from slam_bench.core.types import LaserScan, OdomSample, Pose2D
from slam_bench.core.wire import as_received
from slam_bench.datasets.open import open_sequence
from slam_bench.orchestration.builtins import builtin_command
from slam_bench.orchestration.run import execute_run
from slam_bench.orchestration.run_spec import (
    AlgorithmSpec,
    Limits,
    RunSpec,
    SequenceSpec,
)
from slam_bench.results import layout
from slam_bench.slam.odom_pairing import OdomBuffer, pair_in_log_order

DOMAINS = {("hector_slam", 1): 46, ("hector_slam", 2): 47, ("odom_slam", 1): 48}  # this file's
LIMITS = Limits(startup_timeout_s=60, stall_timeout_sim_s=20, wall_timeout_s=240, final_map_grace_s=5)
# A map after every scan: the node then works on after publishing a scan's pose, so the next
# scan and the odometry sent before it often reach it together (the case that went wrong).
# odom_wait_s: a scan is processed without its paired odometry only after the odometry stream
# has been quiet this long; a loaded CI machine can pause a process for half a second.
PARAMETERS = {"map_publish_period_s": 0.0, "odom_wait_s": 3.0}


@pytest.fixture(scope="module")
def clf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    stamps = _stamps()
    assert len(set(stamps)) == len(stamps)
    assert sum(b < a for a, b in itertools.pairwise(stamps)) >= 20  # many steps back in time
    return write_clf(tmp_path_factory.mktemp("clf") / "backwards.clf")


@pytest.fixture(scope="module")
def runs(clf: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("results")
    results = {}
    for (algorithm, k), domain in DOMAINS.items():
        spec = RunSpec(
            sequence=SequenceSpec(name="backwards", path=str(clf)),
            algorithm=AlgorithmSpec(name=algorithm, command=builtin_command(algorithm),
                                    parameters=PARAMETERS),
            iteration=k, output_dir=str(out / algorithm / f"run-{k}"), domain_id=domain,
            rate=0.0, limits=LIMITS)
        results[(algorithm, k)] = execute_run(spec)
    return results


def _trajectory(result) -> np.ndarray:
    """TUM rows as (t, x, y, yaw), in file order."""
    a = np.loadtxt(Path(result.dir) / layout.TRAJECTORY, ndmin=2)
    return np.column_stack([a[:, 0], a[:, 1], a[:, 2], 2.0 * np.arctan2(a[:, 6], a[:, 7])])


def _offline(clf: Path, algorithm: str) -> np.ndarray:
    """The core fed offline, as the benchmarks feed it: the log's events as the node receives
    them (core/wire.py: float32 scan fields, yaw through a quaternion, stamps through
    sec/nanosec), each scan with the odometry the node's pairing gives it."""
    seq = open_sequence(clf)
    core = None
    if algorithm == "hector_slam":
        from slam_bench.slam.hector_slam import HectorSlam

        lp = seq.laser_pose
        core = HectorSlam(laser_pose=[lp.x, lp.y, lp.yaw])
    rows = []
    for scan, odom in pair_in_log_order(as_received(seq.events())):
        assert odom is not None
        p = core.process(scan, odom) if core is not None else odom
        rows.append((scan.stamp, p.x, p.y, p.yaw))
    return np.array(rows)


def _assert_same_poses(est: np.ndarray, ref: np.ndarray, tol: float) -> None:
    assert est.shape == ref.shape, (est.shape, ref.shape)
    assert np.abs(est[:, 0] - ref[:, 0]).max() < 1e-6  # same scans, in log order
    assert np.abs(est[:, 1:3] - ref[:, 1:3]).max() < tol
    dyaw = np.angle(np.exp(1j * (est[:, 3] - ref[:, 3])))
    assert np.abs(dyaw).max() < tol


def test_runs_ok(runs) -> None:
    for key, result in runs.items():
        assert result.status == layout.STATUS_OK, (key, result.reason)
        assert result.resources["scans_processed"] == N_SCANS, key


def test_two_hector_runs_give_the_same_trajectory(runs) -> None:
    a = (Path(runs[("hector_slam", 1)].dir) / layout.TRAJECTORY).read_bytes()
    b = (Path(runs[("hector_slam", 2)].dir) / layout.TRAJECTORY).read_bytes()
    assert a == b


def test_hector_equals_the_offline_core_in_log_order(runs, clf: Path) -> None:
    _assert_same_poses(_trajectory(runs[("hector_slam", 1)]), _offline(clf, "hector_slam"), 1e-6)


def test_odom_slam_is_the_paired_odometry(runs, clf: Path) -> None:
    """Not interpolated across a step back in time, not a neighbour by stamp from elsewhere."""
    _assert_same_poses(_trajectory(runs[("odom_slam", 1)]), _offline(clf, "odom_slam"), 1e-6)


# --- the node's odometry pairing alone (no processes) ----------------------------------------
def _buffer_pairs(events: list, arrival_seed: int) -> list:
    """Feed OdomBuffer as the node sees a lockstep replay: the odometry sent so far arrives in
    order but at random points relative to the scans (another topic)."""
    rnd = np.random.default_rng(arrival_seed)
    buf, queue, out = OdomBuffer(), [], []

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
    events = [("odom", 0.01 * k, Pose2D(0.01 * k, 0.0, 0.0)) for k in range(3)]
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
    assert buf.pair(0.55).x == pytest.approx(5.5)
    assert buf.pair(0.25).x == pytest.approx(2.5)  # late: by stamp, the cursor stays
    assert buf.pair(0.65).x == pytest.approx(6.5)


def test_offline_pairing_is_the_buffer_fed_in_log_order() -> None:
    """pair_in_log_order (benchmarks, offline checks) gives each scan the same odometry as the
    node's buffer whatever the arrival order; a scan after all odometry gets the buffer's fallback."""
    events, seq_events = [], []
    for k, t in enumerate(_stamps()):
        events += [("odom", t, Pose2D(0.1 * k, 0.0, 0.0)), ("scan", t, None)]
        seq_events += [OdomSample(t, 0.1 * k, 0.0, 0.0),
                       LaserScan(t, np.ones(4, np.float32), 0.0, 0.1, 0.1, 10.0)]
    stamps = _stamps()
    tail = max(stamps) + 1.0  # no odometry after it will come: the latest by stamp is held
    seq_events.append(LaserScan(tail, np.ones(4, np.float32), 0.0, 0.1, 0.1, 10.0))
    pairs = list(pair_in_log_order(seq_events))
    assert [s.stamp for s, _ in pairs] == [e.stamp for e in seq_events if isinstance(e, LaserScan)]
    assert [o.x for _, o in pairs[:-1]] == [p.x for p in _buffer_pairs(events, 0)]
    assert pairs[-1][1].x == pytest.approx(0.1 * stamps.index(max(stamps)))


def test_offline_pairing_without_odometry_gives_none() -> None:
    scans = [LaserScan(0.1 * k, np.ones(4, np.float32), 0.0, 0.1, 0.1, 10.0) for k in range(250)]
    pairs = list(pair_in_log_order(scans))
    assert len(pairs) == 250 and all(o is None for _, o in pairs)
