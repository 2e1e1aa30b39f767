"""ROS 2 node `tiny_slam`: the tinySLAM core behind the generic built-in SLAM node.

python -m slam_bench.nodes.tiny_slam_node --ros-args --params-file config/tiny_slam.yaml
"""

from __future__ import annotations

from slam_bench.nodes.slam_node import run_slam_node
from slam_bench.slam.core_params import known_only
from slam_bench.slam.tiny_slam import DEFAULTS, TinySlam


def main() -> None:
    run_slam_node("tiny_slam", lambda p: TinySlam(known_only(p, DEFAULTS)), DEFAULTS)


if __name__ == "__main__":
    main()
