"""ROS 2 node `hector_slam`: the hectorSLAM core behind the generic built-in SLAM node.

python -m slam_bench.nodes.hector_slam_node --ros-args --params-file config/hector_slam.yaml
"""

from __future__ import annotations

from slam_bench.nodes.slam_node import run_slam_node
from slam_bench.slam.core_params import known_only
from slam_bench.slam.hector_slam import DEFAULTS, HectorSlam


def main() -> None:
    run_slam_node("hector_slam", lambda p: HectorSlam(known_only(p, DEFAULTS)), DEFAULTS)


if __name__ == "__main__":
    main()
