"""Run a real player process and record what it publishes, for the player's own tests: a
subscriber node in this process (its own rclpy context, the given domain, loopback discovery)
spins until the player exits, then a second more for what is still in flight."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]


def play_and_listen(
    player_args: list[str],
    domain: int,
    topics: dict[str, tuple[str, type, Any]],
    timeout_s: float = 90.0,
) -> dict[str, list]:
    """{key: messages received} for topics {key: (topic, message type, QoS)}; the player runs
    with `player_args` and must exit 0 within timeout_s (else AssertionError with its output)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    env = {
        **os.environ,
        "ROS_DOMAIN_ID": str(domain),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "PYTHONPATH": str(REPO),
    }
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node(f"player_probe_{domain}", context=ctx)
    got: dict[str, list] = {key: [] for key in topics}
    for key, (topic, msg_type, qos) in topics.items():
        node.create_subscription(msg_type, topic, got[key].append, qos)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    proc = subprocess.Popen(
        [sys.executable, "-m", "slam_bench.nodes.player", *player_args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + timeout_s
        while proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:  # what is still in flight
            executor.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        out = proc.communicate()[0].decode(errors="replace")
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert proc.returncode == 0, out
    return got
