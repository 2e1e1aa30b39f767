"""The SLAM's pose output, whatever its type, as one subscription object the player, recorder
and evaluator share (PoseStamped, PoseWithCovarianceStamped, Odometry or map->odom TF: see
docs/slam-contract.md §4.2).

Two callbacks, both optional:
- on_answer(stamp_ns): every pose message, or every map->odom transform, as it arrives (the
  player's lockstep and latency: "the SLAM has said something about time t");
- on_pose(stamp_ns, Pose2D): the base pose in the map frame. For the message types that is
  the message itself; for "tf" it is map->odom ∘ odom->base, emitted as core/map_odom.py describes
  (one pose per distinct map->odom stamp, final once the next stamp arrives or at flush()).

Subscriptions are raw (bytes) and parsed with cdr.py: the harness pays a few µs per pose, not
a message object. "tf" reads /tf, where the player publishes odom->base_link and the SLAM
map->odom; it needs tf2_msgs (not on PyPI: generated into the venv at setup).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from rclpy.node import Node

from slam_bench.core.geometry import quaternion_to_yaw
from slam_bench.core.map_odom import MapOdomComposer, PoseCallback, TfFrames
from slam_bench.core.slam_output import check_pose
from slam_bench.core.types import Pose2D
from slam_bench.errors import ConfigError, SlamOutputError
from slam_bench.nodes import cdr, qos
from slam_bench.nodes.ros_conversions import pose_msg_class
from slam_bench.protocol import MESSAGE_POSE_TYPES, POSE_TYPES, TF_POSE_TYPE, Topics

TF_TOPIC = Topics.TF
PLAYER_TF_PUBLISHERS = 1  # the player's odom->base_link: not the SLAM's, so not a match


def tf_message_class() -> type:
    """tf2_msgs/TFMessage, or a ConfigError saying why "tf" cannot work here."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        raise ConfigError(
            "pose_type 'tf' needs tf2_msgs, which is not installed "
            "(scripts/build-tf2-msgs.sh generates it)"
        ) from None
    return TFMessage


def validate_pose_type(pose_type: str) -> None:
    """ConfigError unless `pose_type` is usable here (start-up check of every node)."""
    if pose_type == TF_POSE_TYPE:
        tf_message_class()
    elif pose_type not in MESSAGE_POSE_TYPES:
        raise ConfigError(f"pose_type {pose_type!r} is not one of {', '.join(POSE_TYPES)}")


def frames_from_args(args: argparse.Namespace) -> TfFrames:
    return TfFrames(args.map_frame, args.odom_frame, args.base_frame)


def _strip(frame: str) -> str:
    return frame[1:] if frame.startswith("/") else frame  # ROS 1 style "/map" is "map"


class PoseSource:
    def __init__(
        self,
        node: Node,
        pose_type: str,
        topic: str,
        on_pose: PoseCallback | None = None,
        on_answer: Callable[[int], None] | None = None,
        frames: TfFrames = TfFrames(),
        on_invalid: Callable[[SlamOutputError], None] | None = None,
    ) -> None:
        validate_pose_type(pose_type)
        self.pose_type = pose_type
        self.on_pose, self.on_answer = on_pose, on_answer
        self.frames = frames
        # a malformed pose (slam_output.py) goes to on_invalid, else is raised; the first one
        # is kept and every later pose ignored (the run has failed)
        self.on_invalid = on_invalid
        self.fault: str | None = None
        self.wrong_frames = (frames.odom_frame, frames.base_frame)
        self.pose_field = "pose" if pose_type == "PoseStamped" else "pose.pose"
        self.received = 0  # pose messages / map->odom transforms received
        self.composer: MapOdomComposer | None = None
        if pose_type == TF_POSE_TYPE:
            self.topic = TF_TOPIC
            self.composer = MapOdomComposer(on_pose) if on_pose is not None else None
            self.min_publishers = 1 + PLAYER_TF_PUBLISHERS
            self.sub = node.create_subscription(
                tf_message_class(), TF_TOPIC, self._on_tf, qos.sensor_qos(), raw=True
            )
        else:
            self.topic = topic
            self.min_publishers = 1
            self.sub = node.create_subscription(
                pose_msg_class(pose_type), topic, self._on_msg, qos.sensor_qos(), raw=True
            )

    def matched(self) -> bool:
        """The SLAM's publisher is (very likely) matched: poses it sends now are not lost."""
        return self.sub.get_publisher_count() >= self.min_publishers

    def pending(self) -> int:
        """Poses received but not emitted yet ("tf" only: see core/map_odom.py)."""
        return self.composer.pending() if self.composer is not None else 0

    def flush(self) -> None:
        if self.composer is not None:
            self.composer.flush()

    def _invalid(self, exc: SlamOutputError) -> None:
        self.fault = str(exc)
        if self.on_invalid is None:
            raise exc
        self.on_invalid(exc)

    def _on_msg(self, raw: bytes) -> None:
        if self.fault is not None:
            return
        ns, frame, x, y, q = cdr.pose_fields(raw, self.pose_type)
        try:
            check_pose(self.topic, self.pose_field, x, y, q, frame, self.wrong_frames)
        except SlamOutputError as exc:
            self._invalid(exc)
            return
        self.received += 1
        if self.on_answer is not None:
            self.on_answer(ns)
        if self.on_pose is not None:
            self.on_pose(ns, Pose2D(x, y, quaternion_to_yaw(*q)))

    def _on_tf(self, raw: bytes) -> None:
        f = self.frames
        for i, (ns, parent, child, x, y, q) in enumerate(cdr.transform_fields(raw)):
            parent, child = _strip(parent), _strip(child)
            if parent == f.map_frame and child == f.odom_frame:
                if self.fault is not None:
                    return
                try:  # the SLAM's map -> odom; odom -> base is the player's own
                    check_pose(
                        f"{TF_TOPIC} ({f.map_frame} -> {f.odom_frame})",
                        f"transforms[{i}].transform",
                        x,
                        y,
                        q,
                        parts=("translation", "rotation"),
                    )
                except SlamOutputError as exc:
                    self._invalid(exc)
                    return
                self.received += 1
                if self.on_answer is not None:
                    self.on_answer(ns)
                if self.composer is not None:
                    self.composer.add_map_odom(ns, Pose2D(x, y, quaternion_to_yaw(*q)))
            elif parent == f.odom_frame and child == f.base_frame and self.composer is not None:
                self.composer.add_odom(ns, Pose2D(x, y, quaternion_to_yaw(*q)))
