"""The player: replays a sequence to the SLAM under test, drives sim time, watches the answers.

`python -m slam_bench.nodes.player --sequence PATH [--reader-options JSON] [--rate R]
 [--start-offset S] [--duration D] [--pose-topic T] [--pose-type TYPE] [--stats-out FILE]
 [--poses-out FILE] ...`

In a benchmark run the player is a node of the run's harness process (nodes/harness.py), beside
the recorder, to which it hands every pose it receives in memory; run by hand it is a process
of its own (main below).

- Events go out in log order (Sequence.events()), scans on /scan, odometry on /odom
  (nav_msgs/Odometry odom -> base_link), /tf and /tf_static only where tf2_msgs imports
  (/tf only while something subscribes to it).
- /clock (only while something subscribes to it, like /tf) follows the stamps but never goes
  back: clock = max(clock so far, stamp). Message
  stamps stay the recorded ones, so the trajectory can be compared with the reference on the
  sequence's own clock, while sim-time timers and TF buffers downstream never see time jump
  backwards (a log whose stamps go back, like intel-raw-part, shows it only in the headers).
- Rate R > 0: R times real time. Rate 0: lockstep, as fast as the SLAM keeps up: before each
  scan it waits for the SLAM's pose of the previous scan (a pose stamped with that scan's
  stamp, or any later-stamped pose), at most --scan-timeout seconds (the first scan gets
  --startup-timeout, for just-in-time compilers). Odometry between two scans is sent before
  that wait, so the SLAM can interpolate odometry at the scan stamp. With --pose-type tf the
  answer is a map->odom transform on /tf stamped at or after the scan's stamp: right for a SLAM
  that stamps map->odom with the scan it has processed; one that republishes map->odom at a
  fixed rate with the current time answers every scan at once, so run it with rate > 0.
- /tf_static: base_link -> the scans' frame (--laser-frame, else the first scan's frame_id) at
  the sequence's laser_pose, latched, just before the first scan.
- --perturb: the events pass through datasets/perturb (docs/perturbations.md) before anything
  else sees them, with an RNG per run from --perturb-seed and --perturb-iteration; a
  mount_error changes the laser pose on /tf_static. Without it the stream is the sequence's.
- Starts once the SLAM's /scan subscription is matched (polling, no fixed sleep); then waits
  a bounded while (--soft-wait) for the /odom subscription, the pose publisher and the
  "ready" of the --wait-ready nodes (recorder, evaluator: their pose subscription matched),
  so no early message is lost; once the pose publisher is seen, for those nodes' "ready" up to
  --startup-timeout; then --settle (0.5 s) for the SLAM's side of discovery.
- One thread for the player's node: it handles what arrives (answers, maps, ready) while it
  waits, in its own thread (pump()), instead of a spinner thread handing each pose over
  through a lock: a thread switch per scan cost more CPU than the pose itself.
- The poses: every pose received (pose_sources.py, any pose type) goes to the recorder, in
  arrival order (with "tf", the last pose at the end): handed over in memory in the harness
  process, or with --poses-out FILE as a TUM line, flushed every 0.25 s and at the end, for a
  recorder of its own (--poses-from). In a benchmark run the player is the only reader of the
  SLAM's poses: one pose delivery per scan fewer.
- Stall: no pose or map for --stall-timeout-sim seconds of sim time (or, in lockstep, of wall
  time) ends the playback with state "stalled".
- Progress: every second while playing, the status topic gets {state, scans_published,
  last_stamp, ...} and --stats-out the same plus sequence time, wall time and real-time factor
  (the orchestrator's live progress display reads that file).
- End: a latched std_msgs/String on /slam_bench/player/status, JSON {state, scans_published,
  last_stamp, ...}; the same JSON plus latencies goes to --stats-out. It then keeps /clock
  advancing at real-time pace for --linger seconds (so sim-time map timers in the SLAM still
  fire), or until SIGINT/SIGTERM, and exits 0 (3 when stalled, 4 on start-up timeout,
  2 on bad input, 6 when the SLAM sent a malformed pose: core/slam_output.py, the stats'
  `slam_fault` names its topic and field).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
import rclpy.utilities
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan as LaserScanMsg
from std_msgs.msg import Int64, String

from slam_bench import protocol
from slam_bench.core import wire
from slam_bench.core.types import LaserScan, OdomSample, Pose2D
from slam_bench.datasets.perturb import spec as perturb_spec
from slam_bench.datasets.perturb import stream as perturb_stream
from slam_bench.datasets.perturb.spec import PerturbSpec
from slam_bench.datasets.tum import pose_line
from slam_bench.errors import SlamBenchError, SlamOutputError
from slam_bench.nodes import cdr, lifecycle, node_log, qos
from slam_bench.nodes.cdr import header_stamp_ns
from slam_bench.nodes.pose_intake import PoseInbox
from slam_bench.nodes.pose_sources import (
    PoseSource,
    frames_from_args,
    validate_pose_type,
)
from slam_bench.protocol import PlayerExit, PlayerState
from slam_bench.results.atomic import write_json

CLOCK_MIN_STEP_S = 0.025
STREAM_FLUSH_S = 0.25  # wall s between flushes of the pose stream (a killed run keeps it)
PROGRESS_PERIOD_S = 1.0  # wall s between status messages and progress writes while playing
MAP_STORE_WAIT_S = 3.0
READ_AHEAD_EVENTS = 256  # events the reader decodes at a time (see read_ahead)

try:  # tf2_msgs is not on PyPI (setup generates it): /tf only where it imports.
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the installation
    TFMessage = None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="player", description="replay a laser sequence to a SLAM")
    p.add_argument("--sequence", required=True, help="sequence file (bag, CARMEN log, ...)")
    p.add_argument("--reader-options", default="{}", help="JSON keyword arguments of open_sequence")
    p.add_argument("--rate", type=float, default=0.0, help="real-time factor; 0 = lockstep")
    p.add_argument("--start-offset", type=float, default=0.0, help="seconds skipped at the start")
    p.add_argument("--duration", type=float, default=None, help="seconds played (default: all)")
    p.add_argument("--scan-topic", default=protocol.Topics.SCAN)
    p.add_argument("--odom-topic", default=protocol.Topics.ODOM)
    protocol.add_pose_args(p)
    protocol.add_frame_args(p)
    p.add_argument(
        "--laser-frame", default=None, help="frame_id of the scans (default: the reader's)"
    )
    p.add_argument(
        "--startup-timeout",
        type=float,
        default=protocol.DEFAULT_STARTUP_TIMEOUT_S,
        help="wall s for the SLAM to subscribe to /scan (and for its first pose)",
    )
    p.add_argument(
        "--soft-wait",
        type=float,
        default=5.0,
        help="wall s to wait for /odom, pose and map peers once /scan is matched",
    )
    p.add_argument(
        "--settle",
        type=float,
        default=0.5,
        help="wall s to wait after the peers are matched, before the first scan, for "
        "the SLAM's side of discovery (not observable from here)",
    )
    p.add_argument(
        "--wait-ready",
        default="",
        help="comma-separated harness nodes (recorder,evaluator) whose ready topic "
        "to wait for (soft) before playing",
    )
    p.add_argument("--scan-timeout", type=float, default=10.0, help="lockstep: wall s per scan")
    p.add_argument(
        "--stall-timeout-sim",
        type=float,
        default=protocol.DEFAULT_STALL_TIMEOUT_SIM_S,
        help="no pose or map for this long (sim s; wall s in lockstep) = stalled",
    )
    p.add_argument(
        "--linger",
        type=float,
        default=0.0,
        help="after the end, keep /clock advancing this many wall s (or until SIGINT; "
        "in the harness process until SIGINT only: the recorder records until then)",
    )
    p.add_argument("--stats-out", default=None, help="JSON file for the playback statistics")
    p.add_argument(
        "--poses-out",
        default=None,
        help="stream every pose received to this TUM file (the recorder reads it)",
    )
    p.add_argument(
        "--perturb",
        default=None,
        help="JSON mapping of perturbation type to parameters (docs/perturbations.md)",
    )
    p.add_argument("--perturb-seed", type=int, default=0, help="the perturbations' RNG seed")
    p.add_argument("--perturb-iteration", type=int, default=0, help="and the run's iteration")
    return p


class PlayerNode(Node):
    """Publishers of the replayed streams and the watchers of the SLAM's answers."""

    def __init__(self, args: argparse.Namespace, inbox: PoseInbox | None = None) -> None:
        super().__init__("slam_bench_player", **qos.HARNESS_NODE_OPTIONS)
        self.scan_pub = self.create_publisher(LaserScanMsg, args.scan_topic, qos.sensor_qos())
        self.odom_pub = self.create_publisher(Odometry, args.odom_topic, qos.sensor_qos())
        self.clock_pub = self.create_publisher(Clock, protocol.Topics.CLOCK, qos.clock_qos())
        self.status_pub = self.create_publisher(
            String, protocol.PLAYER_STATUS_TOPIC, qos.latched_qos()
        )
        self.tf_pub = self.tf_static_pub = None
        if TFMessage is not None:
            self.tf_pub = self.create_publisher(TFMessage, protocol.Topics.TF, qos.sensor_qos(100))
            self.tf_static_pub = self.create_publisher(
                TFMessage, protocol.Topics.TF_STATIC, qos.latched_qos()
            )
        self.tf_answers = args.pose_type == protocol.TF_POSE_TYPE
        # The poses, for the recorder: handed over in memory (`inbox`, the harness process) or
        # streamed to a file (--poses-out, a recorder of its own): the player receives every
        # pose anyway, and a second subscriber (the recorder's) would cost CPU per scan.
        self.inbox = inbox
        self.stream = open(args.poses_out, "w", encoding="utf-8") if args.poses_out else None
        self.poses_written = 0
        self.poses_streamed = 0  # of them, handed over or flushed to the file
        self.stream_flushed = time.monotonic()
        self.stream_closed = False
        self.poses = PoseSource(
            self,
            args.pose_type,
            args.pose_topic,
            on_answer=self._on_answer,
            on_pose=self._on_pose if self.stream is not None or inbox is not None else None,
            frames=frames_from_args(args),
            on_invalid=self._on_invalid,
        )
        self.slam_fault: str | None = None  # the SLAM's first malformed pose (slam_output.py)
        self.map_sub = self.create_subscription(
            OccupancyGridMsg, args.map_topic, self._on_map, qos.map_qos(), raw=True
        )
        self.spinner = lifecycle.new_executor()  # spun by pump(), in the player's one thread
        self.spinner.add_node(self)
        self.ready: set[str] = set()
        # Stamp (ns) of the last map the recorder has stored, when it is waited for; of the last
        # map this player saw; and the one stamp it gave up waiting for (the recorder missed it).
        self.map_written_ns: int | None = None
        self.map_seen_ns = -1
        self.map_given_up_ns = -1
        if "recorder" in args.wait_ready.split(","):
            self.map_written_ns = -1
            self.create_subscription(
                Int64, protocol.MAPS_WRITTEN_TOPIC, self._on_written, qos.latched_qos()
            )
        for name in filter(None, args.wait_ready.split(",")):
            self.create_subscription(
                String,
                protocol.ready_topic(name),
                partial(self._on_ready, name),
                qos.latched_qos(),
            )
        self.sent_wall: dict[int, float] = {}  # scan stamp ns -> perf_counter at publish
        self.latencies_s: list[float] = []
        self.answered: set[int] = set()
        self.max_pose_ns_since_publish = -1
        self.poses_received = 0
        self.maps_received = 0
        self.last_activity_wall = time.monotonic()
        self.last_activity_clock: float | None = None
        self.clock = -float("inf")
        self.clock_published = -float("inf")
        self.clock_messages = 0

    # --- watchers (called from pump()) ----------------------------------------------------
    def pump(self, timeout_s: float) -> None:
        """Handle one arrived message, waiting at most timeout_s for one."""
        self.spinner.spin_once(timeout_sec=max(0.0, timeout_s))

    def pump_until(self, deadline: float, stop: lifecycle.StopFlag) -> bool:
        """Handle messages until time.monotonic() reaches deadline; False if stopped first."""
        while not stop.is_set():
            left = deadline - time.monotonic()
            if left <= 0:
                return True
            self.pump(min(left, 0.1))
        return False

    def _on_answer(self, ns: int) -> None:
        now = time.perf_counter()
        # A pose answers the scan of its stamp; a map->odom transform every scan up to its
        # stamp (a TF publisher need not stamp with the scan's stamp exactly).
        stamps = [k for k in self.sent_wall if k <= ns] if self.tf_answers else [ns]
        for k in stamps:
            sent = self.sent_wall.pop(k, None)
            if sent is not None:
                self.latencies_s.append(now - sent)
                self.answered.add(k)
        self.max_pose_ns_since_publish = max(self.max_pose_ns_since_publish, ns)
        self.poses_received += 1
        self._activity()

    def _on_invalid(self, exc: SlamOutputError) -> None:
        """The playback ends at the next event (or wait) with the SLAM's fault as its reason."""
        self.slam_fault = self.slam_fault or str(exc)

    def _on_pose(self, ns: int, p: Pose2D) -> None:
        self.poses_written += 1
        if self.inbox is not None:
            self.inbox.put(ns, p)
            self.poses_streamed = self.poses_written
        if self.stream is not None:
            self.stream.write(pose_line(ns, p.x, p.y, p.yaw))
            if time.monotonic() - self.stream_flushed >= STREAM_FLUSH_S:
                self.flush_stream()

    def flush_stream(self) -> None:
        """What was written reaches the file (the recorder reads complete lines only)."""
        if self.stream is not None and not self.stream.closed:
            self.stream.flush()
            self.poses_streamed = self.poses_written
            self.stream_flushed = time.monotonic()

    def close_stream(self) -> None:
        """The end: with pose type "tf", the last map->odom pose is final only now."""
        if self.stream_closed:
            return
        self.stream_closed = True
        if self.stream is not None or self.inbox is not None:
            self.poses.flush()
        self.flush_stream()
        if self.stream is not None:
            self.stream.close()

    def _on_ready(self, name: str, _msg: String) -> None:
        self.ready.add(name)

    def _on_written(self, msg: Int64) -> None:
        self.map_written_ns = max(int(msg.data), self.map_written_ns or -1)

    def _on_map(self, raw: bytes) -> None:
        self.map_seen_ns = max(self.map_seen_ns, header_stamp_ns(raw))
        self.maps_received += 1
        self._activity()

    def _activity(self) -> None:
        """Something the SLAM sent (or, once, the benefit of the doubt): resets stall timers."""
        self.last_activity_wall = time.monotonic()
        self.last_activity_clock = self.clock

    # --- publishing (main thread) --------------------------------------------------------
    def advance_clock(self, stamp: float, force: bool = True) -> None:
        """Move sim time forward (never back). Unforced moves (odometry events) are published
        at most every CLOCK_MIN_STEP_S of sim time, as `ros2 bag play --clock` does at 40 Hz:
        every subscriber pays per /clock message, and scans always carry their own."""
        self.clock = max(self.clock, stamp)
        due = self.clock - self.clock_published
        if due <= 0 or (not force and due < CLOCK_MIN_STEP_S):
            return
        self.clock_published = self.clock
        # Only for a reader of /clock (a SLAM on sim time; the built-ins take their time from
        # the stamps): a publish costs ~60 µs of CPU here even with no one listening.
        if self.clock_pub.get_subscription_count() == 0:
            return
        self.clock_messages += 1
        self.clock_pub.publish(cdr.clock(wire.header_ns(self.clock)))

    # The streams go out as CDR bytes built by cdr.py (what rclpy would serialize, tested):
    # filling message objects cost most of the player's per-event CPU.
    def publish_scan(self, scan: LaserScan, frame_id: str | None) -> None:
        ns = wire.header_ns(scan.stamp)
        raw = cdr.laser_scan(
            ns,
            frame_id or scan.frame_id,
            scan.angle_min,
            scan.angle_max,
            scan.angle_increment,
            scan.range_min,
            scan.range_max,
            scan.ranges,
        )
        self.sent_wall[ns] = time.perf_counter()
        self.max_pose_ns_since_publish = -1
        self.scan_pub.publish(raw)

    def publish_odom(self, odom: OdomSample, odom_frame: str, base_frame: str) -> None:
        ns = wire.header_ns(odom.stamp)
        self.odom_pub.publish(cdr.odometry(ns, odom_frame, base_frame, odom.x, odom.y, odom.yaw))
        # odom -> base on /tf only for a reader of /tf (a SLAM that takes odometry from tf, the
        # harness's nodes with pose type "tf"): the built-ins read /odom, and each publish
        # costs the player CPU even with no one listening.
        if self.tf_pub is not None and self.tf_pub.get_subscription_count() > 0:
            self.tf_pub.publish(
                cdr.tf_message(ns, odom_frame, base_frame, odom.x, odom.y, odom.yaw)
            )

    def publish_static_laser(self, laser_pose: Pose2D, base_frame: str, laser_frame: str) -> None:
        if self.tf_static_pub is None:
            return
        self.tf_static_pub.publish(
            cdr.tf_message(
                wire.header_ns(max(self.clock, 0.0)),
                base_frame,
                laser_frame,
                laser_pose.x,
                laser_pose.y,
                laser_pose.yaw,
            )
        )

    def publish_status(self, status: protocol.PlayerSummary) -> None:
        self.status_pub.publish(String(data=json.dumps(status)))

    def wait_answer(self, ns: int, timeout_s: float, stop: lifecycle.StopFlag) -> bool:
        """Lockstep: wait until the pose of the scan stamped `ns` (or a later one) arrives."""
        deadline = time.monotonic() + timeout_s
        while not (ns in self.answered or self.max_pose_ns_since_publish >= ns):
            left = deadline - time.monotonic()
            if left <= 0 or stop.is_set() or self.slam_fault is not None:
                return False
            self.pump(min(left, 0.1))
        self.answered.discard(ns)
        # Lockstep also waits (briefly) for the recorder to store the newest map, so "as
        # fast as possible" does not outrun it and drop map updates (a SLAM keeps only a
        # few). A map the recorder never gets (it missed it) is waited for once, not per scan.
        map_deadline = time.monotonic() + MAP_STORE_WAIT_S
        while (
            self.map_written_ns is not None
            and self.map_written_ns < self.map_seen_ns
            and self.map_seen_ns != self.map_given_up_ns
        ):
            left = map_deadline - time.monotonic()
            if left <= 0 or stop.is_set():
                self.map_given_up_ns = self.map_seen_ns
                break
            self.pump(min(left, 0.1))
        return True


class Playback:
    """The replay loop and its bookkeeping (main thread)."""

    def __init__(
        self, node: PlayerNode, args: argparse.Namespace, stop: lifecycle.StopFlag
    ) -> None:
        self.node, self.args, self.stop = node, args, stop
        self.state = PlayerState.STARTING
        self.reason: str | None = None
        self.scans_published = 0
        self.odom_published = 0
        self.scans_timed_out = 0
        self.first_stamp: float | None = None
        self.last_stamp: float | None = None
        self.first_clock: float | None = None
        self.wall_start = 0.0
        self.wall_end = 0.0

    def wait_for_peers(self) -> bool:
        """Hard: the SLAM's /scan subscription. Soft: /odom, the pose publisher, pose and map
        subscribers."""
        a, n = self.args, self.node
        deadline = time.monotonic() + a.startup_timeout
        while n.scan_pub.get_subscription_count() < 1:
            if time.monotonic() > deadline or self.stop.is_set():
                return False
            time.sleep(0.01)
        soft_deadline = min(deadline, time.monotonic() + a.soft_wait)
        wanted = set(filter(None, a.wait_ready.split(",")))
        checks = [
            lambda: n.odom_pub.get_subscription_count() >= 1,
            n.poses.matched,
            lambda: wanted <= n.ready,
        ]
        while not all(c() for c in checks) and time.monotonic() < deadline:
            if self.stop.is_set():
                return False
            # Past the soft wait, keep waiting only for our own nodes to match a pose publisher
            # that exists: they will (discovery can take seconds on a loaded machine), and
            # poses sent before they do are lost. A SLAM without /odom or a pose publisher yet
            # is not waited for.
            if time.monotonic() >= soft_deadline and not (
                n.poses.matched() and not wanted <= n.ready
            ):
                break
            n.pump(0.01)
        missing = [i for i, c in enumerate(checks) if not c()]
        if missing:
            names = ["/odom subscriber", "pose publisher", f"ready of {sorted(wanted - n.ready)}"]
            node_log.warning(n, "starting without: " + ", ".join(names[i] for i in missing))
        # Matching is seen from our side only: the SLAM's pose publisher matches our (and the
        # recorder's) subscription when *it* has our announcement, which no API here shows. A
        # pose it sends before that is lost, and in lockstep a lost first pose costs the whole
        # start-up timeout and ends the run as stalled (seen in CI). Give discovery a moment.
        return n.pump_until(time.monotonic() + a.settle, self.stop)

    def run(self, events: Any, laser_pose: Pose2D) -> int:
        a, n = self.args, self.node
        n.publish_status(self.summary())
        if not self.wait_for_peers():
            self.state, self.reason = (
                PlayerState.STARTUP_TIMEOUT,
                (f"the SLAM did not subscribe to {a.scan_topic} within {a.startup_timeout:g} s"),
            )
            return PlayerExit.STARTUP
        self.state = PlayerState.PLAYING
        n.publish_status(self.summary())
        self._write_stats()
        lockstep = a.rate <= 0
        outstanding: int | None = None
        window_start = window_end = None
        pre_window_odom: OdomSample | None = None
        clock0 = wall0 = None
        last_status = time.monotonic()
        for ev in events:
            if self.stop.is_set():
                self.state, self.reason = PlayerState.INTERRUPTED, "signal"
                return PlayerExit.OK
            if window_start is None:
                window_start = ev.stamp + a.start_offset
                window_end = None if a.duration is None else window_start + a.duration
            # The window in log order: it opens at the first event stamped at or after
            # window_start and closes at the first one stamped after window_end. In between,
            # everything plays as logged, also events whose stamps go back (intel-raw-part),
            # as in a whole replay.
            if clock0 is None and ev.stamp < window_start:
                if isinstance(ev, OdomSample):
                    pre_window_odom = ev
                continue
            if window_end is not None and ev.stamp > window_end:
                break
            if clock0 is None:
                clock0, wall0 = ev.stamp, time.monotonic()
                self.first_clock, self.wall_start = clock0, wall0
                n.advance_clock(ev.stamp)
                if pre_window_odom is not None:
                    n.publish_odom(pre_window_odom, a.odom_frame, a.base_frame)
                    self.odom_published += 1
                    n.last_activity_clock = n.clock
            if isinstance(ev, LaserScan) and lockstep and outstanding is not None:
                timeout = a.startup_timeout if self.scans_published == 1 else a.scan_timeout
                if not n.wait_answer(outstanding, timeout, self.stop):
                    self.scans_timed_out += 1
                    if self.scans_published == 1:
                        # The first pose may have been lost to discovery, not never sent: the
                        # second scan gets its own scan_timeout before the SLAM is stalled.
                        n._activity()
            if not lockstep:
                target = wall0 + (max(ev.stamp, n.clock) - clock0) / a.rate
                n.pump_until(target, self.stop)
            if n.slam_fault is not None:
                return self._slam_fault()
            if self._stalled(lockstep):
                return PlayerExit.STALLED
            n.advance_clock(ev.stamp, force=isinstance(ev, LaserScan))
            if n.last_activity_clock is None:
                n.last_activity_clock = n.clock
            if isinstance(ev, LaserScan):
                if self.scans_published == 0:
                    n.publish_static_laser(laser_pose, a.base_frame, a.laser_frame or ev.frame_id)
                n.publish_scan(ev, a.laser_frame)
                outstanding = wire.header_ns(ev.stamp)
                self.scans_published += 1
                self.first_stamp = ev.stamp if self.first_stamp is None else self.first_stamp
                self.last_stamp = ev.stamp
                if time.monotonic() - last_status >= PROGRESS_PERIOD_S:
                    n.publish_status(self.summary())
                    self._write_progress()
                    last_status = time.monotonic()
            else:
                n.publish_odom(ev, a.odom_frame, a.base_frame)
                self.odom_published += 1
        if lockstep and outstanding is not None:
            timeout = a.startup_timeout if self.scans_published == 1 else a.scan_timeout
            if not n.wait_answer(outstanding, timeout, self.stop):
                self.scans_timed_out += 1
        elif outstanding is not None:
            self._wait_backlog()
        if n.slam_fault is not None:
            return self._slam_fault()
        self.wall_end = time.monotonic()
        if self.scans_published == 0:
            self.state, self.reason = PlayerState.FINISHED, "no scans in the played window"
        else:
            self.state = PlayerState.FINISHED
        return PlayerExit.OK

    def _slam_fault(self) -> int:
        self.wall_end = time.monotonic()
        self.state, self.reason = PlayerState.FAILED, self.node.slam_fault
        return PlayerExit.SLAM_OUTPUT

    def _wait_backlog(self) -> None:
        """Rate mode: a SLAM slower than the rate is still working through its queue when the
        last scan goes out; wait for its poses while they keep coming (at most --scan-timeout
        without one), so the statistics cover every scan."""
        n = self.node
        while n.sent_wall and not self.stop.is_set() and n.slam_fault is None:
            if time.monotonic() - n.last_activity_wall > self.args.scan_timeout:
                break
            n.pump(0.1)

    def _stalled(self, lockstep: bool) -> bool:
        a, n = self.args, self.node
        if n.last_activity_clock is None:
            return False
        sim_idle = n.clock - n.last_activity_clock
        wall_idle = time.monotonic() - n.last_activity_wall
        if sim_idle > a.stall_timeout_sim or (
            lockstep and wall_idle > a.stall_timeout_sim and self.scans_published > 1
        ):
            self.wall_end = time.monotonic()
            self.state = PlayerState.STALLED
            self.reason = (
                f"no pose or map for {sim_idle:.1f} s of sim time "
                f"({wall_idle:.1f} s wall) after {self.scans_published} scans"
            )
            return True
        return False

    def summary(self) -> protocol.PlayerSummary:
        return {
            "state": self.state,
            "reason": self.reason,
            # the SLAM's first malformed pose (its topic and field), which failed the run
            "slam_fault": self.node.slam_fault,
            "scans_published": self.scans_published,
            "odom_published": self.odom_published,
            "first_stamp": self.first_stamp,
            "last_stamp": self.last_stamp,
            "last_clock": self.node.clock if self.node.clock > -float("inf") else None,
        }

    def stats(self) -> protocol.PlayerStats:
        n = self.node
        lat = np.array(n.latencies_s, dtype=np.float64) * 1e3
        poses, maps = n.poses_received, n.maps_received
        wall = (
            max(0.0, (self.wall_end or time.monotonic()) - self.wall_start)
            if self.wall_start
            else 0.0
        )
        duration = (n.clock - self.first_clock) if self.first_clock is not None else 0.0
        return {
            **self.summary(),
            "rate": self.args.rate,
            "scans_timed_out": self.scans_timed_out,
            "clock_messages": n.clock_messages,
            "poses_received": poses,
            # poses handed to the recorder (or flushed to --poses-out): what it must hold at the end
            "poses_streamed": n.poses_streamed,
            "maps_received": maps,
            "sequence_duration_s": duration,
            "playback_wall_s": wall,
            "real_time_factor": (duration / wall) if wall > 0 else None,
            "per_scan_latency_ms": {
                "median": float(np.median(lat)) if len(lat) else None,
                "p95": float(np.percentile(lat, 95)) if len(lat) else None,
                "mean": float(lat.mean()) if len(lat) else None,
                "max": float(lat.max()) if len(lat) else None,
                "n": int(len(lat)),
            },
        }

    def _write_stats(self) -> None:
        if self.args.stats_out:
            write_json(Path(self.args.stats_out), self.stats())

    def progress(self) -> protocol.PlayerStats:
        """What the stats file holds while playing (the orchestrator's live progress reads it,
        docs/results-layout.md): the summary, sequence time and wall time so far; no latency
        percentiles, which cost O(scans) each."""
        n = self.node
        wall = time.monotonic() - self.wall_start if self.wall_start else 0.0
        played = (n.clock - self.first_clock) if self.first_clock is not None else 0.0
        return {
            **self.summary(),
            "rate": self.args.rate,
            "sequence_time_s": played,
            "playback_wall_s": wall,
            "real_time_factor": (played / wall) if wall > 0 else None,
        }

    def _write_progress(self) -> None:
        self.node.flush_stream()
        out = Path(self.args.stats_out) if self.args.stats_out else None
        # not durable: rewritten every second, replaced at the end; not into a folder that was
        # deleted under the run (writing would recreate it)
        if out is not None and out.parent.is_dir():
            write_json(out, self.progress(), durable=False)

    def finish(self) -> None:
        self.node.flush_stream()
        self._write_stats()
        self.node.publish_status(self.summary())

    def fail_input(self, exc: SlamBenchError) -> int:
        """The sequence could not be read on the way: said in the stats and on stderr."""
        self.state, self.reason = PlayerState.FAILED, str(exc)
        self.finish()
        print(f"player: error: {exc}", file=sys.stderr)
        return PlayerExit.INPUT

    def linger(self, until_stopped: bool = False) -> None:
        """Keep sim time moving at real-time pace after the end, until --linger s or a signal
        (only the signal with `until_stopped`: a recorder in this process records until then,
        as one of its own would)."""
        n = self.node
        end = float("inf") if until_stopped else time.monotonic() + self.args.linger
        base = n.clock if n.clock > -float("inf") else 0.0
        t0 = time.monotonic()
        while not self.stop.is_set() and time.monotonic() < end:
            n.advance_clock(base + (time.monotonic() - t0))
            n.pump_until(min(end, time.monotonic() + 0.1), self.stop)
            n.flush_stream()  # poses that still come (rate mode, a SLAM's late answers)
            if n.slam_fault is not None and self.state != PlayerState.FAILED:
                self._slam_fault()  # a malformed late pose fails the run too: say so now
                self._write_stats()


def read_ahead(events: Iterable[Any], batch: int = READ_AHEAD_EVENTS) -> Iterator[Any]:
    """The events, decoded `batch` at a time: the reader's Python runs in a tight loop, warm in
    the caches, instead of one event between two DDS sends and a wait for the SLAM; the memory
    stays bounded (a batch of events, not the sequence). A reader error (a damaged record)
    comes after the events read before it, as it would unbatched."""
    it = iter(events)
    while True:
        chunk: list[Any] = []
        try:
            for event in it:
                chunk.append(event)
                if len(chunk) == batch:
                    break
            else:
                yield from chunk
                return
        except Exception:
            yield from chunk
            raise
        yield from chunk


def open_from_args(args: argparse.Namespace) -> Any:
    """The sequence of --sequence with --reader-options."""
    from slam_bench.datasets.open import open_sequence

    try:
        options = json.loads(args.reader_options)
    except ValueError as exc:
        raise SlamBenchError(f"--reader-options is not valid JSON: {exc}") from None
    if not isinstance(options, dict):
        raise SlamBenchError("--reader-options must be a JSON object")
    return open_sequence(args.sequence, hash_sources=False, **options)


def perturbation(args: argparse.Namespace) -> PerturbSpec:
    """The perturbations of --perturb, checked (ConfigError, one line)."""
    if args.perturb is None:
        return perturb_spec.NONE
    try:
        raw = json.loads(args.perturb)
    except ValueError as exc:
        raise SlamBenchError(f"--perturb is not valid JSON: {exc}") from None
    return perturb_spec.parse(raw, "--perturb")


def open_checked(args: argparse.Namespace, prog: str) -> Any | None:
    """The sequence to play, its pose type and perturbations checked; None after a one-line
    error on stderr."""
    try:
        seq = open_from_args(args)
        validate_pose_type(args.pose_type)
        perturbation(args)
    except (SlamBenchError, TypeError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return None
    return seq


def main(argv: list[str] | None = None) -> int:
    """The player alone (by hand, or with a recorder of its own reading --poses-out): a
    benchmark run composes it with the recorder in nodes/harness.py."""
    argv = sys.argv if argv is None else argv
    args = build_parser().parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    seq = open_checked(args, "player")
    if seq is None:
        return PlayerExit.INPUT
    stop = lifecycle.init_ros(argv)
    node = PlayerNode(args)
    playback = Playback(node, args, stop)
    code: int = PlayerExit.OK
    try:
        code = play(playback, seq)
        if code == PlayerExit.OK and playback.state == PlayerState.FINISHED:
            playback.linger()
    except SlamBenchError as exc:
        code = playback.fail_input(exc)
    finally:
        stop.set()
        try:
            node.close_stream()
        finally:
            node.spinner.shutdown(timeout_sec=0.5)
            lifecycle.shutdown(node)
    return code


def play(playback: Playback, seq: Any) -> int:
    """Play the sequence, write the final stats and log their summary: the exit code."""
    a, spec = playback.args, perturbation(playback.args)
    events = perturb_stream.perturb_events(seq.events(), spec, a.perturb_seed, a.perturb_iteration)
    code = playback.run(read_ahead(events), perturb_stream.laser_pose(spec, seq.laser_pose))
    playback.finish()
    st = playback.stats()
    node_log.info(
        playback.node,
        f"{st['state']}: {st['scans_published']} scans, {st['poses_received']} poses, "
        f"RTF {st['real_time_factor']}, latency {st['per_scan_latency_ms']}",
    )
    return code


if __name__ == "__main__":
    sys.exit(main())
