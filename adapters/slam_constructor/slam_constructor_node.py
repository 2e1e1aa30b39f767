#!/usr/bin/env python3
"""ROS 2 node running OSLL slam-constructor's tinySLAM or vinySLAM (the originals of the paper's
authors' group, built from their sources by build.sh) on /scan and /odom, publishing /map and
one pose per scan, through adapters/common/contract_node.py.

Parameters (ROS parameters file; slam_bench writes the config's `parameters:` into it):
  config_file           a slam-constructor properties file; a relative path is looked up in the
                        original's config/ folder, then in the working directory. Default:
                        slams/tiny_slam_base.properties or slams/viny_slam_base.properties.
  properties.<a>.<b>... overrides of single properties: `properties: {slam: {mapping: {blur:
                        0.2}}}` in the config sets slam/mapping/blur. A property the original
                        does not read is a start-up error.
  seed                  slam_bench's iteration: the Monte-Carlo scan matcher's seed
                        (slam/scmtch/MC/seed) unless the properties set one; -1 leaves the
                        original's default (a random seed).
  laser_pose            [x, y, yaw] of the laser on the base (slam_bench always passes it).
  map_publish_period_s  sim seconds between map publications (default 5.0, the original's
                        ros/rviz/map_publishing_rate), plus a final map.
  pose_topic, map_topic default /slam/pose and /map.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "build"))
sys.path.insert(0, str(HERE.parent / "common"))
import contract_node  # noqa: E402  (adapters/common: the contract's ROS side, shared)
from contract_node import ConfigError  # noqa: E402

DEFAULT_CONFIG = {
    "tiny": "slams/tiny_slam_base.properties",
    "viny": "slams/viny_slam_base.properties",
}
OWN_PARAMETERS = ("config_file", "map_publish_period_s", "pose_topic", "map_topic")
PREFIX = "properties."
SEED_KEY = "slam/scmtch/MC/seed"


def source_dir() -> Path | None:
    """The original's source tree build.sh used (its config/ folder is read from there)."""
    f = HERE / "build" / "source"
    return Path(f.read_text().strip()) if f.is_file() else None


def resolve_config(value: str) -> Path:
    p = Path(value).expanduser()
    src = source_dir()
    if p.is_absolute():
        candidates = [p]
    else:
        candidates = ([src / "config" / p] if src else []) + [Path.cwd() / p]
    for c in candidates:
        if c.is_file():
            return c
    tried = ", ".join(str(c) for c in candidates)
    raise ConfigError(f"config_file '{value}': no such file (tried {tried})")


def check_includes(path: Path, seen: tuple[Path, ...] = ()) -> None:
    """The original warns on a missing include and goes on without it; here it is an error."""
    if path in seen:
        raise ConfigError(f"{path}: includes itself (through {' -> '.join(map(str, seen))})")
    for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        if line.startswith("<") and line.endswith(">"):
            inc = path.parent / line[1:-1]
            if not inc.is_file():
                raise ConfigError(f"{path}:{n}: included file {line[1:-1]} does not exist")
            check_includes(inc, (*seen, path))


def property_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def overrides_from(params: dict[str, Any]) -> dict[str, str]:
    """`properties.a.b.c` parameters as {"a/b/c": value} (ROS parameter names cannot hold '/')."""
    return {
        name[len(PREFIX) :].replace(".", "/"): property_value(v)
        for name, v in sorted(params.items())
        if name.startswith(PREFIX)
    }


def build_slam(bridge: Any, algorithm: str, params: dict[str, Any]) -> tuple[Any, list[str]]:
    """The bridge's SLAM for `algorithm`, and notes (properties of the file it did not read)."""
    contract_node.check_parameters(params, OWN_PARAMETERS, (PREFIX,))
    path = resolve_config(str(params.get("config_file") or DEFAULT_CONFIG[algorithm]))
    check_includes(path)
    overrides = overrides_from(params)
    seed = int(params.get("seed", -1))
    adapter_set = {}
    if seed >= 0 and SEED_KEY not in overrides:
        adapter_set[SEED_KEY] = str(seed)
    given = list({**adapter_set, **overrides}.items())
    refused = bridge.check_config(str(path), given)
    if refused:
        raise ConfigError(f"{path.name}: slam-constructor refused the configuration: {refused}")
    try:
        slam = bridge.SingleHypothesisSlam(str(path), given)
    except (RuntimeError, ValueError) as e:
        raise ConfigError(f"{path.name}: slam-constructor refused the configuration: {e}") from None
    read = set(slam.read_keys())
    for key in overrides:
        if key in read:
            continue
        hint = difflib.get_close_matches(key, sorted(read), n=1)
        more = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise ConfigError(
            f"{PREFIX}{key.replace('/', '.')}: slam-constructor does not read property "
            f"'{key}' with {path.name}{more}"
        )
    notes = [f"slam-constructor {algorithm}SLAM from {path}; properties set: {dict(given)}"]
    if SEED_KEY in adapter_set and SEED_KEY not in read:
        notes.append(f"seed {seed}: this configuration's scan matcher draws no random numbers")
    unread = sorted(set(slam.file_keys()) - read)
    if unread:
        notes.append(
            f"{path.name} (with includes): not read by slam-constructor: {', '.join(unread)}"
        )
    return slam, notes


def run_node(algorithm: str) -> int:
    return contract_node.run_bridge(
        f"{algorithm}_slam_original",
        "slam_constructor_bridge",
        HERE / "build.sh",
        lambda bridge, params: build_slam(bridge, algorithm, params),
        stamp=False,
        odometry=True,
        map_period_s=5.0,
        failure="slam-constructor failed",
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algorithm", choices=sorted(DEFAULT_CONFIG), required=True)
    args, _ros = ap.parse_known_args(argv)  # --ros-args ... goes to rclpy via sys.argv
    return run_node(args.algorithm)


if __name__ == "__main__":
    sys.exit(main())
