"""Any readable sequence -> one ROS 2 bag (MCAP), what the player replays (docs/inputs.md §4).

Output layout (frames are normalised so every converted bag looks the same to a SLAM node):
- /scan        sensor_msgs/msg/LaserScan, frame `laser`
- /odom        nav_msgs/msg/Odometry, odom -> base_link
- /tf          tf2_msgs/msg/TFMessage, odom -> base_link, one per odometry sample
- /tf_static   tf2_msgs/msg/TFMessage, base_link -> laser (the sequence's laser pose),
               once, offered transient-local (latched) as tf_static is in ROS 2
- /reference   nav_msgs/msg/Path, the whole reference trajectory in ONE message (stamped
               with its first pose; each PoseStamped carries its own stamp), when known.
               One message rather than a PoseStamped stream because a reference is data
               for the evaluator, not a signal to replay in time.
Relations are not carried (no ROS message fits); keep the .relations file next to the bag.

Order: messages are written in the sequence's event order (log order). MCAP readers return
messages by bag time, so bag time is the running maximum of the stamps: a log with stamps
going back in time (intel-raw-part) keeps its order, and every header stamp stays exact.
The bag is written to a temporary directory and renamed into place: OUT is either absent
or complete.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from slam_bench.core.types import LaserScan, Sequence
from slam_bench.core.wire import stamp_to_ns
from slam_bench.datasets.msgbuild import Msgs
from slam_bench.errors import InputError
from slam_bench.protocol import Topics

ODOM_FRAME, BASE_FRAME, LASER_FRAME = "odom", "base_link", "laser"


@dataclass(frozen=True)
class ConvertReport:
    out: Path
    scans: int
    odometry: int
    reference_poses: int
    stamps_back_in_time: int


def _latched_qos() -> list:
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    zero = QosTime(0, 0)
    return [
        Qos(
            QosHistory.KEEP_LAST,
            1,
            QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL,
            zero,
            zero,
            QosLiveliness.AUTOMATIC,
            zero,
            False,
        )
    ]


def convert_to_mcap(seq: Sequence, out: Path | str) -> ConvertReport:
    """Write `seq` as a new ROS 2 MCAP bag directory at `out` (which must not exist)."""
    return convert_to_bag(seq, out, storage="mcap")


def convert_to_bag(seq: Sequence, out: Path | str, storage: str = "mcap") -> ConvertReport:
    """As convert_to_mcap, with the storage chosen: "mcap" or "sqlite3" (for older tools)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
    if storage not in plugins:
        raise ValueError(f"storage must be one of {sorted(plugins)}, not {storage!r}")
    out = Path(out)
    if out.exists():
        raise InputError(f"{out}: output exists already; choose a new path")
    out.parent.mkdir(parents=True, exist_ok=True)
    store = get_typestore(Stores.ROS2_JAZZY)
    ser = store.serialize_cdr
    m = Msgs(store, ros1=False)
    tmp_root = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    tmp = tmp_root / out.name
    n_scan = n_odom = n_ref = back = 0
    try:
        writer = Writer(tmp, version=9, storage_plugin=plugins[storage])
        writer.open()
        try:
            c_scan = writer.add_connection(
                Topics.SCAN, "sensor_msgs/msg/LaserScan", typestore=store
            )
            c_odom = writer.add_connection(Topics.ODOM, "nav_msgs/msg/Odometry", typestore=store)
            c_tf = writer.add_connection(Topics.TF, "tf2_msgs/msg/TFMessage", typestore=store)
            c_static = writer.add_connection(
                Topics.TF_STATIC,
                "tf2_msgs/msg/TFMessage",
                typestore=store,
                offered_qos_profiles=_latched_qos(),
            )
            bag_t: int | None = None
            prev_stamp: float | None = None
            for ev in seq.events():
                ns = stamp_to_ns(ev.stamp)
                if bag_t is None:  # static extrinsics and the reference first, at the start
                    lp = seq.laser_pose
                    static = m.tf([m.transform(ns, BASE_FRAME, LASER_FRAME, lp.x, lp.y, lp.yaw)])
                    writer.write(c_static, ns, ser(static, "tf2_msgs/msg/TFMessage"))
                    ref = seq.reference
                    if ref is not None and len(ref):
                        c_ref = writer.add_connection(
                            "/reference", "nav_msgs/msg/Path", typestore=store
                        )
                        path = m.path(ref.stamps, ref.xy, ref.yaw, ODOM_FRAME)
                        writer.write(c_ref, ns, ser(path, "nav_msgs/msg/Path"))
                        n_ref = len(ref)
                    bag_t = ns
                bag_t = max(bag_t, ns)
                if isinstance(ev, LaserScan):
                    if prev_stamp is not None and ev.stamp < prev_stamp:
                        back += 1
                    prev_stamp = ev.stamp
                    writer.write(
                        c_scan, bag_t, ser(m.scan(ev, LASER_FRAME, ns), "sensor_msgs/msg/LaserScan")
                    )
                    n_scan += 1
                else:
                    odom = m.odometry(ns, ev.x, ev.y, ev.yaw, ODOM_FRAME, BASE_FRAME)
                    writer.write(c_odom, bag_t, ser(odom, "nav_msgs/msg/Odometry"))
                    tf = m.tf([m.transform(ns, ODOM_FRAME, BASE_FRAME, ev.x, ev.y, ev.yaw)])
                    writer.write(c_tf, bag_t, ser(tf, "tf2_msgs/msg/TFMessage"))
                    n_odom += 1
        finally:
            writer.close()
        if n_scan == 0:
            raise InputError(f"{seq.meta.name}: sequence has no scans; nothing to convert")
        tmp.rename(out)
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return ConvertReport(out, n_scan, n_odom, n_ref, back)
