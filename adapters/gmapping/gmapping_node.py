#!/usr/bin/env python3
"""ROS 2 node running GMapping as released (openslam_gmapping, built from its sources by
build.sh) the way ROS's slam_gmapping node runs it, on /scan and /odom, publishing /map and one
pose per scan, through adapters/common/contract_node.py.

Parameters (ROS parameters file; slam_bench writes the config's `parameters:` into it): the
GMapping parameters of slam_gmapping, under its names and with its defaults (DEFAULTS below,
from SlamGMapping::init and initMapper), plus
  throttle_scans        process every n-th scan (slam_gmapping's, default 1); the others get
                        the pose of map -> odom applied to their odometry.
  map_update_interval   sim seconds between map publications (slam_gmapping's, default 5.0),
                        plus a final map.
  seed                  slam_bench's iteration: the seed of GMapping's sampler (slam_gmapping
                        seeds it with the time); -1 does the same as slam_gmapping.
  laser_pose            [x, y, yaw] of the laser on the base (slam_bench always passes it).
  pose_topic, map_topic default /slam/pose and /map.
Any other parameter is a start-up error naming it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "build"))
sys.path.insert(0, str(HERE.parent / "common"))
import contract_node  # noqa: E402  (adapters/common: the contract's ROS side, shared)
from contract_node import ConfigError  # noqa: E402

# slam_gmapping's defaults (gmapping/src/slam_gmapping.cpp, SlamGMapping::init). maxRange and
# maxUrange default to the first scan's range_max - 0.01 (initMapper): None here.
DEFAULTS: dict[str, float | int | None] = {
    "maxRange": None,
    "maxUrange": None,
    "minimumScore": 0.0,
    "sigma": 0.05,
    "kernelSize": 1,
    "lstep": 0.05,
    "astep": 0.05,
    "iterations": 5,
    "lsigma": 0.075,
    "ogain": 3.0,
    "lskip": 0,
    "srr": 0.1,
    "srt": 0.2,
    "str": 0.1,
    "stt": 0.2,
    "linearUpdate": 1.0,
    "angularUpdate": 0.5,
    "temporalUpdate": -1.0,
    "resampleThreshold": 0.5,
    "particles": 30,
    "xmin": -100.0,
    "ymin": -100.0,
    "xmax": 100.0,
    "ymax": 100.0,
    "delta": 0.05,
    "occ_thresh": 0.25,
    "llsamplerange": 0.01,
    "llsamplestep": 0.01,
    "lasamplerange": 0.005,
    "lasamplestep": 0.005,
}
INTEGERS = {"kernelSize", "iterations", "lskip", "particles"}
OWN_PARAMETERS = (*DEFAULTS, "throttle_scans", "map_update_interval", "pose_topic", "map_topic")


def gmapping_params(bridge: Any, params: dict[str, Any]) -> Any:
    """slam_gmapping's parameters over its defaults, as the bridge's Params."""
    contract_node.check_parameters(params, OWN_PARAMETERS, ())
    p = bridge.Params()
    for name, default in DEFAULTS.items():
        value = params.get(name, default)
        if value is None:
            value = -1.0  # the bridge takes the first scan's range_max - 0.01
        elif name in INTEGERS:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"parameter '{name}': {value!r} is not an integer")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"parameter '{name}': {value!r} is not a number")
        setattr(p, name, value)
    if p.particles < 1:
        raise ConfigError(f"parameter 'particles': {p.particles} (at least 1)")
    if p.delta <= 0:
        raise ConfigError(f"parameter 'delta': {p.delta} (a cell size, > 0)")
    seed = int(params.get("seed", -1))
    p.seed = seed if seed >= 0 else int(time.time())  # slam_gmapping: seed_ = time(NULL)
    return p


def build_slam(bridge: Any, params: dict[str, Any]) -> tuple[Any, list[str]]:
    slam = bridge.Gmapping(gmapping_params(bridge, params))
    throttle = params.get("throttle_scans", 1)
    if isinstance(throttle, bool) or not isinstance(throttle, int) or throttle < 1:
        raise ConfigError(f"parameter 'throttle_scans': {throttle!r} (an integer >= 1)")
    slam.set_throttle(throttle)
    changed = {k: params[k] for k in DEFAULTS if k in params}
    return slam, [f"GMapping (openslam_gmapping) with slam_gmapping's defaults; set: {changed}"]


def run_node() -> int:
    return contract_node.run_bridge(
        "slam_gmapping",
        "gmapping_bridge",
        HERE / "build.sh",
        build_slam,
        stamp=True,
        odometry=True,
        map_period_s=5.0,
        map_period_parameter="map_update_interval",
        failure="GMapping failed",
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_known_args(argv)  # --ros-args ... goes to rclpy via sys.argv
    return run_node()


if __name__ == "__main__":
    sys.exit(main())
