"""The SLAM's pose from map -> odom TF: map->odom(t) ∘ odom->base(t), written once (no rclpy here).

Semantics (what a tf2 lookup of map -> base_link at time t would give, sampled where the SLAM
says something new):
- one pose per distinct map->odom stamp t, stamped t: the SLAM's correction at t composed with
  the player's odom->base_link interpolated at t (linear, yaw on the short arc). So a SLAM that
  stamps map->odom with the scan it has just processed gives one pose per scan at the scan
  stamp; one that publishes at a fixed rate with current stamps gives a trajectory at that rate.
- several map->odom with the same stamp (a fixed-rate publisher while sim time stands still, or
  a republished transform): the last one wins. A stamp is therefore final only once a different
  stamp arrives (or at flush, the end of the run), and then it waits until odometry at or after
  it has arrived, so the interpolation never extrapolates.
- a map->odom stamped before the first odometry sample is dropped (nothing to compose it with);
  at flush, stamps up to `hold_s` after the last odometry use the last odometry (the robot has
  stopped: the sequence ended), later ones are dropped (e.g. a fixed-rate publisher while the
  clock lingers after the sequence).
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from slam_bench.core.types import Pose2D
from slam_bench.protocol import Frames

PoseCallback = Callable[[int, Pose2D], None]  # (stamp ns, base pose in the map frame)


@dataclass(frozen=True)
class TfFrames:
    """Frame names of the chain map -> odom -> base (the player publishes odom -> base)."""

    map_frame: str = Frames.MAP
    odom_frame: str = Frames.ODOM
    base_frame: str = Frames.BASE


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """a ∘ b: b (given in a's frame) expressed in a's parent frame."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    yaw = math.atan2(math.sin(a.yaw + b.yaw), math.cos(a.yaw + b.yaw))
    return Pose2D(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, yaw)


class PlanarTrack:
    """Planar poses sorted by stamp (ns), interpolated at any stamp inside their span.

    Bounded: beyond `capacity` samples the oldest half is dropped at once (amortised O(1))."""

    def __init__(self, capacity: int = 50_000) -> None:
        self.capacity = capacity
        self.ns: list[int] = []
        self.poses: list[Pose2D] = []

    def __len__(self) -> int:
        return len(self.ns)

    def add(self, ns: int, pose: Pose2D) -> None:
        if not self.ns or ns >= self.ns[-1]:  # the usual case: in order
            self.ns.append(ns)
            self.poses.append(pose)
        else:
            i = bisect.bisect_right(self.ns, ns)
            self.ns.insert(i, ns)
            self.poses.insert(i, pose)
        if len(self.ns) > self.capacity:
            cut = len(self.ns) - self.capacity // 2
            del self.ns[:cut], self.poses[:cut]

    def first_ns(self) -> int | None:
        return self.ns[0] if self.ns else None

    def last_ns(self) -> int | None:
        return self.ns[-1] if self.ns else None

    def at(self, ns: int) -> Pose2D:
        """Interpolated pose at `ns`, held at the ends; the track must not be empty."""
        i = bisect.bisect_left(self.ns, ns)
        if i >= len(self.ns):
            return self.poses[-1]
        if self.ns[i] == ns or i == 0:
            return self.poses[i]
        n0, n1 = self.ns[i - 1], self.ns[i]
        a, b = self.poses[i - 1], self.poses[i]
        f = (ns - n0) / (n1 - n0)
        dyaw = math.atan2(math.sin(b.yaw - a.yaw), math.cos(b.yaw - a.yaw))
        yaw = a.yaw + f * dyaw
        return Pose2D(
            a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), math.atan2(math.sin(yaw), math.cos(yaw))
        )


class MapOdomComposer:
    """Turns a stream of map->odom and odom->base transforms into base poses in the map frame
    (see the module docstring for when a pose is emitted)."""

    def __init__(self, on_pose: PoseCallback, hold_s: float = 0.5) -> None:
        self.on_pose = on_pose
        self.hold_ns = int(hold_s * 1e9)
        self.odom = PlanarTrack()
        self.latest: tuple[int, Pose2D] | None = None  # newest map->odom, its stamp not final yet
        self.waiting: deque[tuple[int, Pose2D]] = deque()  # final stamps waiting for odometry
        self.emitted = 0
        self.dropped = 0

    def add_odom(self, ns: int, odom_to_base: Pose2D) -> None:
        self.odom.add(ns, odom_to_base)
        self._emit_covered()

    def add_map_odom(self, ns: int, map_to_odom: Pose2D) -> None:
        if self.latest is not None and self.latest[0] != ns:
            self.waiting.append(self.latest)
        self.latest = (ns, map_to_odom)
        self._emit_covered()

    def pending(self) -> int:
        """Transforms received but not yet emitted (nor dropped)."""
        return len(self.waiting) + (self.latest is not None)

    def flush(self) -> None:
        """End of the run: emit what is left, holding the last odometry up to hold_s."""
        if self.latest is not None:
            self.waiting.append(self.latest)
            self.latest = None
        last = self.odom.last_ns()
        while self.waiting:
            ns, correction = self.waiting.popleft()
            if last is None or ns > last + self.hold_ns or ns < (self.odom.first_ns() or 0):
                self.dropped += 1
                continue
            self._emit(ns, correction)

    def _emit_covered(self) -> None:
        last = self.odom.last_ns()
        first = self.odom.first_ns()
        while self.waiting and last is not None and self.waiting[0][0] <= last:
            ns, correction = self.waiting.popleft()
            if first is None or ns < first:  # before any odometry: tf2 could not compose it either
                self.dropped += 1
                continue
            self._emit(ns, correction)

    def _emit(self, ns: int, correction: Pose2D) -> None:
        self.emitted += 1
        self.on_pose(ns, compose(correction, self.odom.at(ns)))
