"""A built-in SLAM node counts the scans and odometry it received and, when the player
announces the end, publishes the counts (latched, protocol.SLAM_INPUT_TOPIC) and says a
shortfall in its log: here a test node plays the player over real DDS (domain 171), sends 3
scans and 4 odometry messages, and announces 5 and 4; odom_slam subscribes best effort, as in
a lockstep benchmark run, so it also waits for the publishers before subscribing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from slam_bench import protocol
from slam_bench.orchestration.builtins import builtin_command

pytestmark = pytest.mark.e2e

DOMAIN = 171  # this file's ROS_DOMAIN_ID
REPO = Path(__file__).resolve().parents[2]


def _spin_until(executor, done, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return done()


def test_counts_and_shortfall_are_published(tmp_path: Path) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    from slam_bench.nodes import cdr, qos

    params = tmp_path / "params.yaml"
    params.write_text(
        "odom_slam:\n  ros__parameters:\n    input_reliability: best_effort\n"
        "    odom_wait_s: 0.2\n    warmup: false\n"
    )
    env = {
        **os.environ,
        "ROS_DOMAIN_ID": str(DOMAIN),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "PYTHONPATH": str(REPO),
    }
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    node = rclpy.create_node("fake_player", context=ctx)
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan

    scans = node.create_publisher(LaserScan, protocol.Topics.SCAN, qos.sensor_qos())
    odom = node.create_publisher(Odometry, protocol.Topics.ODOM, qos.sensor_qos())
    status = node.create_publisher(String, protocol.PLAYER_STATUS_TOPIC, qos.latched_qos())
    got: list[dict] = []
    node.create_subscription(
        String,
        protocol.SLAM_INPUT_TOPIC,
        lambda m: got.append(json.loads(m.data)),  # type: ignore[attr-defined]
        qos.latched_qos(),
    )
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    proc = subprocess.Popen(
        [*builtin_command("odom_slam"), "--ros-args", "--params-file", str(params)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        assert _spin_until(
            executor,
            lambda: scans.get_subscription_count() > 0 and odom.get_subscription_count() > 0,
            30.0,
        ), "no subscriber"
        _spin_until(executor, lambda: False, 0.5)  # the node's side of discovery
        t0 = 1_000_000_000_000
        for k in range(4):
            odom.publish(cdr.odometry(t0 + k * 50_000_000, "odom", "base_link", 0.1 * k, 0.0, 0.0))
        for k in range(3):
            scans.publish(
                cdr.laser_scan(
                    t0 + k * 50_000_000 + 1,
                    "laser",
                    -1.0,
                    1.0,
                    0.5,
                    0.1,
                    10.0,
                    np.array([1.0, 2.0, 3.0, 4.0, 5.0], np.float32),
                )
            )
        _spin_until(executor, lambda: False, 0.5)
        status.publish(
            String(
                data=json.dumps(
                    {
                        "state": protocol.PlayerState.FINISHED,
                        "scans_published": 5,
                        "odom_published": 4,
                        "last_clock": 1000.2,
                    }
                )
            )
        )
        assert _spin_until(executor, lambda: bool(got), 20.0), "no input counts published"
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            out = proc.communicate(timeout=10)[0].decode(errors="replace")
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out = proc.communicate()[0].decode(errors="replace")
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert got[-1] == {"scans_received": 3, "odom_received": 4, "reliability": "best_effort"}
    assert "received 3 of the 5 scans the player sent (so far)" in out, out
