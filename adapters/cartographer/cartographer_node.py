#!/usr/bin/env python3
"""ROS 2 node running Google Cartographer as released (the C++ library, built from its sources by
build.sh) the way cartographer_ros's cartographer_node and occupancy_grid_node run it, on /scan
and /odom, publishing /map, one pose per scan and the final optimised trajectory, through
adapters/common/contract_node.py (its streaming mode: the library's sensor collator may hold a
scan until the odometry after it has arrived).

Configuration: a Lua file read as cartographer_node reads its -configuration_directory /
-configuration_basename (default: configuration_files/slam_bench_2d.lua here, which includes the
library's own map_builder.lua and trajectory_builder.lua from the pinned source). Parameters
(ROS parameters file; slam_bench writes the config's `parameters:` into it):
  configuration_directory, configuration_basename   the Lua file (the library's
                        configuration_files/ is searched after the directory, as the library's
                        own installed files are).
  <GLOBAL>.<key>...     overrides a key of a table the configuration defines, e.g.
                        TRAJECTORY_BUILDER_2D.min_range, POSE_GRAPH.optimize_every_n_nodes,
                        MAP_BUILDER.num_background_threads (the lines a cartographer_ros
                        configuration writes after its includes).
  options.<key>...      overrides a key of the returned options table, e.g.
                        options.use_odometry, options.num_subdivisions_per_laser_scan.
  resolution            occupancy_grid_node's -resolution (0.05 m).
  map_publish_period_sec  occupancy_grid_node's -publish_period_sec (1.0; here seconds of scan
                        time), plus a final map.
  laser_pose            [x, y, yaw] of the laser on the base (slam_bench always passes it).
  pose_topic, map_topic, final_trajectory_topic   default /slam/pose, /map,
                        /slam/final_trajectory.
An override of a key the configuration does not have, or with a value of another type, and any
key of the file that cartographer_node would not read (the library's own check), a missing file,
or a value the library refuses, is a one-line start-up error.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "build"))
sys.path.insert(0, str(HERE.parent / "common"))
import contract_node  # noqa: E402  (adapters/common: the contract's ROS side, shared)
from contract_node import ConfigError  # noqa: E402

NODE = "cartographer_node"
CONFIG_DIR = HERE / "configuration_files"
BASENAME = "slam_bench_2d.lua"
# The tables cartographer_ros configurations set keys of (the library's configuration_files).
GLOBALS = ("MAP_BUILDER", "POSE_GRAPH", "TRAJECTORY_BUILDER", "TRAJECTORY_BUILDER_2D",
           "TRAJECTORY_BUILDER_3D")  # fmt: skip
PREFIXES = tuple(f"{g}." for g in GLOBALS) + ("options.",)
OWN_PARAMETERS = (
    "configuration_directory",
    "configuration_basename",
    "resolution",
    "map_publish_period_sec",
    "pose_topic",
    "map_topic",
    "final_trajectory_topic",
)
KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

# Applies one override in the configuration's Lua state (after the file ran, before the options
# are read): the path must exist in a table and keep its type.
SETTER = """local function slam_bench_set(name, root, keys, value)
  if type(root) ~= "table" then
    error("parameter '" .. name .. "': not a key of the configuration", 0)
  end
  local t = root
  for i = 1, #keys - 1 do
    t = t[keys[i]]
    if type(t) ~= "table" then
      error("parameter '" .. name .. "': not a key of the configuration", 0)
    end
  end
  local old = t[keys[#keys]]
  if old == nil then
    error("parameter '" .. name .. "': not a key of the configuration", 0)
  end
  if type(old) ~= type(value) then
    error("parameter '" .. name .. "': " .. tostring(value) .. " is a " .. type(value) ..
          ", the configuration's " .. tostring(old) .. " a " .. type(old), 0)
  end
  t[keys[#keys]] = value
end
"""


def lua_value(name: str, value: Any) -> str:
    """A ROS parameter's value as a Lua literal (booleans, numbers, strings)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ConfigError(f"parameter '{name}': {value!r} is not finite")
        return repr(value)
    if isinstance(value, str):
        out = "".join(
            chr(b) if 32 <= b < 127 and chr(b) not in '"\\' else f"\\{b:03d}"
            for b in value.encode()
        )
        return f'"{out}"'
    raise ConfigError(f"parameter '{name}': {value!r} is not a boolean, number or string")


def overrides_lua(params: dict[str, Any]) -> str:
    """The parameters' overrides of the configuration's keys, as Lua statements."""
    lines = []
    for name in sorted(params):
        if not name.startswith(PREFIXES):
            continue
        root, *keys = name.split(".")
        if not keys or not all(KEY.match(k) for k in keys):
            raise ConfigError(f"parameter '{name}': not a key of the configuration")
        table = "options" if root == "options" else f"rawget(_G, {lua_value(name, root)})"
        path = ", ".join(lua_value(name, k) for k in keys)
        lines.append(
            f"slam_bench_set({lua_value(name, name)}, {table}, {{{path}}}, "
            f"{lua_value(name, params[name])})"
        )
    return SETTER + "\n".join(lines) if lines else ""


def configuration(bridge: Any, params: dict[str, Any]) -> tuple[str, list[str], str]:
    """(basename, directories, overrides) of the configuration the parameters name, checked:
    the library reads it and builds the SLAM once in a child process."""
    contract_node.check_parameters(params, OWN_PARAMETERS, PREFIXES)
    directory = str(params.get("configuration_directory", CONFIG_DIR))
    basename = str(params.get("configuration_basename", BASENAME))
    if not Path(directory).is_dir():
        raise ConfigError(f"parameter 'configuration_directory': {directory}: not a directory")
    source = (HERE / "build" / "source").read_text().strip()
    directories = [directory, str(Path(source) / "configuration_files")]
    overrides = overrides_lua(params)
    problem = bridge.check_configuration(basename, directories, overrides)
    if problem:
        # an override's own error (SETTER) without the library's Lua-error prefix
        problem = re.sub(r"^Check failed: status == 0 \(\d+ vs\. 0\) (?=parameter ')", "", problem)
        raise ConfigError(f"{basename}: {problem}")
    return basename, directories, overrides


def number(params: dict[str, Any], name: str, default: float) -> float:
    value = params.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ConfigError(f"parameter '{name}': {value!r} is not a positive number")
    return float(value)


class CartographerSlam:
    """The bridge's SLAM behind the contract node's streaming interface."""

    def __init__(self, slam: Any, resolution: float) -> None:
        self.slam = slam
        self.resolution = resolution

    def add_odometry(self, sec: int, nanosec: int, x: float, y: float, yaw: float) -> list[Any]:
        return list(self.slam.add_odometry(sec, nanosec, x, y, yaw))

    def add_scan(self, ranges: np.ndarray, scan: Any, laser_pose: list[float]) -> list[Any]:
        st = scan.header.stamp
        return list(
            self.slam.add_scan(
                ranges, scan.angle_min, scan.angle_increment, scan.time_increment,
                scan.range_min, scan.range_max, st.sec, st.nanosec,
            )
        )  # fmt: skip

    def finish(self) -> list[Any]:
        return list(self.slam.finish())

    def final_trajectory(self) -> list[Any]:
        start = time.monotonic()
        self.slam.run_final_optimization()
        took = time.monotonic() - start
        stats = dict(self.slam.stats())
        print(f"{NODE}: final optimisation {took:.1f} s; {stats}", file=sys.stderr, flush=True)
        return list(self.slam.final_trajectory())

    def map(self) -> dict[str, Any] | None:
        return self.slam.map(self.resolution)


def build_slam(bridge: Any, params: dict[str, Any]) -> tuple[CartographerSlam, list[str]]:
    basename, directories, overrides = configuration(bridge, params)
    resolution = number(params, "resolution", 0.05)
    number(params, "map_publish_period_sec", 1.0)
    laser_pose = contract_node.laser_pose_of(params)
    slam = bridge.Cartographer(basename, directories, overrides, laser_pose)
    changed = {k: params[k] for k in sorted(params) if k.startswith(PREFIXES)}
    return CartographerSlam(slam, resolution), [
        f"Cartographer 2D with {directories[0]}/{basename} over the library's "
        f"configuration_files; overridden: {changed}"
    ]


def run_node() -> int:
    bridge = contract_node.import_bridge("cartographer_bridge", NODE, HERE / "build.sh")
    if bridge is None:
        return 2

    return contract_node.run(
        NODE,
        lambda params: build_slam(bridge, params),
        map_period_s=1.0,
        map_period_parameter="map_publish_period_sec",
        failure="Cartographer failed",
        streaming=True,
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_known_args(argv)  # --ros-args ... goes to rclpy via sys.argv
    return run_node()


if __name__ == "__main__":
    sys.exit(main())
