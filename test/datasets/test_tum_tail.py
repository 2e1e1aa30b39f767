"""TumTail follows a stream of (composed) poses, complete lines only, into a PoseLog."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from slam_bench.core.pose_log import PoseLog
from slam_bench.datasets.tum_tail import TumTail


def test_tum_tail_reads_complete_lines_only(tmp_path: Path) -> None:
    path = tmp_path / "stream.tum"
    tail = TumTail(path)
    assert tail.poll() == 0  # not created yet
    with open(path, "w") as fh:
        fh.write(f"1.5 1.0 2.0 0 0 0 {math.sin(0.2)!r} {math.cos(0.2)!r}\n2.5 3.0")
        fh.flush()
        assert tail.poll() == 1 and len(tail.poses) == 1
        first = tail.poses.trajectory()
        assert first.stamps.tolist() == [1.5] and first.xy.tolist() == [[1.0, 2.0]]
        assert first.yaw.tolist() == pytest.approx([0.4])
        fh.write(" 4.0 0 0 0 0.0 1.0\n")
    assert tail.poll() == 1 and tail.poses.last_stamp == 2.5
    assert tail.poses.trajectory().xy[1].tolist() == [3.0, 4.0]
    assert len(first) == 1  # a trajectory taken earlier is a copy, not a view
    assert tail.poll() == 0


def test_pose_log_grows_and_copies_out() -> None:
    log = PoseLog()
    assert len(log) == 0 and log.last_stamp is None and len(log.trajectory()) == 0
    for k in range(1000):
        log.append(0.1 * k, float(k), -float(k), 0.001 * k)
    traj = log.trajectory()
    assert len(log) == 1000 and log.last_stamp == pytest.approx(99.9)
    np.testing.assert_array_equal(traj.xy[:, 0], np.arange(1000.0))
    np.testing.assert_array_equal(traj.xy[:, 1], -np.arange(1000.0))
    np.testing.assert_allclose(traj.yaw, 0.001 * np.arange(1000))
    log.append(100.0, 0.0, 0.0, 0.0)  # growing after a copy leaves the copy alone
    assert len(traj) == 1000 and len(log) == 1001
