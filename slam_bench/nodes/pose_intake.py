"""Where the recorder and the evaluator get the run's estimated poses from, in one place.

One of: the player's hand-over in memory (a PoseInbox, a benchmark run: the harness process
composes player and recorder, and the player receives every pose anyway, where each more
subscriber of the SLAM's pose output would cost CPU per scan); a TUM file another process
streams (--poses-from FILE, a TumTail read every 0.25 s); or the SLAM's pose output itself
(PoseSource: a pose message or map->odom TF). All fill one PoseLog, and a ReadyAnnouncer tells
the player when poses sent from now on will not be lost (at once for an inbox or a file:
nothing can be missed).
"""

from __future__ import annotations

import argparse
from collections import deque
from collections.abc import Callable
from pathlib import Path

from rclpy.node import Node

from slam_bench.core.pose_log import PoseLog
from slam_bench.core.types import Pose2D
from slam_bench.core.wire import ns_to_stamp
from slam_bench.datasets.tum_tail import TumTail
from slam_bench.nodes.lifecycle import ReadyAnnouncer
from slam_bench.nodes.pose_sources import PoseSource, frames_from_args

__all__ = ["PoseInbox", "PoseIntake"]


class PoseInbox:
    """Poses handed from the player's thread to the recorder's, inside one process: appended
    as the player receives them, taken by the recorder at its next poll (deque's append and
    popleft are atomic, so neither side waits for the other)."""

    def __init__(self) -> None:
        self._poses: deque[tuple[int, Pose2D]] = deque()
        self.handed = 0  # poses appended so far (the player's count, for the supervisor)

    def put(self, ns: int, pose: Pose2D) -> None:
        self._poses.append((ns, pose))
        self.handed += 1

    def take(self) -> list[tuple[int, Pose2D]]:
        out = []
        while self._poses:
            out.append(self._poses.popleft())
        return out


class PoseIntake:
    """The poses of one run for `node` (named `role` on the ready topic), from `inbox`, from
    args.poses_from or from args.pose_type on args.pose_topic. `on_pose(ns, pose)` also sees
    each pose from the inbox or the topic after it is logged (the recorder streams them to its
    partial TUM file); "ready" waits for `also_ready()` too (the recorder's /map subscription)."""

    def __init__(
        self,
        node: Node,
        args: argparse.Namespace,
        role: str,
        on_pose: Callable[[int, Pose2D], None] | None = None,
        also_ready: Callable[[], bool] | None = None,
        inbox: PoseInbox | None = None,
    ) -> None:
        self.inbox = inbox
        self.tail = TumTail(Path(args.poses_from)) if args.poses_from and not inbox else None
        self.log = self.tail.poses if self.tail is not None else PoseLog()
        self.source: PoseSource | None = None
        self._on_pose_extra = on_pose
        self.taken = 0  # poses taken from the inbox
        if self.tail is None and self.inbox is None:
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
        """The poses come from the SLAM's topic (not from the player)."""
        return self.source is not None

    @property
    def streams_own_file(self) -> bool:
        """The poses are not on disk yet (from the topic or the inbox): the recorder writes them
        to its partial TUM file as they come, so a killed run keeps them."""
        return self.tail is None

    def _on_pose(self, ns: int, p: Pose2D) -> None:
        self.log.append(ns_to_stamp(ns), p.x, p.y, p.yaw)
        if self._on_pose_extra is not None:
            self._on_pose_extra(ns, p)

    def poll(self) -> None:
        """Take what the player has handed or streamed since the last poll (no-op when
        subscribed)."""
        if self.inbox is not None:
            for ns, pose in self.inbox.take():
                self.taken += 1
                self._on_pose(ns, pose)
        elif self.tail is not None:
            self.tail.poll()

    def received(self) -> int:
        """Pose messages (or map->odom transforms) received; from the player, the poses taken
        (from a stream: read)."""
        if self.source is not None:
            return self.source.received
        return self.taken if self.inbox is not None else len(self.log)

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
