"""Yaw of a geometry_msgs Quaternion, independent of the code under test."""

from __future__ import annotations

import math
from typing import Any


def yaw_of(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
