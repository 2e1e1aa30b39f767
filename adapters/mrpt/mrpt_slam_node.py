#!/usr/bin/env python3
"""ROS 2 node running one of MRPT's 2D SLAMs (ICP-SLAM, RBPF grid mapping, graph SLAM) on
/scan and /odom, publishing /map and one pose per scan.

Written as a user of slam_bench would write an adapter: it depends on rclpy, the standard
message packages, numpy and the C++ bridge next to it (mrpt_bridge, built by build.sh), and on
nothing of slam_bench. It follows docs/slam-contract.md of slam_bench: scans and odometry in log
order, sim time, one PoseStamped per scan stamped with that scan's stamp (so lockstep replay
works), the map reliable + transient local, a final map when the player says "finished", exit
on SIGINT.

Parameters (ROS parameters file; slam_bench writes the config's `parameters:` into it):
  ini_file              MRPT INI; relative paths are looked up in MRPT's shared config folder
                        (/usr/share/mrpt/config_files). Default: the shipped sample of the
                        algorithm (see DEFAULT_INI).
  ini.<Section>.<key>   overrides of single INI keys (a mapping `ini: {ICP: {maxIterations: 40}}`
                        in the config). A key MRPT does not read is a start-up error.
  laser_pose            [x, y, yaw] of the laser on the base (slam_bench always passes it).
  map_publish_period_s  sim seconds between map publications (default 2.0), plus a final map.
  grid_resolution       ICP-SLAM with a points-only INI: resolution of the grid built from its
                        keyframes (default 0.05 m).
  seed                  seeds MRPT's random generator (RBPF draws); -1 leaves MRPT's default.
  verbosity             MRPT's console level: DEBUG, INFO, WARN (default), ERROR.
  node_registration, edge_registration   graph SLAM's deciders (default CICPCriteriaNRD,
                        CICPCriteriaERD; CLoopCloserERD, the loop closer of the *_LC.ini samples,
                        crashes MRPT 2.5's headless engine on construction: SIGSEGV).
  pose_topic, map_topic default /slam/pose and /map.

Bad configuration (a missing INI, a key MRPT does not read) is one line on stderr and exit code 2,
before the node subscribes to anything.
"""

from __future__ import annotations

import argparse
import bisect
import difflib
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "build"))

MRPT_CONFIG_DIR = Path("/usr/share/mrpt/config_files")
DEFAULT_INI = {
    "icp": "icp-slam/icp-slam_demo_classic.ini",
    "rbpf": "rbpf-slam/gridmapping_intel.ini",
    "graph": "graphslam-engine/laser_odometry.ini",
}
VERBOSITY = {"DEBUG": 0, "INFO": 1, "WARN": 2, "ERROR": 3}
# The INI MRPT was given, written to the working directory (under slam_bench: the run folder).
EFFECTIVE_INI = "mrpt_effective.ini"
ODOM_WAIT_S = 1.0  # longest a scan waits (wall time) for the odometry logged up to its stamp


class ConfigError(Exception):
    """A configuration problem, reported as one line."""


# ---- configuration (no ROS) ------------------------------------------------------------------
def resolve_ini(value: str) -> Path:
    p = Path(value).expanduser()
    candidates = [p] if p.is_absolute() else [MRPT_CONFIG_DIR / p, Path.cwd() / p]
    for c in candidates:
        if c.is_file():
            return c
    tried = ", ".join(str(c) for c in candidates)
    raise ConfigError(f"ini_file '{value}': no such file (tried {tried})")


def ini_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return " ".join(ini_value(x) for x in v)
    return str(v)


def overrides_from(params: dict[str, Any]) -> list[tuple[str, str, str]]:
    """`ini.<Section>.<key>` parameters as (section, key, value)."""
    out = []
    for name, value in sorted(params.items()):
        if not name.startswith("ini."):
            continue
        parts = name.split(".")
        if len(parts) != 3 or not parts[1] or not parts[2]:
            raise ConfigError(f"parameter '{name}': INI overrides are ini.<Section>.<key>")
        out.append((parts[1], parts[2], ini_value(value)))
    return out


def check_overrides(
    overrides: list[tuple[str, str, str]], known: set[tuple[str, str]], what: str
) -> None:
    """Every override must name a key `what` reads (case-insensitively, as MRPT's INI reader)."""
    lower = {(s.lower(), k.lower()) for s, k in known}
    for section, key, _ in overrides:
        if (section.lower(), key.lower()) in lower:
            continue
        in_section = sorted(k for s, k in known if s.lower() == section.lower())
        hint = difflib.get_close_matches(key, in_section, n=1)
        if hint:
            more = f" (did you mean '{hint[0]}'?)"
        elif not in_section:
            more = f" (it reads no key in section [{section}])"
        else:
            more = ""
        raise ConfigError(
            f"ini.{section}.{key}: {what} does not read key '{key}' in section [{section}]{more}"
        )


def build_slam(bridge: Any, algorithm: str, params: dict[str, Any]) -> tuple[Any, list[str]]:
    """The bridge's SLAM for `algorithm`, and warnings (INI keys MRPT did not read)."""
    ini_path = resolve_ini(str(params.get("ini_file") or DEFAULT_INI[algorithm]))
    try:
        text = ini_path.read_text(errors="replace")
    except OSError as e:
        raise ConfigError(f"ini_file '{ini_path}': {e.strerror}") from None
    overrides = overrides_from(params)
    merged = bridge.merged_ini(text, overrides)
    Path(EFFECTIVE_INI).write_text(merged)
    verbosity = str(params.get("verbosity", "WARN")).upper()
    if verbosity not in VERBOSITY:
        raise ConfigError(f"verbosity '{verbosity}': one of {', '.join(VERBOSITY)}")
    seed = int(params.get("seed", -1))
    if seed >= 0:
        bridge.seed(seed)
    try:
        if algorithm == "icp":
            slam = bridge.IcpSlam(
                merged, float(params.get("grid_resolution", 0.05)), VERBOSITY[verbosity]
            )
        elif algorithm == "rbpf":
            slam = bridge.RbpfSlam(merged, VERBOSITY[verbosity])
        else:
            # The graph engine reads its INI itself, from a file: overrides may only change
            # keys the INI already has.
            for section, key, _ in overrides:
                if key not in bridge.ini_keys(merged, section) and key not in bridge.ini_keys(
                    text, section
                ):
                    raise ConfigError(
                        f"ini.{section}.{key}: not a key of {ini_path} "
                        f"(graph SLAM overrides must name keys its INI has)"
                    )
            slam = bridge.GraphSlam(
                merged,
                str(Path(EFFECTIVE_INI).resolve()),
                str(params.get("node_registration", "CICPCriteriaNRD")),
                str(params.get("edge_registration", "CICPCriteriaERD")),
            )
    except (RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()
        raise ConfigError(
            f"{ini_path}: MRPT refused the configuration: "
            f"{first[-1] if first else type(e).__name__}"
        ) from None
    warnings: list[str] = []
    if algorithm in ("icp", "rbpf"):
        what = {"icp": "CMetricMapBuilderICP", "rbpf": "CMetricMapBuilderRBPF"}[algorithm]
        known = {(s, k) for s, k in slam.read_keys()}
        check_overrides(overrides, known, f"MRPT's {what}")
        lower = {(s.lower(), k.lower()) for s, k in known}
        for section in bridge.ini_sections(text):
            unread = [
                k
                for k in bridge.ini_keys(text, section)
                if (section.lower(), k.lower()) not in lower
            ]
            if unread:
                warnings.append(
                    f"{ini_path.name} [{section}]: not read by {what} "
                    f"(application or obsolete keys): {', '.join(unread)}"
                )
    return slam, warnings


# ---- odometry at a scan's stamp (no ROS) ----------------------------------------------------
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


# ---- the ROS node ---------------------------------------------------------------------------
def run_node(algorithm: str) -> int:
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.clock import Clock, ClockType
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    try:
        import mrpt_bridge  # type: ignore[import-not-found]
    except ImportError as e:
        print(
            f"mrpt_slam_node: the MRPT bridge is not built ({e}); run {HERE}/build.sh",
            file=sys.stderr,
        )
        return 2

    rclpy.init()
    node = Node(f"mrpt_{algorithm}_slam", automatically_declare_parameters_from_overrides=True)
    params = {name: p.value for name, p in node.get_parameters_by_prefix("").items()}
    try:
        slam, warnings = build_slam(mrpt_bridge, algorithm, params)
        laser_pose = [float(v) for v in params.get("laser_pose", [0.0, 0.0, 0.0])]
        if len(laser_pose) != 3:
            raise ConfigError("laser_pose must be [x, y, yaw]")
    except ConfigError as e:
        print(f"mrpt_{algorithm}_slam: {e}", file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    for w in warnings:
        node.get_logger().info(w)
    period = float(params.get("map_publish_period_s", 2.0))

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
        q = msg.pose.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        odom.add(t, msg.pose.pose.position.x, msg.pose.pose.position.y, yaw)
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

    def process(t: float, msg: Any) -> None:
        state["scans"] += 1
        ranges = (
            np.frombuffer(memoryview(msg.ranges), dtype=np.float32)
            if not isinstance(msg.ranges, list)
            else np.asarray(msg.ranges, dtype=np.float32)
        )
        x, y, yaw = slam.process(
            t,
            ranges,
            msg.angle_min,
            msg.angle_increment,
            msg.range_min,
            msg.range_max,
            laser_pose,
            odom.at(t),
        )
        pose = PoseStamped()
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = "map"
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        pose_pub.publish(pose)
        if state["max_stamp"] is None or t >= state["max_stamp"]:
            state["max_stamp"], state["max_msg"] = t, msg.header.stamp
        if state["last_map"] is None or state["max_stamp"] - state["last_map"] >= period:
            state["last_map"] = state["max_stamp"]
            publish_map(state["max_msg"])

    def on_status(msg: String) -> None:
        # slam_bench's player announces the end of the sequence: the final map, stamped with
        # the newest scan stamp (at or after the last scan's, as the harness waits for).
        try:
            finished = json.loads(msg.data).get("state") == "finished"
        except (ValueError, AttributeError):
            return
        if finished:
            flush()
        if finished and not state["final_sent"] and state["max_msg"] is not None:
            state["final_sent"] = True
            publish_map(state["max_msg"])

    node.create_timer(0.1, on_wait_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
    node.create_subscription(Odometry, "/odom", on_odom, reliable)
    node.create_subscription(String, "/slam_bench/player/status", on_status, latched)
    node.create_subscription(LaserScan, "/scan", on_scan, reliable)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as e:  # MRPT threw while processing: one line, a failed run
        print(
            f"mrpt_{algorithm}_slam: MRPT failed: {str(e).strip().splitlines()[-1:]}",
            file=sys.stderr,
        )
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algorithm", choices=sorted(DEFAULT_INI), required=True)
    args, _ros = ap.parse_known_args(argv)  # --ros-args ... goes to rclpy via sys.argv
    return run_node(args.algorithm)


if __name__ == "__main__":
    sys.exit(main())
