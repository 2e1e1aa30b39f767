"""The player's playback window and rate, on a real player process (domain 85) replaying a
CARMEN log whose stamps go back: --start-offset and --duration cut the log in log order, the
odometry just before the window goes out first, and --rate is never exceeded."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from backwards_log import stamps, write_clf

from slam_bench.core import wire
from slam_bench.core.types import LaserScan, OdomSample
from slam_bench.datasets.open import open_sequence

DOMAIN = 85
START_OFFSET_S, DURATION_S, RATE = 3.0, 6.0, 2.0


@pytest.fixture(scope="module")
def played(tmp_path_factory: pytest.TempPathFactory):
    """(the log, what a subscriber got on /scan and /odom, the player's statistics)."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import LaserScan as LaserScanMsg

    from slam_bench.nodes import qos

    folder = tmp_path_factory.mktemp("window")
    log = write_clf(folder / "backwards.clf")
    stats_path = folder / "player.stats.json"
    env = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    node = rclpy.create_node("player_window_test", context=ctx)
    got: dict[str, list[int]] = {"scan": [], "odom": []}
    stamp_ns = lambda m: m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec  # noqa: E731
    node.create_subscription(LaserScanMsg, "/scan", lambda m: got["scan"].append(stamp_ns(m)),
                             qos.sensor_qos())
    node.create_subscription(Odometry, "/odom", lambda m: got["odom"].append(stamp_ns(m)),
                             qos.sensor_qos())
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    proc = subprocess.Popen(
        [sys.executable, "-m", "slam_bench.nodes.player", "--sequence", str(log),
         "--rate", str(RATE), "--start-offset", str(START_OFFSET_S), "--duration", str(DURATION_S),
         "--soft-wait", "1", "--startup-timeout", "60", "--stall-timeout-sim", "1000",
         "--stats-out", str(stats_path)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:  # what is still in flight
            executor.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
        out = proc.communicate()[0].decode(errors="replace")
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert proc.returncode == 0, out
    return list(open_sequence(log).events()), got, json.loads(stats_path.read_text())


def _window(events: list) -> tuple[list, OdomSample | None]:
    """The events the window holds, in log order, and the odometry just before it opens."""
    start = events[0].stamp + START_OFFSET_S
    inside, before = [], None
    for ev in events:
        if not inside and ev.stamp < start:
            before = ev if isinstance(ev, OdomSample) else before
            continue
        if ev.stamp > start + DURATION_S:
            break
        inside.append(ev)
    return inside, before


def test_window_is_cut_in_log_order(played) -> None:
    events, got, stats = played
    inside, _ = _window(events)
    want = [wire.stamp_to_ns(e.stamp) for e in inside if isinstance(e, LaserScan)]
    assert got["scan"] == want  # every scan of the window, in log order, nothing else
    assert stats["scans_published"] == len(want) and stats["state"] == "finished"
    assert any(b < a for a, b in zip(want, want[1:])), "the window should hold steps back"
    assert 0 < len(want) < sum(isinstance(e, LaserScan) for e in events)


def test_odometry_before_the_window_goes_first(played) -> None:
    events, got, _ = played
    inside, before = _window(events)
    assert before is not None
    want = [wire.stamp_to_ns(before.stamp)] + [
        wire.stamp_to_ns(e.stamp) for e in inside if isinstance(e, OdomSample)]
    assert got["odom"] == want


def test_rate_is_never_exceeded(played) -> None:
    """Sim time advances at most RATE times as fast as wall time (slower only when loaded)."""
    _, _, stats = played
    assert stats["sequence_duration_s"] > 0.9 * DURATION_S
    assert stats["playback_wall_s"] >= stats["sequence_duration_s"] / RATE * 0.95
    assert stats["real_time_factor"] <= RATE * 1.05


def test_the_log_really_steps_back() -> None:
    s = stamps()
    assert sum(b < a for a, b in zip(s, s[1:])) >= 20
