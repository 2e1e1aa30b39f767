#!/usr/bin/env python3
"""ROS 2 node running Hector SLAM as released (hector_slam_lib, built from its sources by
build.sh) the way ROS's hector_mapping node runs it with its launch file
(hector_mapping/launch/mapping_default.launch), on /scan, publishing /map and one pose per scan,
through adapters/common/contract_node.py. Hector matches scans to its map and uses no odometry.

Parameters (ROS parameters file; slam_bench writes the config's `parameters:` into it): the
SLAM parameters of hector_mapping, under its names, with mapping_default.launch's values where
it sets them and the node's defaults otherwise (DEFAULTS below), plus
  map_pub_period        sim seconds between map publications (hector_mapping's, 2.0), plus a
                        final map.
  laser_pose            [x, y, yaw] of the laser on the base (slam_bench always passes it).
  pose_topic, map_topic default /slam/pose and /map.
Any other parameter is a start-up error naming it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "build"))
sys.path.insert(0, str(HERE.parent / "common"))
import contract_node  # noqa: E402  (adapters/common: the contract's ROS side, shared)
from contract_node import ConfigError  # noqa: E402

# mapping_default.launch's values over HectorMappingRos's defaults (the latter in comments where
# they differ).
DEFAULTS: dict[str, float | int] = {
    "map_resolution": 0.05,  # node: 0.025
    "map_size": 2048,  # node: 1024
    "map_start_x": 0.5,
    "map_start_y": 0.5,
    "map_multi_res_levels": 2,  # node: 3
    "update_factor_free": 0.4,
    "update_factor_occupied": 0.9,
    "map_update_distance_thresh": 0.4,
    "map_update_angle_thresh": 0.06,  # node: 0.9
    "laser_min_dist": 0.4,  # not in the launch file
    "laser_max_dist": 30.0,  # not in the launch file
    "laser_z_min_value": -1.0,
    "laser_z_max_value": 1.0,
}
INTEGERS = {"map_size", "map_multi_res_levels"}
OWN_PARAMETERS = (*DEFAULTS, "map_pub_period", "pose_topic", "map_topic")


def hector_params(bridge: Any, params: dict[str, Any]) -> Any:
    """hector_mapping's parameters over the launch file's values, as the bridge's Params."""
    contract_node.check_parameters(params, OWN_PARAMETERS, ())
    p = bridge.Params()
    for name, default in DEFAULTS.items():
        value = params.get(name, default)
        if name in INTEGERS:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"parameter '{name}': {value!r} is not an integer")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"parameter '{name}': {value!r} is not a number")
        setattr(p, name, value)
    if p.map_resolution <= 0:
        raise ConfigError(f"parameter 'map_resolution': {p.map_resolution} (a cell size, > 0)")
    if p.map_size < 16:
        raise ConfigError(f"parameter 'map_size': {p.map_size} (cells, at least 16)")
    if not 1 <= p.map_multi_res_levels <= 8:
        raise ConfigError(f"parameter 'map_multi_res_levels': {p.map_multi_res_levels} (1 to 8)")
    return p


def build_slam(bridge: Any, params: dict[str, Any]) -> tuple[Any, list[str]]:
    slam = bridge.Hector(hector_params(bridge, params))
    changed = {k: params[k] for k in DEFAULTS if k in params}
    return slam, [f"Hector SLAM with mapping_default.launch's values; set: {changed}"]


def run_node() -> int:
    return contract_node.run_bridge(
        "hector_mapping",
        "hector_bridge",
        HERE / "build.sh",
        build_slam,
        stamp=False,
        odometry=False,  # Hector SLAM uses no odometry
        map_period_s=2.0,
        map_period_parameter="map_pub_period",
        failure="Hector SLAM failed",
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_known_args(argv)  # --ros-args ... goes to rclpy via sys.argv
    return run_node()


if __name__ == "__main__":
    sys.exit(main())
