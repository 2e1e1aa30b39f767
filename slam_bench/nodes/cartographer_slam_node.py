"""ROS 2 node `cartographer_slam`: the Cartographer-family graph SLAM core behind the generic
built-in SLAM node (map -> odom on /tf too, where tf2_msgs exists).

    python -m slam_bench.nodes.cartographer_slam_node --ros-args \
        --params-file config/cartographer_slam.yaml
"""

from __future__ import annotations

from slam_bench.nodes.slam_node import run_slam_node
from slam_bench.slam.cartographer import DEFAULTS, CartographerSlam
from slam_bench.slam.core_params import known_only


def main() -> None:
    run_slam_node(
        "cartographer_slam",
        lambda p: CartographerSlam(known_only(p, DEFAULTS)),
        {**DEFAULTS, "publish_map_to_odom": True},
    )


if __name__ == "__main__":
    main()
