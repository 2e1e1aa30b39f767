"""ROS 2 node `gmapping_slam`: the GMapping-family particle filter behind the generic
built-in SLAM node.

    python -m slam_bench.nodes.gmapping_slam_node --ros-args --params-file config/gmapping_slam.yaml
"""

from __future__ import annotations

from slam_bench.nodes.slam_node import run_slam_node
from slam_bench.slam.core_params import known_only
from slam_bench.slam.gmapping_slam import DEFAULTS, GmappingSlam


def main() -> None:
    run_slam_node("gmapping_slam", lambda p: GmappingSlam(known_only(p, DEFAULTS)), DEFAULTS)


if __name__ == "__main__":
    main()
