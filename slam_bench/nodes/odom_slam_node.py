"""`odom_slam`: the dead-reckoning baseline as a ROS 2 node (see nodes/slam_node.py)."""

from __future__ import annotations

from slam_bench.nodes.slam_node import run_slam_node
from slam_bench.slam.core_params import known_only
from slam_bench.slam.odom_slam import DEFAULTS, OdomSlam


def main() -> None:
    run_slam_node("odom_slam", lambda p: OdomSlam(known_only(p, DEFAULTS)), DEFAULTS)


if __name__ == "__main__":
    main()
