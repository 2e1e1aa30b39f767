"""The generic ROS 2 node around a built-in SLAM core, so every built-in meets the SLAM contract.

The contract every SLAM under test meets (topics, QoS, pose types, sim time, the parameters the
harness passes, start-up, stall and exit rules) is docs/slam-contract.md; this module is the
built-ins' side of it.

The built-in SLAMs all run through `run_slam_node` below: it declares ROS parameters from
the core's defaults, subscribes `/scan` and `/odom`, interpolates odometry at the scan stamp
(between the samples next to the scan in log order, where stamps go back: see slam/odom_pairing.py),
calls `core.process(scan, odom_pose)`, publishes a PoseStamped (frame `map`, the scan's stamp)
on `/slam/pose` for every scan, and `/map` every `map_publish_period_s` of sim time (by scan
stamps) and once more when the player announces the end.

Parameters every built-in node has, besides its core's: laser_pose [x, y, yaw] (base ->
laser), map_publish_period_s (2.0), scan_topic (/scan), odom_topic (/odom), pose_topic
(/slam/pose), map_topic (/map), map_frame (map), odom_frame (odom), odom_wait_s (0.5: once
no odometry has arrived for this long, wall time, a scan waiting for the odometry after its
stamp is processed with the odometry available), warmup (true: run a throw-away core on fake
scans before subscribing, so JIT compilation is not counted in the first scan's latency),
wait_for_pose_subscribers (0; the harness sets 1: subscribe to /scan only once that many
readers of the pose are matched, so no pose is lost), input_reliability ("reliable", or
"best_effort" as a robot's drivers publish: see below), publish_map_to_odom (false: where the
core offers `map_to_odom()` and tf2_msgs exists, also publish map -> odom on /tf after every
scan), final_trajectory_topic (/slam/final_trajectory), use_sim_time (accepted, then turned off:
the built-ins take their time from the scan stamps, and the final map's stamp from the player's
last clock in its "finished" status, so they do not subscribe to /clock: one message per scan
fewer for the player to send and for them to handle). What a core offers besides (its
registry entry's Offers, slam/registry.py): `finish()` (run when the player announces the end,
before the final map: a graph SLAM's final optimisation), `final_trajectory()` (after finish():
one pose per processed scan, in the order processed, as the core sees them at the end;
published once as a nav_msgs/Path, reliable and transient local, with the scans' own stamps,
before the final map: docs/slam-contract.md §4.3) and `close()` (at shutdown).

Input reliability: with "best_effort" the node subscribes only once the graph shows the /scan
and /odom publishers (a best-effort reader created after it knows the writer is matched to it
at once; one created before could miss what the writer sends meanwhile). The harness leaves it
"reliable": best effort saved the player's DDS some work per message, but the burst of
odometry between two scans of a ~1 Hz log overflowed the SLAM's UDP socket on a loaded machine
(docs/performance.md). Whatever the reliability, the node counts what it received and publishes the
counts (latched, protocol.SLAM_INPUT_TOPIC) at the player's "finished" and for each message
after it, for the recorder, so the supervisor fails a run in which the SLAM got fewer scans or
odometry messages than the player sent (a reliable KEEP_LAST queue drops too, when a SLAM falls
1,000 messages behind at a rate): docs/slam-contract.md §5.4.
The core gets its own parameters (its defaults overridden by the parameters file; laser_pose
as a list of three floats), the node keeps the common ones above.

One node for every built-in: `python -m slam_bench.nodes.slam_node NAME`, or the console script
of that name (`ros2 run slam_bench tiny_slam`).
"""

from __future__ import annotations

import json
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import LaserScan as LaserScanMsg
from std_msgs.msg import String

from slam_bench import protocol
from slam_bench.core.types import Pose2D
from slam_bench.nodes import cdr, lifecycle, qos
from slam_bench.nodes.ros_conversions import (
    grid_to_msg,
    msg_to_scan,
    msg_to_stamp,
    path_msg,
    pose_from_msg,
    pose_stamped,
    stamp_to_msg,
)
from slam_bench.slam.base import SlamCore
from slam_bench.slam.odom_pairing import MAX_PENDING_SCANS, OdomBuffer
from slam_bench.slam.registry import BUILTINS, BuiltinSlam
from slam_bench.slam.warmup import warm_up

try:  # tf2_msgs is not on PyPI (setup generates it): map -> odom only where it imports.
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None

COMMON_DEFAULTS: dict[str, Any] = {
    "laser_pose": [0.0, 0.0, 0.0],
    "map_publish_period_s": 2.0,
    "scan_topic": protocol.Topics.SCAN,
    "odom_topic": protocol.Topics.ODOM,
    "pose_topic": protocol.Topics.POSE,
    "map_topic": protocol.Topics.MAP,
    "final_trajectory_topic": protocol.Topics.FINAL_TRAJECTORY,
    "map_frame": protocol.Frames.MAP,
    "odom_frame": protocol.Frames.ODOM,
    "odom_wait_s": 0.5,
    "warmup": True,
    "wait_for_pose_subscribers": 0,
    "input_reliability": "reliable",
    "publish_map_to_odom": False,
}

INPUT_RELIABILITIES = ("reliable", "best_effort")


def _coerce(name: str, value: Any, default: Any) -> Any:
    """A parameters file may say 1 where the default is 1.0 (or [0, 0, 0] for floats): accept
    numbers across int/float, reject anything else of the wrong type."""
    if (
        isinstance(default, float)
        and isinstance(value, (int, float))
        and not isinstance(value, bool)
    ):
        return float(value)
    if isinstance(default, list) and default and isinstance(default[0], float):
        try:
            return [float(v) for v in value]
        except (TypeError, ValueError):
            raise SystemExit(
                f"parameter {name}: expected a list of numbers, got {value!r}"
            ) from None
    if isinstance(default, list):
        return list(value)
    if default is not None and value is not None and type(value) is not type(default):
        raise SystemExit(f"parameter {name}: expected {type(default).__name__}, got {value!r}")
    return value


class SlamNode(Node):
    """Wraps a SlamCore: scans + interpolated odometry in, pose per scan and periodic map out."""

    def __init__(self, slam: BuiltinSlam) -> None:
        node_name = slam.name
        super().__init__(node_name)
        self.offers = slam.offers
        defaults = {**slam.defaults(), **slam.node_defaults}
        core_keys = set(slam.defaults())

        def core_factory(params: dict[str, Any]) -> SlamCore:
            return slam.make_core({k: v for k, v in params.items() if k in core_keys})

        # No /clock subscription (see the module docstring): time comes from the stamps.
        self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, False)])
        self.final_clock = 0.0  # the player's last clock, from its "finished" status
        merged = {**COMMON_DEFAULTS, **defaults}
        self.params: dict[str, Any] = {}
        for name, default in merged.items():
            value = self.declare_parameter(
                name, default, ParameterDescriptor(dynamic_typing=True)
            ).value
            self.params[name] = _coerce(name, value, default)
        lp = list(self.params["laser_pose"])
        if len(lp) != 3:
            raise SystemExit(f"{node_name}: parameter laser_pose must be [x, y, yaw], got {lp}")
        self.params["laser_pose"] = [float(v) for v in lp]
        if bool(self.params["warmup"]):
            warm_up(core_factory, dict(self.params))  # numba's cache: slam/warmup.py
        self.core = core_factory(dict(self.params))
        self.map_period = float(self.params["map_publish_period_s"])
        self.odom_wait_s = float(self.params["odom_wait_s"])
        self.map_frame = str(self.params["map_frame"])

        self.odom = OdomBuffer()
        self.odom_seen = False
        self.last_odom_wall = 0.0
        self.odom_absent = False  # set once scans have waited odom_wait_s and none ever came
        self.quiet_ticks = 0  # consecutive wall ticks that found the odometry stream quiet
        # scans waiting for the odometry after their stamp: (scan, wall time received), in order
        self.pending: deque[tuple[LaserScanMsg, float]] = deque()
        self.last_map_stamp: float | None = None
        self.last_scan_stamp: float | None = None
        self.scans_processed = 0
        self.odom_fallbacks = 0  # scans processed without odometry at or after their stamp
        self.finished = False
        self.final_status: dict[str, Any] = {}  # the player's "finished" status
        self.shortfall_said = False
        self.process_time_s = 0.0

        self.pose_pub = self.create_publisher(
            PoseStamped, self.params["pose_topic"], qos.sensor_qos()
        )
        self.map_pub = self.create_publisher(
            OccupancyGridMsg, self.params["map_topic"], qos.map_qos(3)
        )
        # a core with a final trajectory: the header stamp of every scan processed, in order
        self.final_pub = None
        self.scan_stamps: list[Any] = []
        if self.offers.final_trajectory:
            self.final_pub = self.create_publisher(
                PathMsg, self.params["final_trajectory_topic"], qos.map_qos(1)
            )
        self.tf_pub = None
        if (
            bool(self.params["publish_map_to_odom"])
            and TFMessage is not None
            and self.offers.map_to_odom
        ):
            self.tf_pub = self.create_publisher(TFMessage, protocol.Topics.TF, qos.sensor_qos(100))
        self._wait_for_pose_subscribers(int(self.params["wait_for_pose_subscribers"]))
        reliable = self._input_reliable()
        inputs = (str(self.params["odom_topic"]), str(self.params["scan_topic"]))
        if not reliable:
            self._wait_for_publishers(inputs)
        self.scans_received = self.odom_received = 0
        self.input_pub = self.create_publisher(String, protocol.SLAM_INPUT_TOPIC, qos.latched_qos())
        # /odom first: the player starts once /scan is matched, and its first odometry must
        # find the /odom reader there already
        self.create_subscription(
            Odometry, inputs[0], self._on_odom, qos.sensor_qos(reliable=reliable)
        )
        self.create_subscription(
            LaserScanMsg, inputs[1], self._on_scan, qos.sensor_qos(reliable=reliable)
        )
        self.create_subscription(
            String, protocol.PLAYER_STATUS_TOPIC, self._on_status, qos.latched_qos()
        )
        self.create_timer(0.05, self._on_wall_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _wait_for_pose_subscribers(self, n: int, timeout_s: float = 10.0) -> None:
        """Only subscribe to /scan (which starts the player) once the pose publisher has
        matched `n` subscriptions (in a benchmark run the player's, the one reader): a reliable
        volatile publisher drops what it sends before a reader is matched on its side."""
        deadline = time.monotonic() + timeout_s
        while self.pose_pub.get_subscription_count() < n and time.monotonic() < deadline:
            time.sleep(0.01)
        if self.pose_pub.get_subscription_count() < n:
            self.get_logger().warning(
                f"only {self.pose_pub.get_subscription_count()} of {n} pose subscribers matched"
            )

    def _input_reliable(self) -> bool:
        value = str(self.params["input_reliability"])
        if value not in INPUT_RELIABILITIES:
            raise SystemExit(
                f"parameter input_reliability: expected one of "
                f"{', '.join(INPUT_RELIABILITIES)}, got {value!r}"
            )
        return value == "reliable"

    def _wait_for_publishers(self, topics: tuple[str, ...], timeout_s: float = 10.0) -> None:
        """Best effort: subscribe only once the graph shows each input's publisher (see the
        module docstring), so the reader is matched to the player's writer when it exists."""
        deadline = time.monotonic() + timeout_s
        missing = list(topics)
        while missing and time.monotonic() < deadline:
            missing = [t for t in missing if self.count_publishers(t) == 0]
            if missing:
                time.sleep(0.01)
        if missing:
            self.get_logger().warning(
                f"no publisher of {', '.join(missing)} after {timeout_s:g} s; subscribing anyway"
            )

    def publish_input_counts(self, status: dict[str, Any]) -> None:
        """What the node received of what the player sent (its "finished" status counts), for
        the recorder and the supervisor, latched: at "finished" and again for each message
        that comes after it; a shortfall is also said here, in the SLAM's log."""
        counts = {
            "scans_received": self.scans_received,
            "odom_received": self.odom_received,
            "reliability": str(self.params["input_reliability"]),
        }
        self.input_pub.publish(String(data=json.dumps(counts)))
        short = protocol.input_shortfall(status, counts)
        if short and not self.shortfall_said:
            self.shortfall_said = True  # said once; later counts (late messages) still go out
            self.get_logger().error(
                f"received {protocol.shortfall_text(short)} the player sent (so far)"
            )

    # --- inputs -------------------------------------------------------------------------
    # A scan is processed once the odometry that pairs with it has arrived (OdomBuffer.pair:
    # at its stamp exactly, or the two samples around it, the first such after the previous
    # scan's in log order), so the pose is interpolated, not held, also where stamps go back;
    # scans in arrival order. /scan and /odom are separate topics with no order between them:
    # the executor may hand over a scan before odometry sent before it, or several scans before
    # the odometry that covers them: they wait in `pending` rather than being processed with
    # stale odometry or a neighbour by stamp from elsewhere in the log.
    def _on_odom(self, msg: Odometry) -> None:
        self.odom_received += 1
        if self.finished:  # late (topics are not ordered with the status): count it too
            self.publish_input_counts(self.final_status)
        self.odom.add(msg_to_stamp(msg.header.stamp), pose_from_msg(msg.pose.pose))
        self.odom_seen = True
        self.odom_absent = False
        self.last_odom_wall = time.monotonic()
        self.quiet_ticks = 0
        self._process_ready()

    def _on_scan(self, msg: LaserScanMsg) -> None:
        self.scans_received += 1
        if self.finished:
            self.publish_input_counts(self.final_status)
        self.pending.append((msg, time.monotonic()))
        if len(self.pending) > MAX_PENDING_SCANS:
            self._process_head(fallback=True)
        self._process_ready()

    def _on_wall_tick(self) -> None:
        """Give up waiting only when the odometry stream itself has gone quiet (ended, or the
        sequence has none after some point); while odometry still flows, a backlog is just a
        slow SLAM and the scans keep waiting for their interpolation."""
        now = time.monotonic()
        quiet = bool(
            self.pending
            and now - self.pending[0][1] >= self.odom_wait_s
            and now - self.last_odom_wall >= self.odom_wait_s
        )
        # rclpy's executor hands out a due timer before messages already queued, so the first
        # tick after a long callback (a map built and published) can see the stream "quiet"
        # while the odometry it waits for sits in the queue. Seen in CI: 3 of 86 scans of the
        # large-motion e2e sequence processed with stale odometry although the player had sent
        # it within 20 ms (the likely cause; not proven). Only a second quiet tick in a row,
        # with the queue served in between, means the odometry has really stopped.
        self.quiet_ticks = self.quiet_ticks + 1 if quiet else 0
        while (
            self.quiet_ticks >= 2
            and self.pending
            and now - self.pending[0][1] >= self.odom_wait_s
            and now - self.last_odom_wall >= self.odom_wait_s
        ):
            if not self.odom_seen:
                self.odom_absent = True  # a sequence without odometry: stop waiting for it
            self._process_head(fallback=True)
        self._process_ready()

    def _process_ready(self) -> None:
        while self.pending:
            if self.odom_absent:
                self._process_head(fallback=False)
                continue
            odom = self.odom.pair(msg_to_stamp(self.pending[0][0].header.stamp))
            if odom is None:
                return  # its odometry has not arrived yet
            self._process_head(fallback=False, odom=odom)

    def _on_status(self, msg: String) -> None:
        try:
            status = json.loads(msg.data)
            state = status.get("state")
        except (ValueError, AttributeError):
            return
        if isinstance(status.get("last_clock"), (int, float)):
            self.final_clock = float(status["last_clock"])
        if state == protocol.PlayerState.FINISHED and not self.finished:
            self.finished = True
            self.final_status = status
            while self.pending:
                self._process_head(fallback=True)
            self.publish_input_counts(status)
            self.core.finish()
            self.publish_final_trajectory()
            self.publish_map(final=True)

    # --- processing -----------------------------------------------------------------------
    def _process_head(self, fallback: bool, odom: Pose2D | None = None) -> None:
        """Process the oldest pending scan with `odom` (its paired odometry), or, when falling
        back, with whatever odometry is there (interpolated by stamp, see OdomBuffer.at)."""
        msg, _ = self.pending.popleft()
        if fallback and self.odom_seen:
            self.odom_fallbacks += 1
        scan = msg_to_scan(msg)
        if odom is None and self.odom_seen:
            odom = self.odom.pair(scan.stamp) or self.odom.at(scan.stamp)
        t0 = time.perf_counter()
        pose = self.core.process(scan, odom)
        self.process_time_s += time.perf_counter() - t0
        self.pose_pub.publish(pose_stamped(pose, msg.header.stamp, self.map_frame))
        if self.final_pub is not None:
            self.scan_stamps.append(msg.header.stamp)
        if self.tf_pub is not None:
            m2o = self.core.map_to_odom()
            if m2o is not None:
                ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                self.tf_pub.publish(
                    cdr.tf_message(
                        ns, self.map_frame, str(self.params["odom_frame"]), m2o.x, m2o.y, m2o.yaw
                    )
                )
        self.scans_processed += 1
        self.last_scan_stamp = scan.stamp
        if self.last_map_stamp is None or scan.stamp - self.last_map_stamp >= self.map_period:
            self.publish_map()

    def publish_final_trajectory(self) -> None:
        """The core's trajectory as it sees it at the end, once (latched)."""
        if self.final_pub is None or not self.scan_stamps:
            return
        poses = self.core.final_trajectory()
        if len(poses) != len(self.scan_stamps):
            self.get_logger().error(
                f"final trajectory: {len(poses)} poses for {len(self.scan_stamps)} scans; "
                "not published"
            )
            return
        self.final_pub.publish(path_msg(self.scan_stamps, poses, self.map_frame))

    def publish_map(self, final: bool = False) -> None:
        if self.scans_processed == 0:
            return
        grid = self.core.occupancy_grid()
        stamp = self.last_scan_stamp or 0.0
        if final:
            stamp = max(stamp, self.final_clock)
        self.map_pub.publish(grid_to_msg(grid, self.map_frame, stamp=stamp_to_msg(stamp)))
        self.last_map_stamp = self.last_scan_stamp


def run_slam_node(slam: BuiltinSlam, argv: list[str]) -> None:
    """Spin the node of one built-in SLAM until SIGINT/SIGTERM, then exit 0."""
    stop = lifecycle.init_ros(argv)
    node = None
    try:
        node = SlamNode(slam)
        lifecycle.spin_until(node, stop)
        node.get_logger().info(
            f"{node.scans_processed} scans processed, {node.process_time_s:.2f} s in the core, "
            f"{node.odom_fallbacks} without odometry after their stamp"
        )
        node.core.close()
    finally:
        lifecycle.shutdown(node)


def main(argv: list[str] | None = None) -> None:
    """`python -m slam_bench.nodes.slam_node NAME [--ros-args ...]`, or a console script named
    after the SLAM (`ros2 run slam_bench tiny_slam`: setup.py points every built-in's script
    here, so the name is the script's own)."""
    args = list(sys.argv if argv is None else argv)
    name = Path(args[0]).name
    if name not in BUILTINS:
        if len(args) < 2 or args[1] not in BUILTINS:
            raise SystemExit(
                f"usage: python -m slam_bench.nodes.slam_node NAME [--ros-args ...], NAME one "
                f"of {', '.join(BUILTINS)}"
            )
        name = args.pop(1)
    run_slam_node(BUILTINS[name], args)


if __name__ == "__main__":
    main()
