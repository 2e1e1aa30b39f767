"""The recorder: stores what the SLAM under test publishes, in the run folder (results/layout.py).

`python -m slam_bench.nodes.recorder --output-dir RUN_DIR [--pose-topic T] [--pose-type TYPE]
 [--map-topic /map] [--map-mode scale|trinary]`

- every /map update -> maps/map_NNNN.pgm + .yaml (map_server format, its stamp in the YAML);
- every pose (pose_sources.py: a pose message, or map->odom TF composed with the player's
  odom->base_link) -> a line streamed to logs/recorder.trajectory.partial.tum (flushed every
  0.25 s, so a killed run keeps what it had), and trajectory.tum written atomically at the end;
- at the end (SIGINT/SIGTERM): map.pgm + map.yaml (the last map) and map_evolution.gif (every
  update on one canvas, downscaled), then exit 0;
- the SLAM's final trajectory, if it publishes one (nav_msgs/Path on --final-trajectory-topic,
  latched; the last message received wins) -> trajectory_final.tum at the end;
- logs/recorder.state.json (atomic, after each map and at the end): counts and the last map
  stamp, which run.py reads to know the final map has arrived.

Maps are written in map_server's "scale" mode by default: the metrics work on the
probabilities the SLAM published, which "trinary" would collapse to three values.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
import rclpy.utilities
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Path as PathMsg
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Int64

from slam_bench import protocol
from slam_bench.core.geometry import yaw_to_quaternion
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import Pose2D, Trajectory
from slam_bench.core.wire import ns_to_stamp
from slam_bench.datasets.tum import ns_stamp_text, tum_line, write_tum
from slam_bench.errors import ConfigError
from slam_bench.nodes import lifecycle, qos
from slam_bench.nodes.lifecycle import ReadyAnnouncer
from slam_bench.nodes.pose_sources import (
    PoseSource,
    frames_from_args,
    validate_pose_type,
)
from slam_bench.nodes.ros_conversions import msg_to_grid, msg_to_ns, path_poses
from slam_bench.results import layout
from slam_bench.results.atomic import write_json

STATE_FILE = protocol.RECORDER_STATE  # in logs/
PARTIAL_TRAJECTORY = protocol.RECORDER_PARTIAL_TRAJECTORY  # in logs/


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="recorder", description="store the maps and poses of a SLAM")
    p.add_argument("--output-dir", required=True, help="the run folder")
    protocol.add_pose_args(p)
    protocol.add_frame_args(p)
    p.add_argument("--final-trajectory-topic", default=protocol.Topics.FINAL_TRAJECTORY,
                   help="where the SLAM may publish its final trajectory (nav_msgs/Path)")
    p.add_argument("--map-mode", default="scale", choices=("scale", "trinary"))
    p.add_argument("--gif-max-px", type=int, default=480, help="longest side of the GIF")
    p.add_argument("--gif-max-frames", type=int, default=150)
    p.add_argument("--gif-frame-ms", type=int, default=120)
    return p


class RecorderNode(Node):
    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__("slam_bench_recorder", **qos.HARNESS_NODE_OPTIONS)
        self.args = args
        self.dir = Path(args.output_dir)
        (self.dir / layout.MAPS_DIR).mkdir(parents=True, exist_ok=True)
        (self.dir / layout.LOGS_DIR).mkdir(parents=True, exist_ok=True)
        self.stream = open(self.dir / layout.LOGS_DIR / PARTIAL_TRAJECTORY, "w", encoding="utf-8")
        self.stamps: list[float] = []
        self.xy: list[tuple[float, float]] = []
        self.yaw: list[float] = []
        self.frames: list[dict[str, Any]] = []  # per map update: name, origin, size, resolution
        self.last_grid: OccupancyGrid | None = None
        self.map_write_s = 0.0
        self.poses = PoseSource(self, args.pose_type, args.pose_topic, on_pose=self._on_pose,
                                frames=frames_from_args(args))
        self.ready = ReadyAnnouncer(self, "recorder", self.poses.matched)
        self.create_subscription(OccupancyGridMsg, args.map_topic, self._on_map, qos.map_qos(5))
        self.final: list[tuple[int, Pose2D]] | None = None  # the SLAM's final trajectory
        self.finals_received = 0
        self.create_subscription(PathMsg, args.final_trajectory_topic, self._on_final,
                                 qos.map_qos(1))
        # the stamp (ns) of each map once it is on disk: a lockstep player waits for it
        self.written_pub = self.create_publisher(
            Int64, protocol.MAPS_WRITTEN_TOPIC, qos.latched_qos()
        )
        self._state_written: tuple[int, ...] = (-1, -1)
        self.create_timer(0.25, self._on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def progress(self) -> int:
        return self.poses.received + len(self.frames) + self.finals_received

    def _counts(self) -> tuple[int, ...]:
        return (self.poses.received, len(self.stamps), len(self.frames), self.finals_received)

    def _on_tick(self) -> None:
        if self._state_written != self._counts():
            self.stream.flush()
            self.write_state(done=False)

    def _on_pose(self, ns: int, p: Pose2D) -> None:
        t = ns_to_stamp(ns)
        self.stamps.append(t)
        self.xy.append((p.x, p.y))
        self.yaw.append(p.yaw)
        qz, qw = yaw_to_quaternion(float(p.yaw))
        self.stream.write(tum_line(ns_stamp_text(ns), p.x, p.y, qz, qw))

    def _on_final(self, msg: PathMsg) -> None:
        self.final = path_poses(msg)
        self.finals_received += 1

    def _on_map(self, msg: OccupancyGridMsg) -> None:
        from slam_bench.metrics.maps import write_map

        t0 = time.perf_counter()
        grid = msg_to_grid(msg)
        if grid.width == 0 or grid.height == 0:
            self.get_logger().warning("empty /map message ignored")
            return
        name = layout.map_update_name(len(self.frames))
        write_map(
            grid,
            self.dir / layout.MAPS_DIR / f"{name}.yaml",
            mode=self.args.map_mode,
            extra={"index": len(self.frames), "received_wall": time.time()},
        )
        self.frames.append(
            {
                "name": name,
                "stamp": grid.stamp,
                "origin_x": grid.origin_x,
                "origin_y": grid.origin_y,
                "width": grid.width,
                "height": grid.height,
                "resolution": grid.resolution,
                "known": known_extent(grid),
            }
        )
        self.last_grid = grid
        self.map_write_s += time.perf_counter() - t0
        self.write_state(done=False)
        self.written_pub.publish(Int64(data=msg_to_ns(msg.header.stamp)))

    def write_state(self, done: bool) -> None:
        self._state_written = self._counts()
        write_json(  # rewritten 4 times a second while poses come: an fsync only at the end
            self.dir / layout.LOGS_DIR / STATE_FILE,
            {
                "done": done,
                "maps": len(self.frames),
                "last_map_stamp": self.frames[-1]["stamp"] if self.frames else None,
                # pose messages (or map->odom transforms) received, comparable with the player's
                # poses_received; trajectory_poses: what trajectory.tum holds so far
                "poses": self.poses.received,
                "trajectory_poses": len(self.stamps),
                "last_pose_stamp": self.stamps[-1] if self.stamps else None,
                "map_write_s": round(self.map_write_s, 3),
                # poses of the SLAM's final trajectory (None: it published none)
                "final_trajectory_poses": None if self.final is None else len(self.final),
            },
            durable=done,
        )

    def finish(self) -> None:
        """Flush everything: trajectory.tum, the final map, the GIF, the state file."""
        from slam_bench.metrics.maps import write_map

        self.poses.flush()  # "tf": the last map->odom stamp is final now
        self.stream.close()
        if self.stamps:
            write_tum(
                self.dir / layout.TRAJECTORY,
                Trajectory(np.array(self.stamps), np.array(self.xy), np.array(self.yaw)),
            )
        if self.final:
            write_tum(
                self.dir / layout.FINAL_TRAJECTORY,
                Trajectory(np.array([ns_to_stamp(ns) for ns, _ in self.final]),
                           np.array([(p.x, p.y) for _, p in self.final]),
                           np.array([p.yaw for _, p in self.final])),
            )
        if self.last_grid is not None:
            write_map(
                self.last_grid,
                self.dir / layout.FINAL_MAP_YAML,
                mode=self.args.map_mode,
                extra={"index": len(self.frames) - 1},
            )
            write_gif(
                self.dir,
                self.frames,
                self.args.gif_max_px,
                self.args.gif_max_frames,
                self.args.gif_frame_ms,
            )
        self.write_state(done=True)
        self.get_logger().info(f"recorded {len(self.stamps)} poses and {len(self.frames)} maps")


def known_extent(grid: OccupancyGrid) -> tuple[float, float, float, float] | None:
    """World box (x0, y0, x1, y1) of the cells that are not unknown; None if all are."""
    known = grid.data >= 0
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    if len(rows) == 0:
        return None
    r = grid.resolution
    return (
        grid.origin_x + cols[0] * r,
        grid.origin_y + rows[0] * r,
        grid.origin_x + (cols[-1] + 1) * r,
        grid.origin_y + (rows[-1] + 1) * r,
    )


def write_gif(
    run_dir: Path, frames: list[dict[str, Any]], max_px: int, max_frames: int, frame_ms: int
) -> None:
    """map_evolution.gif: every recorded update on one canvas, the union of what all the
    maps know (so a growing map does not jump, and the unknown margins of the grid are not
    drawn), downscaled so the long side is at most max_px."""
    import io

    import cv2
    from PIL import Image

    from slam_bench.metrics.maps import load_map, map_image
    from slam_bench.results.atomic import write_bytes

    boxes = [f["known"] for f in frames if f.get("known")]
    if not boxes:
        return
    res = min(f["resolution"] for f in frames)
    x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
    scale = min(1.0, max_px / max((x1 - x0) / res, (y1 - y0) / res, 1.0))  # px per finest cell
    px = res / scale  # metres per canvas pixel
    cw, ch = max(1, int(round((x1 - x0) / px))), max(1, int(round((y1 - y0) / px)))
    if len(frames) > max_frames:
        idx = np.unique(np.linspace(0, len(frames) - 1, max_frames).round().astype(int))
        frames = [frames[i] for i in idx]
    images = []
    for f in frames:
        img = map_image(load_map(run_dir / layout.MAPS_DIR / f"{f['name']}.yaml"))
        k = f["resolution"] / px
        w, h = max(1, int(round(f["width"] * k))), max(1, int(round(f["height"] * k)))
        small = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
        left = int(round((f["origin_x"] - x0) / px))
        top = int(
            round((y1 - (f["origin_y"] + f["height"] * f["resolution"])) / px)
        )  # row 0 = max y
        canvas = np.full((ch, cw), 255, dtype=np.uint8)
        c0, r0 = max(0, left), max(0, top)
        c1, r1 = min(cw, left + w), min(ch, top + h)
        if c1 > c0 and r1 > r0:
            canvas[r0:r1, c0:c1] = small[r0 - top : r1 - top, c0 - left : c1 - left]
        images.append(Image.fromarray(canvas))
    durations = [frame_ms] * len(images)
    durations[-1] = max(frame_ms, 1500)  # hold the final map
    buf = io.BytesIO()
    images[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=durations,
        loop=0,
        optimize=False,
    )
    write_bytes(run_dir / layout.MAP_GIF, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    args = build_parser().parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    try:
        validate_pose_type(args.pose_type)
    except ConfigError as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 2
    stop = lifecycle.init_ros(argv)
    node = None
    try:
        node = RecorderNode(args)
        lifecycle.spin_until(node, stop)
        lifecycle.drain(node, node.progress)
        node.finish()
    finally:
        lifecycle.shutdown(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
