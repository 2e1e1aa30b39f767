"""QoS profiles of the harness topics, in one place so publishers and subscribers always match.

- sensor data (/scan, /odom, pose outputs): reliable, volatile, deep queue: the harness must
  not lose a scan or a pose between two processes on the same machine (reliable loses none).
- /map: reliable + transient local (docs/slam-contract.md §4.1): late subscribers get the last map.
- status topics: reliable + transient local depth 1, i.e. "latched": the last state is what
  a late joiner needs (end of sequence, live metrics).
"""

from __future__ import annotations

from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SENSOR_DEPTH = 1000


def sensor_qos(depth: int = SENSOR_DEPTH, reliable: bool = True) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def map_qos(depth: int = 1) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def latched_qos() -> QoSProfile:
    """Status topics: the last value reaches late joiners, exactly like the map."""
    return map_qos(depth=1)


def clock_qos() -> QoSProfile:
    """/clock as rclpy's time source subscribes to it (depth 1 is enough: only the last counts)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


# Node options of the harness's own nodes (player, recorder, evaluator): they take argparse
# options, not ROS parameters, so no parameter services. Each service is one more entity in
# every executor wait, i.e. per message received.
HARNESS_NODE_OPTIONS: dict[str, Any] = {"start_parameter_services": False}
