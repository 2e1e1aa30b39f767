"""SE(2) on arrays of shape (..., 3) = (x, y, yaw), vectorised. Every layer uses these,
so the composition convention is written once: compose(a, b) is "b expressed in a's frame,
moved into the world", i.e. a ⊕ b."""

from __future__ import annotations

import math
from typing import overload

import numpy as np

from slam_bench.core.types import Pose2D


@overload
def wrap_angle(a: float) -> float: ...
@overload
def wrap_angle(a: np.ndarray) -> np.ndarray: ...
def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) into [-pi, pi)."""
    return (
        (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi
        if isinstance(a, np.ndarray)
        else ((a + np.pi) % (2.0 * np.pi) - np.pi)
    )


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    yaw = wrap_angle(a[..., 2] + b[..., 2])
    return np.stack([x, y, yaw], axis=-1)


def inverse(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -c * a[..., 0] - s * a[..., 1]
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def transform_points(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (n, 2) given in the frame `pose` (x, y, yaw), expressed in its parent frame
    (pose ⊕ point). One pose for all points, so its cos and sin are taken once, as floats."""
    c, s = math.cos(float(pose[2])), math.sin(float(pose[2]))
    out = np.empty((len(points), 2), dtype=np.float64)
    out[:, 0] = pose[0] + c * points[:, 0] - s * points[:, 1]
    out[:, 1] = pose[1] + s * points[:, 0] + c * points[:, 1]
    return out


PoseTuple = tuple[float, float, float]


def compose_tuple(a: PoseTuple, b: PoseTuple) -> PoseTuple:
    """compose() for one pose as a plain tuple: per-message paths (a TF chain) where building
    arrays would cost more than the arithmetic."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap_angle(a[2] + b[2]))


def inverse_tuple(a: PoseTuple) -> PoseTuple:
    """inverse() for one pose as a plain tuple."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], wrap_angle(-a[2]))


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """b expressed in the frame of a: a⁻¹ ⊕ b (the Kümmerle relation convention)."""
    return compose(inverse(a), b)


def as_array(p: Pose2D) -> np.ndarray:
    return np.array([p.x, p.y, p.yaw], dtype=np.float64)


def as_pose(a: np.ndarray) -> Pose2D:
    return Pose2D(float(a[0]), float(a[1]), float(a[2]))


@overload
def yaw_to_quaternion(yaw: float) -> tuple[float, float]: ...


@overload
def yaw_to_quaternion(yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def yaw_to_quaternion(yaw: np.ndarray | float) -> tuple[np.ndarray | float, np.ndarray | float]:
    """(qz, qw) of a rotation about z; qx = qy = 0. A Python float stays a float (math, as
    every message converter and file writer uses it), an array stays an array."""
    if isinstance(yaw, (float, int)):
        return math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    return np.sin(np.asarray(yaw) / 2.0), np.cos(np.asarray(yaw) / 2.0)


def quaternion_to_yaw(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw of a quaternion (its rotation about z; roll and pitch are ignored in 2D)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
