"""The recorder: stores what the SLAM under test publishes, in the run folder (results/layout.py).

`python -m slam_bench.nodes.recorder --output-dir RUN_DIR [--pose-topic T] [--pose-type TYPE]
 [--map-topic /map] [--map-mode scale|trinary] [--evaluate [--reference TUM] [--relations FILE]
 [--params JSON] [--period 1.0]]`

- every /map update -> maps/map_NNNN.png + .yaml (map_server format, lossless 8-bit grey PNG,
  its stamp in the YAML), thinned evenly to stay within --map-budget-bytes
  (results/map_budget.py: the first and the latest update always stay);
- every pose (pose_sources.py: a pose message, or map->odom TF composed with the player's
  odom->base_link) -> a line streamed to logs/recorder.trajectory.partial.tum (flushed every
  0.25 s, so a killed run keeps what it had), and trajectory.tum written atomically at the end;
  in a benchmark run (nodes/harness.py) the player hands them over in memory instead of the
  recorder subscribing: the player receives them anyway, and each more subscriber of the pose
  output costs CPU per scan; by hand, --poses-from FILE reads a player's --poses-out stream
  every 0.25 s;
- at the end (SIGINT/SIGTERM): map.pgm + map.yaml (the last map) and map_evolution.gif (up to
  --gif-max-frames updates on one canvas, downscaled as they arrived: map_evolution.py), then
  exit 0;
- the SLAM's final trajectory, if it publishes one (nav_msgs/Path on --final-trajectory-topic,
  latched; the last message received wins) -> trajectory_final.tum at the end;
- logs/recorder.maps.tsv: a line per map update received (index, stamp, width, height, bytes
  written), thinned or not;
- "ready" (latched, protocol.ready_topic, which a lockstep player waits for): the poses can
  no longer be missed (their subscription matched, or at once with --poses-from) and every
  /map publisher the graph shows is matched to ours (at most MAP_MATCH_GRACE_S once the SLAM
  is up), so the first maps are not lost to discovery;
- logs/recorder.state.json (atomic, after each map and at the end): counts, the last map
  stamp, which run.py reads to know the final map has arrived, `map_storage` (how many
  updates were kept of how many, MapBudget.summary), which run.json carries, and `slam_input`
  (a built-in SLAM's counts of the scans and odometry it received, protocol.SLAM_INPUT_TOPIC),
  which run.py compares with what the player sent.

With --evaluate the recorder is the evaluator too (a benchmark run: run.py starts one process
for both): the evaluator's live metrics (evaluator.LiveMetrics, on this node, fed with the poses
and maps received here) and, after the files above, its final evaluation (metrics.json; exit 1
when it failed, as the evaluator's). One process instead of two saves a Python and ROS start-up
(rclpy, numpy, a DDS participant: ~1 s of CPU on the 2-core test machine), one more /map
subscriber for the SLAM to send every map to, and the evaluator's wake-ups.

Maps are written in map_server's "scale" mode by default: the metrics work on the
probabilities the SLAM published, which "trinary" would collapse to three values.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import sys
import time
from pathlib import Path
from typing import NoReturn

import numpy as np
import rclpy
import rclpy.utilities
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Path as PathMsg
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Int64, String

from slam_bench import protocol
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.slam_output import check_input_counts
from slam_bench.core.types import Pose2D, Trajectory
from slam_bench.core.wire import ns_to_stamp
from slam_bench.datasets.tum import pose_line, write_tum
from slam_bench.errors import ConfigError, SlamBenchError, SlamOutputError
from slam_bench.nodes import lifecycle, node_log, qos
from slam_bench.nodes.evaluator import (
    LiveMetrics,
    add_evaluation_args,
    check_evaluation_args,
    run_final_evaluation,
)
from slam_bench.nodes.map_evolution import MapEvolution
from slam_bench.nodes.pose_intake import PoseInbox, PoseIntake
from slam_bench.nodes.pose_sources import frames_from_args, validate_pose_type
from slam_bench.nodes.ros_conversions import checked_grid, checked_path_poses
from slam_bench.results import layout
from slam_bench.results.atomic import write_json
from slam_bench.results.map_budget import DEFAULT_BUDGET_BYTES, MapBudget

STATE_FILE = protocol.RECORDER_STATE  # in logs/
PARTIAL_TRAJECTORY = protocol.RECORDER_PARTIAL_TRAJECTORY  # in logs/
# Wall s "ready" waits, once the SLAM is in the graph, for its /map publisher to match ours: one
# whose QoS cannot match (a volatile /map) must not hold the start up for long.
MAP_MATCH_GRACE_S = 5.0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="recorder", description="store the maps and poses of a SLAM")
    p.add_argument("--output-dir", required=True, help="the run folder")
    protocol.add_pose_args(p)
    protocol.add_frame_args(p)
    p.add_argument(
        "--scan-topic",
        default=protocol.Topics.SCAN,
        help="the SLAM's scan input: its subscriber there says the SLAM is up",
    )
    p.add_argument(
        "--final-trajectory-topic",
        default=protocol.Topics.FINAL_TRAJECTORY,
        help="where the SLAM may publish its final trajectory (nav_msgs/Path)",
    )
    p.add_argument("--map-mode", default="scale", choices=("scale", "trinary"))
    p.add_argument(
        "--map-budget-bytes",
        type=int,
        default=DEFAULT_BUDGET_BYTES,
        help="bytes the intermediate maps may take (0: keep every one)",
    )
    p.add_argument(
        "--max-map-cells",
        type=int,
        default=0,
        help="a map of more cells fails the run (0: no limit)",
    )
    p.add_argument("--gif-max-px", type=int, default=480, help="longest side of the GIF")
    p.add_argument("--gif-max-frames", type=int, default=150)
    p.add_argument("--gif-frame-ms", type=int, default=120)
    p.add_argument(
        "--poses-from",
        default=None,
        help="the poses from this TUM file the player streams (its --poses-out) "
        "instead of subscribing to the pose output",
    )
    p.add_argument(
        "--evaluate",
        action="store_true",
        help="also be the evaluator: live metrics, and metrics.json at the end",
    )
    add_evaluation_args(p)
    return p


class RecorderNode(Node):
    def __init__(self, args: argparse.Namespace, inbox: PoseInbox | None = None) -> None:
        super().__init__("slam_bench_recorder", **qos.HARNESS_NODE_OPTIONS)
        self.args = args
        self.dir = Path(args.output_dir)
        (self.dir / layout.MAPS_DIR).mkdir(parents=True, exist_ok=True)
        (self.dir / layout.LOGS_DIR).mkdir(parents=True, exist_ok=True)
        # raw: a map's header is checked (slam_output.py) before its cells are copied anywhere
        self.map_sub = self.create_subscription(
            OccupancyGridMsg, args.map_topic, self._on_map, qos.map_qos(5), raw=True
        )
        self.slam_fault: str | None = None  # the SLAM's first malformed message: run failed
        self.frames = frames_from_args(args)
        self.slam_seen: float | None = None  # monotonic s when the SLAM's /scan reader appeared
        # the poses: handed over by the player in the same process (a benchmark run, `inbox`),
        # streamed by another process (--poses-from), else subscribed
        self.intake = PoseIntake(
            self,
            args,
            "recorder",
            on_pose=self._stream_pose,
            also_ready=self._map_matched,
            inbox=inbox,
        )
        self.pose_log = self.intake.log
        self.stream = (
            open(self.dir / layout.LOGS_DIR / PARTIAL_TRAJECTORY, "w", encoding="utf-8")
            if self.intake.streams_own_file
            else None
        )
        self.maps_log = open(
            self.dir / layout.LOGS_DIR / layout.MAP_UPDATES_LOG, "w", encoding="utf-8"
        )
        self.maps_log.write("index\tstamp\twidth\theight\tbytes\n")
        self.evolution = MapEvolution(args.gif_max_px, args.gif_max_frames, args.gif_frame_ms)
        self.budget = MapBudget(args.map_budget_bytes)
        self.last_map_stamp: float | None = None
        self.last_grid: OccupancyGrid | None = None
        self.map_write_s = 0.0
        self.final: list[tuple[int, Pose2D]] | None = None  # the SLAM's final trajectory
        self.finals_received = 0
        self.create_subscription(
            PathMsg, args.final_trajectory_topic, self._on_final, qos.map_qos(1)
        )
        self.slam_input: protocol.SlamInput | None = None  # a built-in SLAM's counts
        self.create_subscription(
            String, protocol.SLAM_INPUT_TOPIC, self._on_slam_input, qos.latched_qos()
        )
        # the stamp (ns) of each map once it is on disk: a lockstep player waits for it
        self.written_pub = self.create_publisher(
            Int64, protocol.MAPS_WRITTEN_TOPIC, qos.latched_qos()
        )
        self._state_written: tuple[int, ...] = (-1, -1)
        self.create_timer(0.25, self._on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        # the evaluator's live metrics on the same poses (--evaluate)
        self.live = LiveMetrics(self, args, self.intake) if args.evaluate else None

    def progress(self) -> int:
        return self.intake.progress() + self.budget.received + self.finals_received

    def _map_matched(self) -> bool:
        """Every /map publisher the graph shows is matched to our subscription, once the SLAM is
        up (its pose publisher matched ours, or with --poses-from its /scan subscriber is seen;
        the built-ins create /map before both): maps sent before the match are lost but what
        the SLAM's history keeps, and with --poses-from nothing else held "ready" back (the
        player starts on it). At most MAP_MATCH_GRACE_S after the SLAM appeared; a SLAM
        without a /map publisher yet is not waited for."""
        if self.slam_seen is None:
            # asked only once the poses are ready: subscribed, that is the SLAM's match
            if not self.intake.subscribed and self.count_subscribers(self.args.scan_topic) == 0:
                return False
            self.slam_seen = time.monotonic()
        known = self.count_publishers(self.args.map_topic)
        return (
            self.map_sub.get_publisher_count() >= known
            or time.monotonic() - self.slam_seen > MAP_MATCH_GRACE_S
        )

    def _counts(self) -> tuple[int, ...]:
        return (
            self.intake.received(),
            len(self.pose_log),
            self.budget.received,
            self.finals_received,
        )

    def _on_tick(self) -> None:
        self.intake.poll()
        if self._state_written != self._counts():
            if self.stream is not None:
                self.stream.flush()
            self.write_state(done=False)

    def _stream_pose(self, ns: int, p: Pose2D) -> None:
        """A pose from the topic or the player (already in the log) -> the partial TUM file a
        killed run keeps."""
        assert self.stream is not None, "poses not on disk yet are streamed"
        self.stream.write(pose_line(ns, p.x, p.y, p.yaw))

    def _fault(self, exc: SlamOutputError) -> None:
        """The SLAM sent something unusable: the run has failed (run.py reads it from the state
        file at once); what was recorded before stays, nothing more of the SLAM's is taken."""
        if self.slam_fault is None:
            self.slam_fault = str(exc)
            node_log.warning(self, self.slam_fault)
            self.write_state(done=False)

    def _on_final(self, msg: PathMsg) -> None:
        if self.slam_fault is not None:
            return
        try:
            self.final = checked_path_poses(msg, self.args.final_trajectory_topic, self.frames)
        except SlamOutputError as exc:
            self._fault(exc)
            return
        self.finals_received += 1

    def _on_slam_input(self, msg: String) -> None:
        if self.slam_fault is not None:
            return
        try:
            counts = json.loads(msg.data)
        except ValueError:
            counts = None
        try:
            self.slam_input = check_input_counts(protocol.SLAM_INPUT_TOPIC, counts)
        except SlamOutputError as exc:
            self._fault(exc)
            return
        self.write_state(done=False)

    def _on_map(self, raw: bytes) -> None:
        from slam_bench.metrics.maps import write_map

        if self.slam_fault is not None or not (self.dir / layout.MAPS_DIR).is_dir():
            return  # the run has failed (a fault, or its folder was deleted under it)
        t0 = time.perf_counter()
        try:
            grid, stamp_ns = checked_grid(raw, self.args.map_topic, self.args.max_map_cells or None)
        except SlamOutputError as exc:
            self._fault(exc)
            return
        if grid.width == 0 or grid.height == 0:
            node_log.warning(self, "empty /map message ignored")
            return
        index = self.budget.received
        name = layout.map_update_name(index)
        files = write_map(
            grid,
            self.dir / layout.MAPS_DIR / f"{name}.yaml",
            mode=self.args.map_mode,
            extra={"index": index, "received_wall": time.time()},
            image_format=layout.MAP_UPDATE_FORMAT,
            durable=False,  # atomic still; two fsyncs per update cost more than the write
        )
        written = sum(f.stat().st_size for f in files)
        self.maps_log.write(f"{index}\t{grid.stamp!r}\t{grid.width}\t{grid.height}\t{written}\n")
        self.maps_log.flush()
        self.budget.add(index, files, written)
        self.evolution.add(index, grid)
        if self.live is not None:
            self.live.add_map(grid.stamp, grid)
        self.last_grid = grid
        self.last_map_stamp = grid.stamp
        self.map_write_s += time.perf_counter() - t0
        # the state file follows on the next tick (its counts changed), not here: a rewrite per
        # map cost ~0.4 ms of CPU (create + rename), and nothing waits for it per map (the
        # lockstep player waits for MAPS_WRITTEN_TOPIC below)
        self.written_pub.publish(Int64(data=stamp_ns))

    def write_state(self, done: bool) -> None:
        self._state_written = self._counts()
        if not done and not (self.dir / layout.LOGS_DIR).is_dir():
            return  # the run folder was deleted: writing would recreate it (the run has failed)
        state: protocol.RecorderState = {
            "done": done,
            "maps": self.budget.received,
            "last_map_stamp": self.last_map_stamp,
            # pose messages (or map->odom transforms) received, comparable with the player's
            # poses_received; trajectory_poses: what trajectory.tum holds so far
            "poses": self.intake.received(),
            "trajectory_poses": len(self.pose_log),
            "last_pose_stamp": self.pose_log.last_stamp,
            "map_write_s": round(self.map_write_s, 3),
            # poses of the SLAM's final trajectory (None: it published none)
            "final_trajectory_poses": None if self.final is None else len(self.final),
            "map_storage": self.budget.summary(),
            "slam_input": self.slam_input,
            # the SLAM's first malformed map, final trajectory or input counts: its topic
            # and field (the run has failed); null while everything was usable
            "slam_fault": self.slam_fault,
        }
        # rewritten 4 times a second while poses come: an fsync only at the end
        write_json(self.dir / layout.LOGS_DIR / STATE_FILE, state, durable=done)

    def finish(self) -> None:
        """Flush everything: trajectory.tum, the final map, the GIF, the state file."""
        from slam_bench.metrics.maps import write_map

        self.intake.finish()
        if self.stream is not None:
            self.stream.close()
        self.maps_log.close()
        if len(self.pose_log):
            write_tum(self.dir / layout.TRAJECTORY, self.pose_log.trajectory())
        if self.final:
            write_tum(
                self.dir / layout.FINAL_TRAJECTORY,
                Trajectory(
                    np.array([ns_to_stamp(ns) for ns, _ in self.final]),
                    np.array([(p.x, p.y) for _, p in self.final]),
                    np.array([p.yaw for _, p in self.final]),
                ),
            )
        if self.last_grid is not None:
            write_map(
                self.last_grid,
                self.dir / layout.FINAL_MAP_YAML,
                mode=self.args.map_mode,
                extra={"index": self.budget.received - 1},
            )
            self.evolution.write(
                self.dir / layout.MAP_GIF, self.last_grid, self.budget.received - 1
            )
        self.write_state(done=True)
        kept = self.budget.summary()
        node_log.info(
            self,
            f"recorded {len(self.pose_log)} poses and {kept['received']} maps"
            f" ({kept['kept']} kept in {layout.MAPS_DIR}/)",
        )


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The recorder's options (argv without the program name), checked: ConfigError or
    ValueError in one line for a bad one (argparse's own complaint too, instead of its exit)."""
    parser = build_parser()

    def refuse(message: str) -> NoReturn:
        raise ValueError(message)

    parser.error = refuse  # type: ignore[method-assign]
    args = parser.parse_args(argv)
    validate_pose_type(args.pose_type)
    check_evaluation_args(args)
    if args.max_map_cells < 0:
        raise ConfigError(f"--max-map-cells must be >= 0 (0: no limit), got {args.max_map_cells}")
    if args.map_budget_bytes < 0:
        raise ConfigError(
            f"--map-budget-bytes must be >= 0 (0: no limit), got {args.map_budget_bytes}"
        )
    return args


class Recording:
    """A recorder node from its start to its evaluation, in its own process (main below) or in
    the run's harness process (nodes/harness.py): whoever spins it calls finish() once spinning
    has stopped, shuts ROS down, then calls evaluate()."""

    def __init__(self, args: argparse.Namespace, inbox: PoseInbox | None = None) -> None:
        self.args = args
        self.opencv_threads = _opencv_threads(1)
        self.node = RecorderNode(args, inbox)
        self.error: str | None = None  # why the files could not be written

    def finish(self) -> None:
        """What is still queued, then every file, then the live metrics' final values; a file
        that cannot be written is said in one line on stderr."""
        try:
            lifecycle.drain(self.node, self.node.progress)
            self.node.finish()
            if self.node.live is not None:
                self.node.live.update(final=True)
        except (SlamBenchError, OSError) as exc:
            self.fail(exc)

    def fail(self, exc: BaseException) -> None:
        """Said in one line; anything but a file or input problem is a bug: its traceback too."""
        self.error = str(exc)
        if not isinstance(exc, (SlamBenchError, OSError)):
            import traceback

            traceback.print_exception(exc, file=sys.stderr)
        print(f"recorder: error: {exc}", file=sys.stderr)

    def evaluate(self) -> protocol.RecorderExit:
        """metrics.json (with --evaluate): OK written, EVALUATION the evaluation failed, FILES
        the recorder could not write its files (nothing to evaluate)."""
        _opencv_threads(self.opencv_threads)  # the final evaluation's large maps gain from them
        if self.error is not None:
            return protocol.RecorderExit.FILES
        _return_free_heap()
        if not self.args.evaluate:
            return protocol.RecorderExit.OK
        return protocol.RecorderExit(run_final_evaluation(self.args, "recorder"))


def _return_free_heap() -> None:
    """Give the heap's free pages back to the system before the final evaluation, whose
    working images (several bytes a map cell) are the run's peak: glibc serves map-sized
    arrays from the heap once one was freed (its mmap threshold rises to it) and keeps what is
    freed there, so the playback's map updates left the process holding memory the evaluation
    then adds to. malloc_trim is glibc's; elsewhere nothing is done."""
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        args = parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    except (ConfigError, ValueError) as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 2
    stop = lifecycle.init_ros(argv)
    recording = None
    try:
        recording = Recording(args)
        lifecycle.spin_until(recording.node, stop)
        recording.finish()
    except (SlamBenchError, OSError) as exc:  # an unreadable --reference, a map not written
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 2
    finally:
        lifecycle.shutdown(recording.node if recording is not None else None)
    return recording.evaluate()


def _opencv_threads(n: int) -> int:
    """Set OpenCV's worker threads, returning the number before. One while recording: a map
    update's resize and LUT are small, and OpenCV's idle workers spin (sched_yield) after each
    parallel call, which cost the recorder ~10 % of its CPU beside a SLAM on the other core."""
    import cv2

    before = int(cv2.getNumThreads())
    cv2.setNumThreads(n)
    return before


if __name__ == "__main__":
    sys.exit(main())
