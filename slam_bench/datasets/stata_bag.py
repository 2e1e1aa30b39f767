"""The MIT Stata Center bag layout (ROS 1), written in one place for every writer of it.

The layout (docs/inputs.md; the names are the `mit_stata` preset's): /base_scan
sensor_msgs/LaserScan in base_laser_link; odometry both as tf2_msgs/TFMessage on /tf
(odom_combined -> base_link, one per odometry sample, plus base_link -> base_laser_link) and as
nav_msgs/Odometry on /base_odometry/odom. The tests, the benchmarks (`write_stata_bag`, from
core events) and the synthetic generator (StataBagWriter, streaming) all write through
StataBagWriter. The ROS 1 typestore lacks tf2_msgs, so its definition is registered from the
one-line .msg text (as a ROS 1 recorder would embed it).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import Any

from slam_bench.core.types import LaserScan, OdomSample, Pose2D
from slam_bench.core.wire import stamp_to_ns
from slam_bench.datasets.msgbuild import Msgs
from slam_bench.datasets.presets import PRESETS

TF2_MSG = "geometry_msgs/TransformStamped[] transforms"
TF2_TYPE = "tf2_msgs/msg/TFMessage"
TF_TOPIC = "/tf"


def _named(value: str | None) -> str:
    if value is None:
        raise AssertionError("the mit_stata preset names every topic and frame it writes")
    return value


_LAYOUT = PRESETS["mit_stata"]
SCAN_TOPIC, ODOM_TOPIC = _named(_LAYOUT.scan_topic), _named(_LAYOUT.odom_topic)
ODOM_FRAME, BASE_FRAME = _named(_LAYOUT.odom_frame), _named(_LAYOUT.base_frame)
LASER_FRAME = _named(_LAYOUT.laser_frame)


def ros1_typestore() -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(TF2_MSG, TF2_TYPE))
    if "tf/msg/tfMessage" not in store.fielddefs:  # the pre-tf2 name, same layout
        store.register(get_types_from_msg(TF2_MSG, "tf/msg/tfMessage"))
    return store


class StataBagWriter:
    """A new ROS 1 bag in the Stata layout; messages go out in the order they are given, each
    with its header stamp as the record time (replaying by record time = replaying by stamp).

    `with_tf=False` / `with_odom_topic=False` leave out one of the two odometry forms;
    `tf_msgtype` may be "tf/msg/tfMessage" (pre-tf2 recordings)."""

    def __init__(
        self,
        path: Path,
        *,
        with_tf: bool = True,
        with_odom_topic: bool = True,
        tf_msgtype: str = TF2_TYPE,
    ) -> None:
        from rosbags.rosbag1 import Writer

        self._store = ros1_typestore()
        self._msgs = Msgs(self._store, ros1=True)
        self._tf_type = tf_msgtype
        self._writer = Writer(path)
        self._writer.open()
        add = self._writer.add_connection
        self._scan = add(SCAN_TOPIC, "sensor_msgs/msg/LaserScan", typestore=self._store)
        self._tf = add(TF_TOPIC, tf_msgtype, typestore=self._store) if with_tf else None
        self._odom = (
            add(ODOM_TOPIC, "nav_msgs/msg/Odometry", typestore=self._store)
            if with_odom_topic
            else None
        )

    def __enter__(self) -> StataBagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        self._writer.close()

    def _write(self, conn: Any, ns: int, msg: Any, msgtype: str) -> None:
        self._writer.write(conn, ns, bytes(self._store.serialize_ros1(msg, msgtype)))

    def scan(self, ns: int, scan: LaserScan, scan_time: float = 0.0) -> None:
        self._write(
            self._scan,
            ns,
            self._msgs.scan(scan, LASER_FRAME, ns, scan_time),
            "sensor_msgs/msg/LaserScan",
        )

    def odom_tf(
        self, ns: int, x: float, y: float, yaw: float, laser_pose: Pose2D | None = None
    ) -> None:
        """odom -> base on /tf (and base -> laser in the same message, where given)."""
        if self._tf is None:
            return
        m = self._msgs
        tfs = [m.transform(ns, ODOM_FRAME, BASE_FRAME, x, y, yaw)]
        if laser_pose is not None:
            tfs.append(self._laser(ns, laser_pose))
        self._write(self._tf, ns, m.tf(tfs, self._tf_type), self._tf_type)

    def laser_tf(self, ns: int, laser_pose: Pose2D) -> None:
        """base -> laser on /tf alone (the Stata logs repeat it at 10 Hz)."""
        if self._tf is not None:
            self._write(
                self._tf,
                ns,
                self._msgs.tf([self._laser(ns, laser_pose)], self._tf_type),
                self._tf_type,
            )

    def _laser(self, ns: int, lp: Pose2D) -> Any:
        return self._msgs.transform(ns, BASE_FRAME, LASER_FRAME, lp.x, lp.y, lp.yaw)

    def odometry(
        self, ns: int, x: float, y: float, yaw: float, v: float = 0.0, w: float = 0.0
    ) -> None:
        """nav_msgs/Odometry on the odometry topic (v, w: forward and turn rates)."""
        if self._odom is not None:
            msg = self._msgs.odometry(ns, x, y, yaw, ODOM_FRAME, BASE_FRAME, v, w)
            self._write(self._odom, ns, msg, "nav_msgs/msg/Odometry")


def write_stata_bag(
    path: Path,
    events: Iterable[LaserScan | OdomSample],
    laser_pose: Pose2D = Pose2D(0.0, 0.0, 0.0),
    *,
    with_tf: bool = True,
    with_odom_topic: bool = True,
    tf_msgtype: str = TF2_TYPE,
) -> None:
    """Write the events, in the given order, to a new ROS 1 bag at `path`. The laser transform
    goes on /tf with the first odometry sample (the Stata recordings had no /tf_static)."""
    with StataBagWriter(
        path, with_tf=with_tf, with_odom_topic=with_odom_topic, tf_msgtype=tf_msgtype
    ) as bag:
        sent_laser = False
        for ev in events:
            ns = stamp_to_ns(ev.stamp)
            if isinstance(ev, LaserScan):
                bag.scan(ns, ev)
                continue
            bag.odom_tf(ns, ev.x, ev.y, ev.yaw, None if sent_laser else laser_pose)
            sent_laser = True
            bag.odometry(ns, ev.x, ev.y, ev.yaw)
