"""A planar tf tree built from /tf and /tf_static messages, for odometry and laser extrinsics.

Why here and not tf2: datasets/ must not need ROS. Each link keeps its latest transform
(child -> parent, with stamp and whether it came from /tf_static). Transforms are projected
onto the plane (x, y, yaw from the quaternion); a chain with roll or pitch in it is therefore
approximate, which is right for the 2D bags this benchmark reads.

Odometry from tf: `TfOdometry` follows the chain odom_frame -> base_frame and emits one
sample each time the chain's END LINK updates: the dynamic (/tf, not /tf_static) link at the
odom end of the chain, i.e. the transform the odometry source publishes. Updates of every
other link only refresh the tree. Why the odom end and not the base end: on the PR2 of the
MIT Stata bags the chain is odom_combined -> base_footprint -> base_link, and the second
link is a fixed joint that ROS 1's robot_state_publisher re-sends on /tf at its own rate
with stamps dated 0.5 s ahead; timing samples on it would shift odometry by 0.5 s. For the
usual one-link chain odom -> base_link both readings are the same link. The sample's stamp
is the end link's stamp; the other links contribute their latest transform.
Scalar math (not numpy) because it runs once per transform, thousands of times a second;
the composition convention is the one of core/geometry.py (compose(a, b) = a ⊕ b).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from slam_bench.core.geometry import PoseTuple, compose_tuple, inverse_tuple, quaternion_to_yaw
from slam_bench.core.types import OdomSample
from slam_bench.core.wire import stamp_from_parts

Pose = PoseTuple
_IDENTITY: Pose = (0.0, 0.0, 0.0)


def norm_frame(name: str) -> str:
    """ROS 1 frames may carry a leading '/' (tf_prefix era); tf2 names never do."""
    return name.lstrip("/")


def planar(transform: Any) -> Pose:
    """(x, y, yaw) of a geometry_msgs/Transform (translation + rotation quaternion)."""
    t, q = transform.translation, transform.rotation
    return (float(t.x), float(t.y), quaternion_to_yaw(q.x, q.y, q.z, q.w))


def stamp_seconds(stamp: Any) -> float:
    """builtin_interfaces/Time (rosbags gives ROS 1 times the same sec/nanosec shape)."""
    return stamp_from_parts(stamp.sec, stamp.nanosec)


@dataclass
class Link:
    parent: str
    pose: Pose  # child in parent
    stamp: float
    static: bool


class TfTree:
    """child -> latest Link; frames are normalised with norm_frame."""

    def __init__(self) -> None:
        self.links: dict[str, Link] = {}
        self.version = 0  # bumps when the tree's shape changes (new child or new parent)

    def update(self, parent: str, child: str, pose: Pose, stamp: float, static: bool) -> bool:
        """Store a transform; True if the tree's shape changed."""
        old = self.links.get(child)
        self.links[child] = Link(parent, pose, stamp, static)
        if old is None or old.parent != parent:
            self.version += 1
            return True
        return False

    def add_message(self, msg: Any, static: bool) -> Iterator[str]:
        """Store every transform of a TFMessage; yields the child frames it updated."""
        for tf in msg.transforms:
            child = norm_frame(tf.child_frame_id)
            self.update(
                norm_frame(tf.header.frame_id),
                child,
                planar(tf.transform),
                stamp_seconds(tf.header.stamp),
                static,
            )
            yield child

    def _up(self, frame: str) -> list[str]:
        """frame, its parent, grandparent ... (stops on a cycle)."""
        path = [frame]
        seen = {frame}
        while (link := self.links.get(path[-1])) is not None and link.parent not in seen:
            path.append(link.parent)
            seen.add(link.parent)
        return path

    def chain(self, source: str, target: str) -> tuple[list[str], list[str]] | None:
        """Children of the links from the common ancestor down to source, and down to target;
        None if the two frames are not connected."""
        up_s, up_t = self._up(source), self._up(target)
        on_t = {f: i for i, f in enumerate(up_t)}
        for i, f in enumerate(up_s):
            if f in on_t:
                return up_s[:i], up_t[: on_t[f]]
        return None

    def _down(self, children: list[str]) -> Pose:
        pose = _IDENTITY
        for child in reversed(children):  # from the ancestor down
            pose = compose_tuple(pose, self.links[child].pose)
        return pose

    def lookup(self, source: str, target: str) -> Pose | None:
        """Pose of `target` in `source`, or None if not connected."""
        c = self.chain(source, target)
        if c is None:
            return None
        to_source, to_target = c
        return compose_tuple(inverse_tuple(self._down(to_source)), self._down(to_target))


class TfOdometry:
    """Turns a stream of TFMessages into OdomSamples of base_frame in odom_frame."""

    def __init__(self, odom_frame: str, base_frame: str) -> None:
        self.odom_frame, self.base_frame = norm_frame(odom_frame), norm_frame(base_frame)
        self.tree = TfTree()
        self._version = -1
        self._end: str | None = None

    def _end_link(self) -> str | None:
        c = self.tree.chain(self.odom_frame, self.base_frame)
        if c is None:
            return None
        to_odom, to_base = c
        # From the odom end: up from odom to the common ancestor, then down towards base.
        for child in [*to_odom, *reversed(to_base)]:
            if not self.tree.links[child].static:
                return child
        return None

    def feed(self, msg: Any, static: bool) -> Iterable[OdomSample]:
        out: list[OdomSample] = []
        for child in self.tree.add_message(msg, static):
            if self.tree.version != self._version:
                self._version = self.tree.version
                self._end = self._end_link()
            if child == self._end and not static:
                pose = self.tree.lookup(self.odom_frame, self.base_frame)
                if pose is not None:
                    out.append(OdomSample(self.tree.links[child].stamp, *pose))
        return out
