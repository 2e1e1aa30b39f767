"""Where the recorder and the evaluator get the run's estimated poses from, in one place.

Either the player's pose stream (--poses-from FILE, a benchmark run: a TumTail read every
0.25 s, because the player receives the poses anyway and each more subscriber of the SLAM's
pose output cost ~0.2 ms of CPU per scan), or the SLAM's pose output itself (PoseSource: a
pose message or map->odom TF). Both fill one PoseLog, and a ReadyAnnouncer tells the player
when poses sent from now on will not be lost (at once for a file: nothing can be missed).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from rclpy.node import Node

from slam_bench.core.pose_log import PoseLog
from slam_bench.core.types import Pose2D
from slam_bench.core.wire import ns_to_stamp
from slam_bench.datasets.tum_tail import TumTail
from slam_bench.nodes.lifecycle import ReadyAnnouncer
from slam_bench.nodes.pose_sources import PoseSource, frames_from_args

__all__ = ["PoseIntake"]


class PoseIntake:
    """The poses of one run for `node` (named `role` on the ready topic), from args.poses_from
    or from args.pose_type on args.pose_topic. `on_pose(ns, pose)` also sees each subscribed
    pose after it is logged (the recorder streams them to its partial TUM file); "ready" waits
    for `also_ready()` too (the recorder's /map subscription)."""

    def __init__(
        self,
        node: Node,
        args: argparse.Namespace,
        role: str,
        on_pose: Callable[[int, Pose2D], None] | None = None,
        also_ready: Callable[[], bool] | None = None,
    ) -> None:
        self.tail = TumTail(Path(args.poses_from)) if args.poses_from else None
        self.log = self.tail.poses if self.tail is not None else PoseLog()
        self.source: PoseSource | None = None
        self._on_pose_extra = on_pose
        if self.tail is None:
            self.source = PoseSource(
                node,
                args.pose_type,
                args.pose_topic,
                on_pose=self._on_pose,
                frames=frames_from_args(args),
            )
        poses_ready = self.source.matched if self.source is not None else lambda: True
        self.ready = ReadyAnnouncer(
            node,
            role,
            poses_ready if also_ready is None else lambda: poses_ready() and also_ready(),
        )

    @property
    def subscribed(self) -> bool:
        """The poses come from the SLAM's topic (not from the player's stream)."""
        return self.source is not None

    def _on_pose(self, ns: int, p: Pose2D) -> None:
        self.log.append(ns_to_stamp(ns), p.x, p.y, p.yaw)
        if self._on_pose_extra is not None:
            self._on_pose_extra(ns, p)

    def poll(self) -> None:
        """Read what the player's stream has gained since the last poll (no-op when subscribed)."""
        if self.tail is not None:
            self.tail.poll()

    def received(self) -> int:
        """Pose messages (or map->odom transforms) received; from a stream, the poses read."""
        return self.source.received if self.source is not None else len(self.log)

    def progress(self) -> int:
        """received() after a poll: what lifecycle.drain watches for the poses."""
        self.poll()
        return self.received()

    def finish(self) -> None:
        """The run has ended: every pose it produced goes into the log ("tf": the last
        map->odom stamp is final now; a stream: the player has closed it)."""
        if self.source is not None:
            self.source.flush()
        self.poll()
