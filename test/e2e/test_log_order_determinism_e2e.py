"""A log whose stamps go back in time (like intel-raw-part), through the harness with real ROS
processes in lockstep: every scan must be processed with the odometry the log pairs with it
(the ODOM line before its FLASER line, same stamp), whatever order /scan and /odom reach the
SLAM node in. Two hector_slam runs give the same trajectory.tum, equal to the core run offline
in log order; odom_slam's trajectory is exactly the paired odometry. The pairing alone, without
processes, is test_odom_pairing.py."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from backwards_log import N_SCANS, write_clf
from backwards_log import stamps as _stamps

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
from slam_bench.slam.odom_pairing import pair_in_log_order

pytestmark = pytest.mark.e2e

DOMAINS = {("hector_slam", 1): 46, ("hector_slam", 2): 47, ("odom_slam", 1): 48}  # this file's
LIMITS = Limits(
    startup_timeout_s=60, stall_timeout_sim_s=20, wall_timeout_s=240, final_map_grace_s=5
)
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
            algorithm=AlgorithmSpec(
                name=algorithm, command=builtin_command(algorithm), parameters=PARAMETERS
            ),
            iteration=k,
            output_dir=str(out / algorithm / f"run-{k}"),
            domain_id=domain,
            rate=0.0,
            limits=LIMITS,
        )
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
