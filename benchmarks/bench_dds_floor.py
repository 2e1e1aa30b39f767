"""What does one lockstep scan cost the player in DDS alone? The floor under the harness's CPU.

    python benchmarks/bench_dds_floor.py [--trips 3000] [--delays-ms 0,5]
        [--executors events,single,waitset]

A child process plays the SLAM: it answers each pose on /ping with one on /pong, after
--delays-ms (0: at once; 5: about tiny_slam's time per scan, so the waiting core goes idle as
in a real run). This process plays the player: per trip it publishes what the player publishes
per scan (a 1,040-beam LaserScan, 1.25 Odometry messages on average, the ping) and waits for
the pong, with rclpy's EventsExecutor (what the harness's nodes use), its
SingleThreadedExecutor, or a WaitSet built by hand on the one subscription. It prints the CPU
(all threads of this process) and the wall time per trip. Both processes get the run's own
environment (orchestration/child_env.py: the loopback-only Fast DDS profile), so the figure
is the transport a benchmark run uses; --profile tries another (e.g. with shared memory).
ROS_DOMAIN_ID: SLAM_BENCH_DOMAIN_BASE (default 21).

Why: session 8's profile of the player found 0.8 ms/scan against ~0.1 ms/scan of its own
Python; this says how much of the rest any change above DDS can reach.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

BEAMS = 1040
EXTRA_ODOM_EVERY = 4  # one more odometry message every 4th trip: 1.25 a scan, as the bag has


def _echo(delay_s: float, seconds: float) -> None:
    """The SLAM's part (child process): /ping -> (delay) -> /pong, raw bytes."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import LaserScan

    from slam_bench.nodes import qos

    rclpy.init()
    node = rclpy.create_node("dds_floor_echo", start_parameter_services=False)
    pub = node.create_publisher(PoseStamped, "/pong", qos.sensor_qos())

    def answer(raw: bytes) -> None:
        if delay_s:
            time.sleep(delay_s)
        pub.publish(raw)

    node.create_subscription(PoseStamped, "/ping", answer, qos.sensor_qos(), raw=True)
    node.create_subscription(LaserScan, "/scan", lambda _r: None, qos.sensor_qos(), raw=True)
    node.create_subscription(Odometry, "/odom", lambda _r: None, qos.sensor_qos(), raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:  # the SIGTERM that ends it
        pass


def _waiter(kind: str, node: Any) -> Any:
    """A function that handles what has arrived, waiting at most 0.1 s."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        ex = EventsExecutor()
        ex.add_node(node)
        return lambda: ex.spin_once(timeout_sec=0.1)
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        ex = SingleThreadedExecutor()
        ex.add_node(node)
        return lambda: ex.spin_once(timeout_sec=0.1)
    from rclpy.impl.implementation_singleton import rclpy_implementation as impl

    subs = list(node.subscriptions)
    ws = impl.WaitSet(len(subs), 0, 0, 0, 0, 0, node.context.handle)

    def wait() -> None:
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        ws.wait(100_000_000)
        ready = ws.get_ready_entities("subscription")
        for s in subs:
            if s.handle.pointer in ready:
                taken = s.handle.take_message(s.msg_type, True)
                if taken is not None:
                    s.callback(taken[0])

    return wait


def _pinger(kind: str, trips: int) -> tuple[float, float]:
    """The player's part: CPU ms and wall ms per trip."""
    import numpy as np
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import LaserScan

    from slam_bench.nodes import cdr, qos

    rclpy.init()
    node = rclpy.create_node("dds_floor_player", start_parameter_services=False)
    ping = node.create_publisher(PoseStamped, "/ping", qos.sensor_qos())
    scan = node.create_publisher(LaserScan, "/scan", qos.sensor_qos())
    odom = node.create_publisher(Odometry, "/odom", qos.sensor_qos())
    got = [0]

    def on_pong(_raw: bytes) -> None:
        got[0] += 1

    pong = node.create_subscription(PoseStamped, "/pong", on_pong, qos.sensor_qos(), raw=True)
    wait = _waiter(kind, node)
    deadline = time.monotonic() + 30
    while (
        ping.get_subscription_count() < 1
        or pong.get_publisher_count() < 1
        or scan.get_subscription_count() < 1
    ) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)  # the echo's side of discovery
    raw_ping = serialize_message(PoseStamped())
    raw_scan = cdr.laser_scan(
        1, "laser", -2.27, 2.27, 4.54 / BEAMS, 0.1, 30.0, np.ones(BEAMS, np.float32)
    )
    raw_odom = cdr.odometry(1, "odom", "base_link", 1.0, 2.0, 0.3)
    c0, w0 = time.process_time(), time.monotonic()
    for i in range(trips):
        want = got[0] + 1
        odom.publish(raw_odom)
        if i % EXTRA_ODOM_EVERY == 0:
            odom.publish(raw_odom)
        scan.publish(raw_scan)
        ping.publish(raw_ping)
        give_up = time.monotonic() + 2.0
        while got[0] < want and time.monotonic() < give_up:
            wait()
    cpu, wall = time.process_time() - c0, time.monotonic() - w0
    node.destroy_node()
    rclpy.shutdown()
    if got[0] < trips:
        raise SystemExit(f"{kind}: {trips - got[0]} of {trips} answers never came")
    return 1e3 * cpu / trips, 1e3 * wall / trips


def _env(domain: int, folder: Path, profile: Path | None) -> dict[str, str]:
    """A run's environment; with `profile`, that Fast DDS profile instead of the harness's."""
    from slam_bench.orchestration.child_env import PROFILE_ENV, child_env

    env = child_env(os.environ, domain_id=domain, profile_dir=folder)
    if profile is not None:
        env[PROFILE_ENV] = str(profile.resolve())
    return env


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trips", type=int, default=3000)
    p.add_argument("--delays-ms", default="0,5", help="the echo's time per answer")
    p.add_argument("--executors", default="events,single,waitset")
    p.add_argument(
        "--profile",
        type=Path,
        default=None,
        help="a Fast DDS XML profile to try instead of the harness's (transports)",
    )
    p.add_argument("--role", default="main", help=argparse.SUPPRESS)
    p.add_argument("--kind", default="events", help=argparse.SUPPRESS)
    p.add_argument("--delay", type=float, default=0.0, help=argparse.SUPPRESS)
    p.add_argument("--seconds", type=float, default=0.0, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.role == "echo":
        _echo(args.delay, args.seconds)
        return 0
    if args.role == "pinger":
        cpu, wall = _pinger(args.kind, args.trips)
        print(f"{cpu:.4f} {wall:.4f}")
        return 0
    domain = int(os.environ.get("SLAM_BENCH_DOMAIN_BASE", "21"))
    me = [sys.executable, __file__]
    print(f"{'echo delay':>10s} {'executor':>9s} {'CPU ms/trip':>12s} {'wall ms/trip':>13s}")
    with tempfile.TemporaryDirectory(prefix="bench_dds_floor.") as tmp:
        env = _env(domain, Path(tmp), args.profile)
        for delay_ms in (float(d) for d in args.delays_ms.split(",")):
            for kind in args.executors.split(","):
                budget = 30 + args.trips * (delay_ms / 1e3 + 0.005) * 2
                echo = subprocess.Popen(
                    [
                        *me,
                        "--role",
                        "echo",
                        "--delay",
                        str(delay_ms / 1e3),
                        "--seconds",
                        str(budget),
                    ],
                    env=env,
                    start_new_session=True,
                )
                try:
                    out = subprocess.run(
                        [*me, "--role", "pinger", "--kind", kind, "--trips", str(args.trips)],
                        env=env,
                        check=True,
                        text=True,
                        capture_output=True,
                        timeout=budget,
                    ).stdout.split()
                finally:
                    os.killpg(echo.pid, signal.SIGTERM)
                    echo.wait(timeout=10)
                cpu, wall = (float(v) for v in out[-2:])
                print(f"{delay_ms:>8.0f} ms {kind:>9s} {cpu:>12.3f} {wall:>13.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
