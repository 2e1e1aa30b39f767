"""nodes/cdr.py against rclpy's own serializer: the CDR the player writes without building
messages (scans, odometry, /tf, /clock) and the poses and transforms the recorder reads from raw
CDR. Needs ROS (rclpy and the message packages), starts nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from quaternion import yaw_of as _yaw

pytestmark = pytest.mark.e2e

S = 1_000_000_000


# --- CDR writers (the player) ---------------------------------------------------------------
@pytest.mark.parametrize("frame", ["laser", "base_laser_link", "ab"])
def test_scan_cdr_is_what_rclpy_serializes(frame: str) -> None:
    import array

    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import LaserScan as LaserScanMsg

    from slam_bench.core import wire
    from slam_bench.core.types import LaserScan
    from slam_bench.nodes import cdr
    from slam_bench.nodes.ros_conversions import scan_to_msg

    ranges = np.array([1.0, np.inf, 2.5, np.nan, 0.0], dtype=np.float32)
    scan = LaserScan(
        stamp=1304000000.025,
        ranges=ranges,
        angle_min=-2.35,
        angle_increment=0.0045,
        range_min=0.023,
        range_max=30.0,
        frame_id=frame,
    )
    raw = cdr.laser_scan(
        wire.header_ns(scan.stamp),
        frame,
        scan.angle_min,
        scan.angle_max,
        scan.angle_increment,
        scan.range_min,
        scan.range_max,
        scan.ranges,
    )
    ref = serialize_message(scan_to_msg(scan))
    assert len(raw) == len(ref)  # byte for byte but the alignment padding (rclpy leaves it unset)
    got, want = deserialize_message(raw, LaserScanMsg), deserialize_message(ref, LaserScanMsg)
    assert got.ranges.tobytes() == want.ranges.tobytes()
    got.ranges = want.ranges = array.array("f")
    assert got == want


def test_odometry_tf_and_clock_cdr_are_what_rclpy_serializes() -> None:
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from tf2_msgs.msg import TFMessage

    from slam_bench.nodes import cdr

    ns = 1304000001 * 1_000_000_000 + 20_000_001
    for frame, child in (("odom", "base_link"), ("o", "b"), ("odom_combined", "base_footprint")):
        odom = deserialize_message(cdr.odometry(ns, frame, child, 1.5, -2.25, 3.0), Odometry)
        assert (odom.header.stamp.sec, odom.header.stamp.nanosec) == (1304000001, 20_000_001)
        assert (odom.header.frame_id, odom.child_frame_id) == (frame, child)
        p = odom.pose.pose
        assert (p.position.x, p.position.y, p.position.z) == (1.5, -2.25, 0.0)
        assert _yaw(p.orientation) == pytest.approx(3.0, abs=1e-12)
        assert not any(odom.pose.covariance) and odom.twist.twist.linear.x == 0.0
        tf = deserialize_message(cdr.tf_message(ns, frame, child, 1.5, -2.25, -3.0), TFMessage)
        (t,) = tf.transforms
        assert (t.header.stamp.sec, t.header.stamp.nanosec) == (1304000001, 20_000_001)
        assert (t.header.frame_id, t.child_frame_id) == (frame, child)
        assert (t.transform.translation.x, t.transform.translation.y) == (1.5, -2.25)
        assert _yaw(t.transform.rotation) == pytest.approx(-3.0, abs=1e-12)
    clock = deserialize_message(cdr.clock(ns), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (1304000001, 20_000_001)


# --- CDR readers (the recorder) -------------------------------------------------------------
@pytest.mark.parametrize("frame", ["", "m", "map", "odom_combined_frame"])
def test_cdr_pose_messages_match_rclpy(frame: str) -> None:
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    from slam_bench.nodes import cdr
    from slam_bench.nodes.ros_conversions import set_pose, stamp_to_msg

    stamp = stamp_to_msg(1304000123.456789012)
    for cls, pose_of in (
        (PoseStamped, lambda m: m.pose),
        (PoseWithCovarianceStamped, lambda m: m.pose.pose),
        (Odometry, lambda m: m.pose.pose),
    ):
        msg = cls()
        msg.header.stamp, msg.header.frame_id = stamp, frame
        if cls is Odometry:
            msg.child_frame_id = frame + "_child"
        set_pose(pose_of(msg), 1.25, -3.5, 2.5)
        ns, x, y, yaw = cdr.stamped_pose(serialize_message(msg), cls.__name__)
        assert ns == stamp.sec * S + stamp.nanosec
        assert (x, y, yaw) == pytest.approx((1.25, -3.5, 2.5), abs=1e-12)


def test_cdr_transforms_match_rclpy() -> None:
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    from tf2_msgs.msg import TFMessage

    from slam_bench.nodes import cdr

    items = [(7, 5, "map", "odom", 1.0, 2.0, 0.3), (8, 999, "odom_x", "base_link", -1.0, 0.5, -2.0)]
    msg = TFMessage()
    for sec, nsec, parent, child, x, y, yaw in items:
        t = TransformStamped()
        t.header.stamp.sec, t.header.stamp.nanosec, t.header.frame_id = sec, nsec, parent
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y = x, y
        t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        msg.transforms.append(t)
    got = list(cdr.transforms(serialize_message(msg)))
    for (sec, nsec, parent, child, x, y, yaw), g in zip(items, got, strict=True):
        assert g[:3] == (sec * S + nsec, parent, child)
        assert g[3:] == pytest.approx((x, y, yaw), abs=1e-12)


@pytest.mark.parametrize("frame", ["", "m", "map", "a_longer_map_frame"])
def test_cdr_grid_header_matches_rclpy(frame: str) -> None:
    """The recorder reads a map's header from raw CDR (its size is checked before the cells
    are copied): the same fields and cells rclpy serialized, and the same grid as before."""
    from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
    from rclpy.serialization import deserialize_message, serialize_message

    from slam_bench.core.occupancy import OccupancyGrid
    from slam_bench.nodes import cdr
    from slam_bench.nodes.ros_conversions import checked_grid, grid_to_msg, msg_to_grid

    cells = np.random.default_rng(len(frame)).integers(-1, 101, size=(7, 13)).astype(np.int8)
    grid = OccupancyGrid(cells, 0.05, -3.25, 1.5, 0.75, stamp=1304000123.456789)
    raw = serialize_message(grid_to_msg(grid, frame))
    head = cdr.GridHeader(raw)
    assert (head.width, head.height, head.cells, head.frame) == (13, 7, 91, frame)
    assert head.resolution == pytest.approx(0.05, rel=1e-7)
    assert head.origin[:2] == (-3.25, 1.5)
    assert head.data().tobytes() == cells.tobytes()
    got, ns = checked_grid(raw, "/map", None)
    want = msg_to_grid(deserialize_message(raw, OccupancyGridMsg))
    assert ns == cdr.header_stamp_ns(raw)
    assert (got.resolution, got.origin_x, got.origin_y, got.stamp) == (
        want.resolution,
        want.origin_x,
        want.origin_y,
        want.stamp,
    )
    assert got.origin_yaw == want.origin_yaw and np.array_equal(got.data, want.data)
