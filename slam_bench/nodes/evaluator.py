"""The evaluator: live metrics on topics while a run goes, the full evaluation when it ends.

`python -m slam_bench.nodes.evaluator --output-dir RUN_DIR [--reference TUM] [--relations FILE]
 [--params JSON] [--pose-topic T] [--pose-type TYPE] [--map-topic /map] [--period 1.0]
 [--poses-from FILE]`

Poses come (pose_intake.py) from the pose output (pose_sources.py, any pose type), or with
--poses-from from a TUM file another process streams. A benchmark run does neither: the
recorder runs the evaluation in its own process (recorder.py --evaluate, with LiveMetrics and
run_final_evaluation from here), which saves a process start-up, a DDS participant and a /map
subscription per run.

Live (every --period wall seconds, latched, under /slam_bench/):
  ate_rmse (std_msgs/Float64, only with a reference: ATE of the poses so far),
  occupied_proportion (Float64, of the latest map), map_update_rate (Float64, maps per
  sim-time second over the last updates), scans_processed (std_msgs/Int64, poses received),
  status (std_msgs/String, all of the above as JSON plus sim time and counts).
On SIGINT/SIGTERM (when run by hand; a benchmark run evaluates in the recorder) it runs
metrics.evaluate.evaluate_files on the run folder (map.yaml, trajectory.tum, and
trajectory_final.tum where the SLAM published a final trajectory) and exits:
0 when metrics.json was written, 1 when the evaluation failed (one line on stderr).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import rclpy
import rclpy.utilities
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64, Int64, String

from slam_bench import protocol
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import Trajectory
from slam_bench.core.wire import ns_to_stamp
from slam_bench.errors import SlamBenchError
from slam_bench.nodes import lifecycle, qos
from slam_bench.nodes.cdr import header_stamp_ns
from slam_bench.nodes.pose_intake import PoseIntake
from slam_bench.nodes.pose_sources import validate_pose_type
from slam_bench.nodes.ros_conversions import msg_to_grid
from slam_bench.results import layout

TOPIC_PREFIX = "/slam_bench/"
# The live ATE is recomputed over all poses once they have grown by this fraction (and at the
# end): every period instead cost O(poses) per second, i.e. quadratic in the run's length.
LIVE_ATE_GROWTH = 0.1


def add_evaluation_args(p: argparse.ArgumentParser) -> None:
    """What the live and the final evaluation take (the evaluator's and recorder --evaluate's)."""
    p.add_argument("--reference", default=None, help="reference trajectory (TUM)")
    p.add_argument("--relations", default=None, help="Kümmerle relations file")
    p.add_argument("--params", default="{}", help="JSON metric parameters (evaluate_files params)")
    p.add_argument("--period", type=float, default=1.0, help="wall s between live updates")


def check_evaluation_args(args: argparse.Namespace) -> None:
    """ValueError for --params that are not JSON (a start-up check)."""
    json.loads(args.params)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="evaluator", description="live and final SLAM metrics")
    p.add_argument("--output-dir", required=True, help="the run folder")
    add_evaluation_args(p)
    protocol.add_pose_args(p)
    protocol.add_frame_args(p)
    p.add_argument(
        "--poses-from",
        default=None,
        help="live poses from this TUM file another node appends to (the player's "
        "or a recorder's stream) instead of subscribing to the pose output",
    )
    p.add_argument("--no-final", action="store_true", help="live metrics only")
    return p


class LiveMetrics:
    """The live values and their latched topics, on any node: the evaluator's own, or the
    recorder's when one process records and evaluates (a benchmark run: recorder.py
    --evaluate), which hands over its poses and maps instead of subscribing a second time.

    `intake`: the owner's poses, which these measure (polled here when read from a stream)."""

    def __init__(self, node: Node, args: argparse.Namespace, intake: PoseIntake) -> None:
        self.args = args
        self.reference: Trajectory | None = None
        if args.reference:
            from slam_bench.datasets.tum import read_tum

            self.reference = read_tum(Path(args.reference))
        self.intake = intake
        self.poses = intake.log
        self.map_stamps: deque[float] = deque(maxlen=10)
        self.maps_received = 0
        self.latest_map: bytes | OccupancyGrid | None = None  # bytes: deserialized when used
        self.map_dirty = False
        self.values: dict[str, Any] = {
            "ate_rmse": None,
            "occupied_proportion": None,
            "map_update_rate": None,
            "scans_processed": 0,
        }
        self.wall_start = time.monotonic()
        self.pubs = {
            "ate_rmse": node.create_publisher(
                Float64, TOPIC_PREFIX + "ate_rmse", qos.latched_qos()
            ),
            "occupied_proportion": node.create_publisher(
                Float64, TOPIC_PREFIX + "occupied_proportion", qos.latched_qos()
            ),
            "map_update_rate": node.create_publisher(
                Float64, TOPIC_PREFIX + "map_update_rate", qos.latched_qos()
            ),
            "scans_processed": node.create_publisher(
                Int64, TOPIC_PREFIX + "scans_processed", qos.latched_qos()
            ),
        }
        self.status_pub = node.create_publisher(
            String, protocol.EVALUATOR_STATUS_TOPIC, qos.latched_qos()
        )
        self._ate_at = -1  # number of poses the live ATE was last computed on
        node.create_timer(args.period, self.update, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def add_map(self, stamp: float, latest: bytes | OccupancyGrid) -> None:
        """A map update: its stamp, and the map (serialized or converted) for the next update."""
        self.maps_received += 1
        self.map_stamps.append(stamp)
        self.latest_map = latest
        self.map_dirty = True

    def update(self, final: bool = False) -> None:
        """Recompute what changed and publish every live value (cheap: at most once a period)."""
        self.intake.poll()
        v = self.values
        n = len(self.poses)
        v["scans_processed"] = n
        due = n >= self._ate_at * (1 + LIVE_ATE_GROWTH) or final
        if self.reference is not None and n >= 3 and n != self._ate_at and due:
            self._ate_at = n  # ATE over all poses: only when enough are new
            v["ate_rmse"] = self._ate()
        if self.map_dirty and self.latest_map is not None:
            self.map_dirty = False
            from slam_bench.metrics.maps import occupied_proportion  # first map only pays it

            grid = self.latest_map
            if isinstance(grid, bytes):
                grid = msg_to_grid(deserialize_message(grid, OccupancyGridMsg))
            v["occupied_proportion"] = float(occupied_proportion(grid))
        if len(self.map_stamps) >= 2 and self.map_stamps[-1] > self.map_stamps[0]:
            v["map_update_rate"] = (len(self.map_stamps) - 1) / (
                self.map_stamps[-1] - self.map_stamps[0]
            )
        for key, pub in self.pubs.items():
            if v[key] is None:
                continue
            pub.publish(
                Int64(data=int(v[key])) if key == "scans_processed" else Float64(data=float(v[key]))
            )
        status: protocol.EvaluatorStatus = {
            "ate_rmse": v["ate_rmse"],
            "occupied_proportion": v["occupied_proportion"],
            "map_update_rate": v["map_update_rate"],
            "scans_processed": v["scans_processed"],
            "maps_received": self.maps_received,
            "sim_time": self.poses.last_stamp,  # of the latest pose
            "wall_elapsed_s": round(time.monotonic() - self.wall_start, 1),
            "has_reference": self.reference is not None,
            "run_dir": str(self.args.output_dir),
        }
        self.status_pub.publish(String(data=json.dumps(status)))

    def _ate(self) -> float | None:
        from slam_bench.metrics.trajectory import ate

        if self.reference is None:
            return None
        est = self.poses.trajectory().sorted_by_time()
        try:
            return float(ate(est, self.reference).rmse)
        except SlamBenchError:
            return None  # too few poses inside the reference's time span so far


class EvaluatorNode(Node):
    """The evaluator on its own: subscribes to the maps and the poses (or tails a TUM file)."""

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__("slam_bench_evaluator", **qos.HARNESS_NODE_OPTIONS)
        self.args = args
        self.intake = PoseIntake(self, args, "evaluator")
        self.live = LiveMetrics(self, args, self.intake)
        self.create_subscription(
            OccupancyGridMsg, args.map_topic, self._on_map, qos.map_qos(), raw=True
        )

    def _on_map(self, raw: bytes) -> None:
        self.live.add_map(ns_to_stamp(header_stamp_ns(raw)), raw)

    def progress(self) -> int:
        """What drain() watches: messages handled so far."""
        return self.intake.progress() + self.live.maps_received

    def finish_poses(self) -> None:
        """The end: every pose the run produced is in (tf: the last stamp is final now)."""
        self.intake.finish()

    def update(self, final: bool = False) -> None:
        self.live.update(final)


def final_evaluation(args: argparse.Namespace) -> dict:
    """evaluate_files on the run folder the recorder has just flushed."""
    from slam_bench.metrics.evaluate import evaluate_files

    run_dir = Path(args.output_dir)
    map_yaml = run_dir / layout.FINAL_MAP_YAML
    if not map_yaml.is_file():
        raise SlamBenchError(f"{map_yaml}: no final map (the SLAM published no /map)")
    traj = run_dir / layout.TRAJECTORY
    has_traj = traj.is_file()
    final = run_dir / layout.FINAL_TRAJECTORY
    return evaluate_files(
        map_yaml,
        run_dir,
        trajectory=traj if has_traj else None,
        reference=args.reference if has_traj else None,
        relations=args.relations if has_traj else None,
        params=json.loads(args.params) or None,
        final_trajectory=final if has_traj and final.is_file() else None,
    )


def run_final_evaluation(args: argparse.Namespace, prog: str = "evaluator") -> int:
    """metrics.json from the run folder: 0 when written, 1 when the evaluation failed (one
    line on stderr)."""
    try:
        t0 = time.perf_counter()
        metrics = final_evaluation(args)
        print(
            f"{prog}: metrics.json written in {time.perf_counter() - t0:.2f} s "
            f"(ate_rmse={metrics.get('ate_rmse')})"
        )
    except SlamBenchError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    args = build_parser().parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    try:
        check_evaluation_args(args)
        validate_pose_type(args.pose_type)
    except (ValueError, SlamBenchError) as exc:
        print(f"evaluator: error: {exc}", file=sys.stderr)
        return 2
    stop = lifecycle.init_ros(argv)
    node = None
    try:
        node = EvaluatorNode(args)
        lifecycle.spin_until(node, stop)
        lifecycle.drain(node, node.progress)
        node.finish_poses()
        node.update(final=True)
    except SlamBenchError as exc:
        print(f"evaluator: error: {exc}", file=sys.stderr)
        return 2
    finally:
        lifecycle.shutdown(node)
    if args.no_final:
        return 0
    return run_final_evaluation(args)


if __name__ == "__main__":
    sys.exit(main())
