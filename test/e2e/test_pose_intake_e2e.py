"""The pose intake's two sources (nodes/pose_intake.py), through real node processes: the recorder
subscribed to a PoseStamped output (what a user running it by hand gets; a benchmark run reads
the player's stream instead), and the standalone evaluator on that output and on a TUM stream
(--poses-from). This file's ROS_DOMAIN_ID is 44."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from slam_bench import protocol
from slam_bench.datasets.tum import pose_line
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN = 44
REPO = Path(__file__).resolve().parents[2]
N_POSES = 40


def _node(module: str, *args: str) -> subprocess.Popen:
    env = {
        **os.environ,
        "ROS_DOMAIN_ID": str(DOMAIN),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "PYTHONPATH": str(REPO),
    }
    return subprocess.Popen(
        [sys.executable, "-m", f"slam_bench.nodes.{module}", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )


def _stop(proc: subprocess.Popen) -> tuple[int, str]:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        out = proc.communicate(timeout=30)[0]
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out = proc.communicate()[0]
    return proc.returncode, out


def _pose(k: int) -> tuple[int, float, float, float]:
    """Pose k of the test's path: (stamp ns, x, y, yaw)."""
    return 1_000_000_000 + k * 50_000_000, 0.1 * k, 0.02 * k * k, 0.03 * k


class _Probe:
    """A node in this process (own context): publishes poses, watches ready and live topics."""

    def __init__(self) -> None:
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Int64, String

        from slam_bench.nodes import qos

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=DOMAIN)
        self.node = rclpy.create_node("pose_intake_probe", context=self.ctx)
        self.ready: set[str] = set()
        self.scans: list[int] = []
        for role in ("recorder", "evaluator"):
            self.node.create_subscription(
                String,
                protocol.ready_topic(role),
                lambda _m, role=role: self.ready.add(role),  # type: ignore[misc]
                qos.latched_qos(),
            )
        self.node.create_subscription(
            Int64,
            "/slam_bench/scans_processed",
            lambda m: self.scans.append(m.data),  # type: ignore[attr-defined]
            qos.latched_qos(),
        )
        self.pub = self.node.create_publisher(PoseStamped, "/pose", 100)
        self.msg_type = PoseStamped
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def spin_until(self, done, timeout_s: float = 60.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if done():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return bool(done())

    def publish_path(self) -> None:
        from slam_bench.core.geometry import yaw_to_quaternion

        for k in range(N_POSES):
            ns, x, y, yaw = _pose(k)
            msg = self.msg_type()
            msg.header.frame_id = "map"
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            msg.pose.position.x, msg.pose.position.y = x, y
            msg.pose.orientation.z, msg.pose.orientation.w = yaw_to_quaternion(yaw)
            self.pub.publish(msg)
            self.executor.spin_once(timeout_sec=0.005)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _expected() -> np.ndarray:
    return np.array([[ns / 1e9, x, y] for ns, x, y, _ in map(_pose, range(N_POSES))])


def test_recorder_and_evaluator_take_the_pose_output_and_a_stream(tmp_path: Path) -> None:
    stream = tmp_path / "stream.tum"
    stream.write_text("")
    rec_dir, live_dir, tail_dir = tmp_path / "rec", tmp_path / "live", tmp_path / "tail"
    common = ["--pose-type", "PoseStamped", "--pose-topic", "/pose", "--period", "0.2"]
    probe = _Probe()
    procs = {
        "recorder": _node("recorder", "--output-dir", str(rec_dir), *common),
        "evaluator": _node("evaluator", "--output-dir", str(live_dir), "--no-final", *common),
    }
    try:
        assert probe.spin_until(lambda: probe.ready >= {"recorder", "evaluator"}), probe.ready
        probe.publish_path()
        assert probe.spin_until(lambda: N_POSES in probe.scans), probe.scans
        results = {name: _stop(proc) for name, proc in procs.items()}
        # the evaluator again, now following a TUM stream that grows while it runs
        procs["tail"] = _node(
            "evaluator",
            "--output-dir",
            str(tail_dir),
            "--no-final",
            "--poses-from",
            str(stream),
            "--period",
            "0.2",
        )
        probe.scans.clear()
        with stream.open("a", encoding="utf-8") as fh:
            for k in range(N_POSES):
                fh.write(pose_line(*_pose(k)))
                fh.flush()
                probe.spin_until(lambda: False, timeout_s=0.01)
        assert probe.spin_until(lambda: N_POSES in probe.scans), probe.scans
        results["tail"] = _stop(procs["tail"])
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
        probe.close()
    for name, (code, out) in results.items():
        assert code == 0, f"{name}: {out[-2000:]}"
    # the recorder: every pose in trajectory.tum and in the partial stream, and counted
    est = np.loadtxt(rec_dir / layout.TRAJECTORY, ndmin=2)
    assert np.allclose(est[:, :3], _expected(), atol=1e-9)
    partial = np.loadtxt(rec_dir / layout.LOGS_DIR / protocol.RECORDER_PARTIAL_TRAJECTORY, ndmin=2)
    assert np.allclose(partial, est, atol=1e-9)
    state = json.loads((rec_dir / layout.LOGS_DIR / protocol.RECORDER_STATE).read_text())
    assert (state["poses"], state["trajectory_poses"], state["done"]) == (N_POSES, N_POSES, True)


def test_recorder_on_a_stream_is_ready_once_the_slams_map_is_matched(tmp_path: Path) -> None:
    """With --poses-from nothing else held the recorder's "ready" back, so a player could start
    before its /map subscription matched and the maps sent until then were lost (but the last
    the SLAM keeps). Now: no "ready" before the SLAM is up (its /scan subscriber), and after
    it, two maps sent back to back at once are both stored."""
    from nav_msgs.msg import OccupancyGrid
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Int64

    from slam_bench.nodes import qos

    stream = tmp_path / "stream.tum"
    stream.write_text("")
    rec_dir = tmp_path / "rec"
    probe = _Probe()
    rec = _node(
        "recorder",
        "--output-dir",
        str(rec_dir),
        "--pose-type",
        "PoseStamped",
        "--pose-topic",
        "/pose",
        "--poses-from",
        str(stream),
    )
    written: list[int] = []
    try:
        probe.node.create_subscription(
            Int64,
            protocol.MAPS_WRITTEN_TOPIC,
            lambda m: written.append(m.data),  # type: ignore[attr-defined]
            qos.latched_qos(),
        )
        assert not probe.spin_until(lambda: "recorder" in probe.ready, timeout_s=3.0), (
            "ready before any SLAM is up"
        )
        # the SLAM: /map publisher first, then its /scan subscriber, as the built-ins do
        map_pub = probe.node.create_publisher(OccupancyGrid, protocol.Topics.MAP, qos.map_qos())
        probe.node.create_subscription(
            LaserScan, protocol.Topics.SCAN, lambda _m: None, qos.sensor_qos()
        )
        assert probe.spin_until(lambda: "recorder" in probe.ready, timeout_s=30.0)
        for sec in (1, 2):
            msg = OccupancyGrid()
            msg.header.frame_id = "map"
            msg.header.stamp.sec = sec
            msg.info.resolution, msg.info.width, msg.info.height = 0.05, 4, 3
            msg.data = [0, 100, -1, 50] * 3
            map_pub.publish(msg)
        assert probe.spin_until(lambda: 2_000_000_000 in written, timeout_s=30.0), written
        code, out = _stop(rec)
    finally:
        if rec.poll() is None:
            os.killpg(rec.pid, signal.SIGKILL)
        probe.close()
    assert code == 0, out[-2000:]
    lines = (rec_dir / layout.LOGS_DIR / layout.MAP_UPDATES_LOG).read_text().splitlines()[1:]
    assert [float(line.split("\t")[1]) for line in lines] == [1.0, 2.0]
