"""ROS 2 node `viny_slam`: the vinySLAM core behind the generic built-in SLAM node.

python -m slam_bench.nodes.viny_slam_node --ros-args --params-file config/viny_slam.yaml
"""

from __future__ import annotations

from slam_bench.nodes.slam_node import run_slam_node
from slam_bench.slam.core_params import known_only
from slam_bench.slam.viny_slam import DEFAULTS, VinySlam


def main() -> None:
    run_slam_node("viny_slam", lambda p: VinySlam(known_only(p, DEFAULTS)), DEFAULTS)


if __name__ == "__main__":
    main()
