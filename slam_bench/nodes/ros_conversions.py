"""Conversions between the plain core types and ROS 2 messages, written once for every node.

Fast paths matter here (measured on the PyPI wheels): array fields are assigned as
`array.array` built from raw bytes, which costs microseconds, where assigning a numpy array
costs ~100 µs per LaserScan and far more per OccupancyGrid.
"""

from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from sensor_msgs.msg import LaserScan as LaserScanMsg

from slam_bench.core import wire
from slam_bench.core.geometry import quaternion_to_yaw, yaw_to_quaternion
from slam_bench.core.map_odom import TfFrames
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.slam_output import check_cells, check_grid, check_pose, fail
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.errors import ConfigError
from slam_bench.nodes.cdr import GridHeader
from slam_bench.protocol import MESSAGE_POSE_TYPES


def stamp_to_msg(stamp: float) -> Time:
    """Float seconds -> builtin_interfaces/Time (to the nanosecond, never negative)."""
    sec, nanosec = divmod(wire.header_ns(stamp), wire.NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def msg_to_ns(t: Time) -> int:
    return int(t.sec) * wire.NS_PER_S + int(t.nanosec)


def msg_to_stamp(t: Time) -> float:
    return wire.stamp_from_parts(t.sec, t.nanosec)


def scan_to_msg(scan: LaserScan, frame_id: str | None = None) -> LaserScanMsg:
    msg = LaserScanMsg()
    msg.header.stamp = stamp_to_msg(scan.stamp)
    msg.header.frame_id = frame_id or scan.frame_id
    msg.angle_min = float(scan.angle_min)
    msg.angle_increment = float(scan.angle_increment)
    msg.angle_max = float(scan.angle_max)
    msg.range_min = float(scan.range_min)
    msg.range_max = float(scan.range_max)
    msg.ranges = array.array("f", np.ascontiguousarray(scan.ranges, dtype=np.float32).tobytes())
    return msg


def msg_to_scan(msg: LaserScanMsg) -> LaserScan:
    ranges = (
        np.frombuffer(msg.ranges, dtype=np.float32) if len(msg.ranges) else np.zeros(0, np.float32)
    )
    return LaserScan(
        stamp=msg_to_stamp(msg.header.stamp),
        ranges=ranges,
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        range_min=float(msg.range_min),
        range_max=float(msg.range_max),
        frame_id=msg.header.frame_id,
    )


def set_pose(pose: Pose, x: float, y: float, yaw: float) -> None:
    pose.position.x = float(x)
    pose.position.y = float(y)
    pose.position.z = 0.0
    pose.orientation.x = 0.0
    pose.orientation.y = 0.0
    pose.orientation.z, pose.orientation.w = yaw_to_quaternion(float(yaw))


def pose_from_msg(pose: Pose) -> Pose2D:
    q = pose.orientation
    return Pose2D(
        float(pose.position.x), float(pose.position.y), quaternion_to_yaw(q.x, q.y, q.z, q.w)
    )


def pose_stamped(pose: Pose2D, stamp: Time, frame_id: str) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    set_pose(msg.pose, pose.x, pose.y, pose.yaw)
    return msg


def path_msg(stamps: list[Time], poses: list[Pose2D], frame_id: str) -> PathMsg:
    """A nav_msgs/Path of planar poses, each stamped as given; the header has the last stamp."""
    msg = PathMsg()
    msg.header.frame_id = frame_id
    if stamps:
        msg.header.stamp = stamps[-1]
    msg.poses = [pose_stamped(p, t, frame_id) for t, p in zip(stamps, poses)]
    return msg


def path_poses(msg: PathMsg) -> list[tuple[int, Pose2D]]:
    """(stamp ns, planar pose) of every pose of a nav_msgs/Path, in its order."""
    return [(msg_to_ns(p.header.stamp), pose_from_msg(p.pose)) for p in msg.poses]


def pose_msg_class(pose_type: str) -> type:
    """The message class of a pose output type name (one of protocol.MESSAGE_POSE_TYPES)."""
    classes = {
        "PoseStamped": PoseStamped,
        "PoseWithCovarianceStamped": PoseWithCovarianceStamped,
        "Odometry": Odometry,
    }
    if pose_type not in classes:
        raise ConfigError(f"pose_type {pose_type!r} is not one of {', '.join(MESSAGE_POSE_TYPES)}")
    return classes[pose_type]


def grid_to_msg(grid: OccupancyGrid, frame_id: str, stamp: Time | None = None) -> OccupancyGridMsg:
    msg = OccupancyGridMsg()
    msg.header.stamp = stamp if stamp is not None else stamp_to_msg(grid.stamp)
    msg.header.frame_id = frame_id
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = float(grid.resolution)
    msg.info.width = grid.width
    msg.info.height = grid.height
    set_pose(msg.info.origin, grid.origin_x, grid.origin_y, grid.origin_yaw)
    msg.data = array.array("b", np.ascontiguousarray(grid.data, dtype=np.int8).tobytes())
    return msg


def msg_to_grid(msg: OccupancyGridMsg) -> OccupancyGrid:
    h, w = int(msg.info.height), int(msg.info.width)
    data = np.frombuffer(msg.data, dtype=np.int8) if h * w else np.zeros(0, np.int8)
    origin = pose_from_msg(msg.info.origin)
    return OccupancyGrid(
        data=data.reshape(h, w).copy(),
        resolution=float(
            f"{msg.info.resolution:.7g}"
        ),  # float32 on the wire: 0.05, not 0.0500000007
        origin_x=origin.x,
        origin_y=origin.y,
        origin_yaw=origin.yaw,
        stamp=msg_to_stamp(msg.header.stamp),
    )


def checked_grid(raw: bytes, topic: str, max_cells: int | None) -> tuple[OccupancyGrid, int]:
    """A serialized OccupancyGrid as a grid, and its header stamp (ns), once its header and
    cells are checked (core/slam_output.py: SlamOutputError naming the topic and field); the
    size before anything copies the cells, so an oversized map costs no more than its bytes."""
    head = GridHeader(raw)
    check_grid(topic, head.width, head.height, head.cells, head.resolution, head.origin, max_cells)
    data = head.data()
    check_cells(topic, data)
    x, y, q = head.origin
    grid = OccupancyGrid(
        data=data.reshape(head.height, head.width).copy(),
        resolution=float(f"{head.resolution:.7g}"),  # float32 on the wire: 0.05, not 0.0500000007
        origin_x=x,
        origin_y=y,
        origin_yaw=quaternion_to_yaw(*q),
        stamp=wire.ns_to_stamp(head.stamp_ns),
    )
    return grid, head.stamp_ns


def checked_path_poses(msg: PathMsg, topic: str, frames: TfFrames) -> list[tuple[int, Pose2D]]:
    """path_poses, each pose checked as a pose message is (finite, a unit quaternion, not in
    the odometry or base frame)."""
    wrong = (frames.odom_frame, frames.base_frame)
    if msg.header.frame_id.lstrip("/") in wrong:
        raise fail(topic, f"header.frame_id is {msg.header.frame_id!r}, not the map frame")
    out = []
    for i, stamped in enumerate(msg.poses):
        p = stamped.pose
        q = (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
        x, y = float(p.position.x), float(p.position.y)
        check_pose(topic, f"poses[{i}].pose", x, y, q, stamped.header.frame_id, wrong)
        out.append((msg_to_ns(stamped.header.stamp), Pose2D(x, y, quaternion_to_yaw(*q))))
    return out
