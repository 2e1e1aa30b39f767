"""The ROS 2 side of slam_bench's SLAM contract (docs/slam-contract.md) for the adapters of SLAMs
written elsewhere (adapters/mrpt, adapters/slam_constructor, ...): /scan and /odom in, one
PoseStamped per scan stamped with the scan's stamp and the map (reliable, transient local) out,
the final map when slam_bench's player says "finished", exit on SIGINT.

An adapter gives `run` a function that builds its SLAM from the node's parameters; the SLAM
answers `process` (one scan with the odometry at its stamp: the base pose in the map frame) and
`map` (OccupancyGrid fields). A SLAM that takes odometry as a stream and may answer a scan later
(Cartographer: its sensor collator holds a scan until the odometry after it has arrived) is a
`StreamingSlam`, run with `run(..., streaming=True)`: every odometry message and every scan goes
to it as it arrives, each call returns the poses of the scans it resolved, and at the end
`finish` resolves the rest and `final_trajectory` is published (nav_msgs/Path, reliable and
transient local) before the final map. Like the adapters, this module depends on rclpy, the standard
message packages and numpy, and on nothing of slam_bench: it is what a user writing an adapter
against the contract would write. A configuration problem is one line on stderr and exit code
2, before the node subscribes to anything (slam_bench records a failed run with that line).
"""

from __future__ import annotations

import bisect
import difflib
import importlib
import json
import math
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import numpy as np

ODOM_WAIT_S = 1.0  # longest a scan waits (wall time) for the odometry logged up to its stamp
# What slam_bench passes to every SLAM besides the config's own parameters, and what rclpy's Node
# declares itself.
HARNESS_PARAMETERS = ("laser_pose", "seed", "use_sim_time", "start_type_description_service")


class ConfigError(Exception):
    """A configuration problem, reported as one line."""


class Slam(Protocol):
    """What `run` needs of an adapter's SLAM."""

    def process(
        self,
        t: float,
        ranges: np.ndarray,
        scan: Any,
        laser_pose: list[float],
        odom: tuple[float, float, float] | None,
    ) -> tuple[float, float, float]:
        """One scan (a sensor_msgs/LaserScan, its ranges as float32) at stamp `t`, with the base's
        odometry pose at `t` (None without odometry): the base pose in the map frame."""
        ...

    def map(self) -> dict[str, Any] | None:
        """resolution, origin_x, origin_y and data (int8, rows from the bottom), or None."""
        ...


class BridgeSlam:
    """A pybind11 bridge's SLAM behind the `Slam` interface. The bridges take the scan's
    geometry as plain numbers (ranges, angle_min, angle_increment, range_min, range_max,
    laser_pose), some with the scan's stamp before them (`stamp`), some with the odometry pose
    after them (`odometry`): one wrapper for all, instead of one class per adapter."""

    def __init__(self, slam: Any, *, stamp: bool, odometry: bool) -> None:
        self.slam = slam
        self.stamp = stamp
        self.odometry = odometry

    def process(
        self,
        t: float,
        ranges: np.ndarray,
        scan: Any,
        laser_pose: list[float],
        odom: tuple[float, float, float] | None,
    ) -> tuple[float, float, float]:
        geometry = (ranges, scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max)
        args = [*((t,) if self.stamp else ()), *geometry, laser_pose]
        if self.odometry:
            args.append(odom)
        x, y, yaw = self.slam.process(*args)
        return x, y, yaw

    def map(self) -> dict[str, Any] | None:
        return self.slam.map()


def import_bridge(module: str, node: str, build_script: Path) -> ModuleType | None:
    """The adapter's compiled bridge (its build/ folder on sys.path), or None after a one-line
    error saying how to build it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        print(f"{node}: the bridge is not built ({e}); run {build_script}", file=sys.stderr)
        return None


def _ranges(msg: Any) -> np.ndarray:
    """A LaserScan's ranges as float32, without a copy where rclpy gives a buffer."""
    if isinstance(msg.ranges, list):
        return np.asarray(msg.ranges, dtype=np.float32)
    return np.frombuffer(memoryview(msg.ranges), dtype=np.float32)


def _yaw(q: Any) -> float:
    """The heading of a quaternion (planar motion)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _finished(msg: Any) -> bool:
    """slam_bench's player status says the sequence has been played."""
    try:
        return bool(json.loads(msg.data).get("state") == "finished")
    except (ValueError, AttributeError):
        return False


def run_bridge(
    node_name: str,
    module: str,
    build_script: Path,
    build: Callable[[ModuleType, dict[str, Any]], tuple[Any, list[str]]],
    *,
    stamp: bool,
    odometry: bool,
    **options: Any,
) -> int:
    """`run` for an adapter whose SLAM is a pybind11 bridge's: the bridge imported (exit 2 with a
    one-line error when it is not built), `build(bridge, parameters)` making its SLAM, wrapped
    in a BridgeSlam; `options` go to `run`."""
    bridge = import_bridge(module, node_name, build_script)
    if bridge is None:
        return 2

    def make(params: dict[str, Any]) -> tuple[BridgeSlam, list[str]]:
        slam, notes = build(bridge, params)
        return BridgeSlam(slam, stamp=stamp, odometry=odometry), notes

    return run(node_name, make, **options)


StampedPose = tuple[int, int, float, float, float]  # (sec, nanosec, x, y, yaw) of a scan's stamp


class StreamingSlam(Protocol):
    """What `run(..., streaming=True)` needs of an adapter's SLAM."""

    def add_odometry(self, sec: int, nanosec: int, x: float, y: float, yaw: float) -> list[Any]:
        """One odometry message (the base's pose in the odom frame); the scans it resolved."""
        ...

    def add_scan(self, ranges: np.ndarray, scan: Any, laser_pose: list[float]) -> list[Any]:
        """One sensor_msgs/LaserScan (ranges as float32); the scans resolved (StampedPose)."""
        ...

    def finish(self) -> list[Any]:
        """The sequence has ended: the scans still unresolved."""
        ...

    def final_trajectory(self) -> list[Any]:
        """After finish: every scan's pose as the SLAM sees it at the end (StampedPose)."""
        ...

    def map(self) -> dict[str, Any] | None:
        """As Slam.map."""
        ...


def check_parameters(params: dict[str, Any], own: Iterable[str], prefixes: Iterable[str]) -> None:
    """A parameter that is neither slam_bench's, nor one of the adapter's own, nor under one of
    its prefixes (its overrides of the original's keys) is an error: a misspelt name would
    otherwise do nothing."""
    names = set(own) | set(HARNESS_PARAMETERS)
    pre = tuple(prefixes)
    for name in sorted(params):
        if name in names or name.startswith(pre):
            continue
        hint = difflib.get_close_matches(name, sorted(names), n=1)
        more = f" (did you mean '{hint[0]}'?)" if hint else ""
        known = ", ".join(sorted(names - set(HARNESS_PARAMETERS)) + [p + "*" for p in pre])
        raise ConfigError(
            f"parameter '{name}': not a parameter of this adapter{more}; it has {known}"
        )


def laser_pose_of(params: dict[str, Any]) -> list[float]:
    pose = [float(v) for v in params.get("laser_pose", [0.0, 0.0, 0.0])]
    if len(pose) != 3:
        raise ConfigError("laser_pose must be [x, y, yaw]")
    return pose


class OdometryBuffer:
    """Recent odometry in arrival order, interpolated at a scan's stamp. Logs deliver odometry
    between scans in log order, so the samples around a scan are the last ones received; where
    stamps go back, the newest samples win."""

    def __init__(self, keep: int = 200) -> None:
        self.samples: list[tuple[float, float, float, float]] = []
        self.keep = keep

    def add(self, t: float, x: float, y: float, yaw: float) -> None:
        self.samples.append((t, x, y, yaw))
        if len(self.samples) > self.keep:
            del self.samples[: len(self.samples) - self.keep]

    def covers(self, t: float) -> bool:
        """True once a sample at or after `t` has arrived: odometry and scans are two topics,
        so a scan can overtake the odometry logged before it; it waits for this."""
        return bool(self.samples) and self.samples[-1][0] >= t

    def at(self, t: float) -> tuple[float, float, float] | None:
        if not self.samples:
            return None
        # Only the run of samples since stamps last went back is searched (time-ordered).
        start = len(self.samples) - 1
        while start > 0 and self.samples[start - 1][0] <= self.samples[start][0]:
            start -= 1
        run = self.samples[start:]
        stamps = [s[0] for s in run]
        i = bisect.bisect_left(stamps, t)
        if i == 0:
            return run[0][1:]
        if i >= len(run):
            return run[-1][1:]
        (t0, x0, y0, a0), (t1, x1, y1, a1) = run[i - 1], run[i]
        f = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
        da = math.atan2(math.sin(a1 - a0), math.cos(a1 - a0))
        return (x0 + f * (x1 - x0), y0 + f * (y1 - y0), a0 + f * da)


def run(
    node_name: str,
    build: Callable[[dict[str, Any]], tuple[Any, list[str]]],
    *,
    map_period_s: float = 2.0,
    map_period_parameter: str = "map_publish_period_s",
    failure: str = "the SLAM failed",
    streaming: bool = False,
) -> int:
    """Runs the node until SIGINT; `build(parameters)` makes the SLAM and its start-up notes
    (logged) or raises ConfigError. The map goes out every `map_period_parameter` (default
    `map_period_s`) seconds of scan time and when the player reports "finished". With
    `streaming`, the SLAM is a StreamingSlam (module docstring). Returns the exit code: 0, 2 for
    a configuration error, 1 when the SLAM throws while processing."""
    import rclpy
    from builtin_interfaces.msg import Time as TimeMsg
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid, Odometry
    from nav_msgs.msg import Path as PathMsg
    from rclpy.clock import Clock, ClockType
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    rclpy.init()
    node = Node(node_name, automatically_declare_parameters_from_overrides=True)
    params = {name: p.value for name, p in node.get_parameters_by_prefix("").items()}
    try:
        laser_pose = laser_pose_of(params)
        slam, notes = build(params)
    except ConfigError as e:
        print(f"{node_name}: {e}", file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    for note in notes:
        node.get_logger().info(note)
    period = float(params.get(map_period_parameter, map_period_s))

    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    pose_pub = node.create_publisher(
        PoseStamped,
        str(params.get("pose_topic", "/slam/pose")),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE),
    )
    map_pub = node.create_publisher(OccupancyGrid, str(params.get("map_topic", "/map")), latched)
    final_pub = (
        node.create_publisher(
            PathMsg, str(params.get("final_trajectory_topic", "/slam/final_trajectory")), latched
        )
        if streaming
        else None
    )
    odom = OdometryBuffer()
    state: dict[str, Any] = {
        "last_map": None,
        "max_stamp": None,
        "max_msg": None,
        "final_sent": False,
        "odom_seen": False,
        "scans": 0,
    }

    def publish_map(stamp_msg: Any) -> None:
        m = slam.map()
        if m is None:
            return
        data = m["data"]
        msg = OccupancyGrid()
        msg.header.stamp = stamp_msg
        msg.header.frame_id = "map"
        msg.info.map_load_time = stamp_msg
        msg.info.resolution = float(m["resolution"])
        msg.info.height, msg.info.width = int(data.shape[0]), int(data.shape[1])
        msg.info.origin.position.x = float(m["origin_x"])
        msg.info.origin.position.y = float(m["origin_y"])
        msg.info.origin.orientation.w = 1.0
        msg.data = data.tobytes()
        map_pub.publish(msg)

    # Scans waiting for the odometry logged up to their stamp: (stamp, message, wall arrival).
    pending: list[tuple[float, Any, float]] = []

    def on_odom(msg: Odometry) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        odom.add(
            t, msg.pose.pose.position.x, msg.pose.pose.position.y, _yaw(msg.pose.pose.orientation)
        )
        state["odom_seen"] = True
        while pending and odom.covers(pending[0][0]):
            process(*pending.pop(0)[:2])

    def flush() -> None:
        while pending:
            process(*pending.pop(0)[:2])

    def on_scan(msg: LaserScan) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        flush()  # a newer scan: whatever odometry the older one waited for is not coming
        if odom.covers(t) or (state["odom_seen"] is False and state["scans"] > 0):
            process(t, msg)  # (a sequence without odometry: after the first scan, never wait)
        else:
            pending.append((t, msg, time.monotonic()))

    def on_wait_timer() -> None:
        if pending and time.monotonic() - pending[0][2] > ODOM_WAIT_S:
            flush()

    def scan_seen(t: float, msg: Any) -> None:
        """The newest scan stamp so far; the map once `period` of scan time has passed."""
        if state["max_stamp"] is None or t >= state["max_stamp"]:
            state["max_stamp"], state["max_msg"] = t, msg.header.stamp
        if state["last_map"] is None or state["max_stamp"] - state["last_map"] >= period:
            state["last_map"] = state["max_stamp"]
            publish_map(state["max_msg"])

    def process(t: float, msg: Any) -> None:
        state["scans"] += 1
        x, y, yaw = slam.process(t, _ranges(msg), msg, laser_pose, odom.at(t))
        st = msg.header.stamp
        pose_pub.publish(pose_msg((st.sec, st.nanosec, x, y, yaw)))
        scan_seen(t, msg)

    def on_status(msg: String) -> None:
        # slam_bench's player announces the end of the sequence: the final map, stamped with
        # the newest scan stamp (at or after the last scan's, as the harness waits for).
        finished = _finished(msg)
        if finished:
            flush()
        if finished and not state["final_sent"] and state["max_msg"] is not None:
            state["final_sent"] = True
            publish_map(state["max_msg"])

    def pose_msg(p: Any) -> Any:
        sec, nanosec, x, y, yaw = p
        pose = PoseStamped()
        pose.header.stamp = TimeMsg(sec=int(sec), nanosec=int(nanosec))
        pose.header.frame_id = "map"
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        return pose

    def publish_resolved(poses: list[Any]) -> None:
        for p in poses:
            pose_pub.publish(pose_msg(p))

    def on_odom_streaming(msg: Odometry) -> None:
        st = msg.header.stamp
        p = msg.pose.pose.position
        yaw = _yaw(msg.pose.pose.orientation)
        publish_resolved(slam.add_odometry(st.sec, st.nanosec, p.x, p.y, yaw))

    def on_scan_streaming(msg: LaserScan) -> None:
        state["scans"] += 1
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        publish_resolved(slam.add_scan(_ranges(msg), msg, laser_pose))
        scan_seen(t, msg)

    def on_status_streaming(msg: String) -> None:
        # The end: the scans the SLAM still holds, its final trajectory, then the final map.
        if not _finished(msg) or state["final_sent"] or state["max_msg"] is None:
            return
        state["final_sent"] = True
        publish_resolved(slam.finish())
        path = PathMsg()
        path.header.frame_id = "map"
        path.header.stamp = state["max_msg"]
        path.poses = [pose_msg(p) for p in slam.final_trajectory()]
        assert final_pub is not None
        final_pub.publish(path)
        publish_map(state["max_msg"])

    if streaming:
        node.create_subscription(Odometry, "/odom", on_odom_streaming, reliable)
        node.create_subscription(String, "/slam_bench/player/status", on_status_streaming, latched)
        node.create_subscription(LaserScan, "/scan", on_scan_streaming, reliable)
    else:
        node.create_timer(0.1, on_wait_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        node.create_subscription(Odometry, "/odom", on_odom, reliable)
        node.create_subscription(String, "/slam_bench/player/status", on_status, latched)
        node.create_subscription(LaserScan, "/scan", on_scan, reliable)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as e:  # the original threw while processing: one line, a failed run
        print(f"{node_name}: {failure}: {str(e).strip().splitlines()[-1:]}", file=sys.stderr)
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
