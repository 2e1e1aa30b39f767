#!/usr/bin/env python3
"""ROS 2 node running one of MRPT's 2D SLAMs (ICP-SLAM, RBPF grid mapping, graph SLAM) on
/scan and /odom, publishing /map and one pose per scan.

Written as a user of slam_bench would write an adapter: it depends on rclpy, the standard
message packages, numpy and the C++ bridge next to it (mrpt_bridge, built by build.sh), and on
nothing of slam_bench. It follows docs/slam-contract.md of slam_bench: scans and odometry in log
order, sim time, one PoseStamped per scan stamped with that scan's stamp (so lockstep replay
works), the map reliable + transient local, a final map when the player says "finished", exit
on SIGINT.

Parameters (ROS parameters file; slam_bench writes the config's `parameters:` into it):
  ini_file              MRPT INI; relative paths are looked up in MRPT's shared config folder
                        (/usr/share/mrpt/config_files). Default: the shipped sample of the
                        algorithm (see DEFAULT_INI).
  ini.<Section>.<key>   overrides of single INI keys (a mapping `ini: {ICP: {maxIterations: 40}}`
                        in the config). A key MRPT does not read is a start-up error.
  laser_pose            [x, y, yaw] of the laser on the base (slam_bench always passes it).
  map_publish_period_s  sim seconds between map publications (default 2.0), plus a final map.
  grid_resolution       ICP-SLAM with a points-only INI: resolution of the grid built from its
                        keyframes (default 0.05 m).
  seed                  seeds MRPT's random generator (RBPF draws); -1 leaves MRPT's default.
  verbosity             MRPT's console level: DEBUG, INFO, WARN (default), ERROR.
  node_registration, edge_registration   graph SLAM's deciders (default CICPCriteriaNRD,
                        CICPCriteriaERD; CLoopCloserERD, the loop closer of the *_LC.ini samples,
                        crashes MRPT 2.5's headless engine on construction: SIGSEGV).
  pose_topic, map_topic default /slam/pose and /map.

Bad configuration (a missing INI, a key MRPT does not read) is one line on stderr and exit code 2,
before the node subscribes to anything.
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
from contract_node import ConfigError, OdometryBuffer  # noqa: E402,F401  (OdometryBuffer: tests)

MRPT_CONFIG_DIR = Path("/usr/share/mrpt/config_files")
DEFAULT_INI = {
    "icp": "icp-slam/icp-slam_demo_classic.ini",
    "rbpf": "rbpf-slam/gridmapping_intel.ini",
    "graph": "graphslam-engine/laser_odometry.ini",
}
VERBOSITY = {"DEBUG": 0, "INFO": 1, "WARN": 2, "ERROR": 3}
# The INI MRPT was given, written to the working directory (under slam_bench: the run folder).
EFFECTIVE_INI = "mrpt_effective.ini"


# ---- configuration (no ROS) ------------------------------------------------------------------
def resolve_ini(value: str) -> Path:
    p = Path(value).expanduser()
    candidates = [p] if p.is_absolute() else [MRPT_CONFIG_DIR / p, Path.cwd() / p]
    for c in candidates:
        if c.is_file():
            return c
    tried = ", ".join(str(c) for c in candidates)
    raise ConfigError(f"ini_file '{value}': no such file (tried {tried})")


def ini_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return " ".join(ini_value(x) for x in v)
    return str(v)


def overrides_from(params: dict[str, Any]) -> list[tuple[str, str, str]]:
    """`ini.<Section>.<key>` parameters as (section, key, value)."""
    out = []
    for name, value in sorted(params.items()):
        if not name.startswith("ini."):
            continue
        parts = name.split(".")
        if len(parts) != 3 or not parts[1] or not parts[2]:
            raise ConfigError(f"parameter '{name}': INI overrides are ini.<Section>.<key>")
        out.append((parts[1], parts[2], ini_value(value)))
    return out


def check_overrides(
    overrides: list[tuple[str, str, str]], known: set[tuple[str, str]], what: str
) -> None:
    """Every override must name a key `what` reads (case-insensitively, as MRPT's INI reader)."""
    lower = {(s.lower(), k.lower()) for s, k in known}
    for section, key, _ in overrides:
        if (section.lower(), key.lower()) in lower:
            continue
        in_section = sorted(k for s, k in known if s.lower() == section.lower())
        hint = difflib.get_close_matches(key, in_section, n=1)
        if hint:
            more = f" (did you mean '{hint[0]}'?)"
        elif not in_section:
            more = f" (it reads no key in section [{section}])"
        else:
            more = ""
        raise ConfigError(
            f"ini.{section}.{key}: {what} does not read key '{key}' in section [{section}]{more}"
        )


def build_slam(bridge: Any, algorithm: str, params: dict[str, Any]) -> tuple[Any, list[str]]:
    """The bridge's SLAM for `algorithm`, and warnings (INI keys MRPT did not read)."""
    ini_path = resolve_ini(str(params.get("ini_file") or DEFAULT_INI[algorithm]))
    try:
        text = ini_path.read_text(errors="replace")
    except OSError as e:
        raise ConfigError(f"ini_file '{ini_path}': {e.strerror}") from None
    overrides = overrides_from(params)
    merged = bridge.merged_ini(text, overrides)
    Path(EFFECTIVE_INI).write_text(merged)
    verbosity = str(params.get("verbosity", "WARN")).upper()
    if verbosity not in VERBOSITY:
        raise ConfigError(f"verbosity '{verbosity}': one of {', '.join(VERBOSITY)}")
    seed = int(params.get("seed", -1))
    if seed >= 0:
        bridge.seed(seed)
    try:
        if algorithm == "icp":
            slam = bridge.IcpSlam(
                merged, float(params.get("grid_resolution", 0.05)), VERBOSITY[verbosity]
            )
        elif algorithm == "rbpf":
            slam = bridge.RbpfSlam(merged, VERBOSITY[verbosity])
        else:
            # The graph engine reads its INI itself, from a file: overrides may only change
            # keys the INI already has.
            for section, key, _ in overrides:
                if key not in bridge.ini_keys(merged, section) and key not in bridge.ini_keys(
                    text, section
                ):
                    raise ConfigError(
                        f"ini.{section}.{key}: not a key of {ini_path} "
                        f"(graph SLAM overrides must name keys its INI has)"
                    )
            slam = bridge.GraphSlam(
                merged,
                str(Path(EFFECTIVE_INI).resolve()),
                str(params.get("node_registration", "CICPCriteriaNRD")),
                str(params.get("edge_registration", "CICPCriteriaERD")),
            )
    except (RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()
        raise ConfigError(
            f"{ini_path}: MRPT refused the configuration: "
            f"{first[-1] if first else type(e).__name__}"
        ) from None
    warnings: list[str] = []
    if algorithm in ("icp", "rbpf"):
        what = {"icp": "CMetricMapBuilderICP", "rbpf": "CMetricMapBuilderRBPF"}[algorithm]
        known = {(s, k) for s, k in slam.read_keys()}
        check_overrides(overrides, known, f"MRPT's {what}")
        lower = {(s.lower(), k.lower()) for s, k in known}
        for section in bridge.ini_sections(text):
            unread = [
                k
                for k in bridge.ini_keys(text, section)
                if (section.lower(), k.lower()) not in lower
            ]
            if unread:
                warnings.append(
                    f"{ini_path.name} [{section}]: not read by {what} "
                    f"(application or obsolete keys): {', '.join(unread)}"
                )
    return slam, warnings


# ---- the ROS node (adapters/common/contract_node.py) -----------------------------------------
def run_node(algorithm: str) -> int:
    return contract_node.run_bridge(
        f"mrpt_{algorithm}_slam",
        "mrpt_bridge",
        HERE / "build.sh",
        lambda bridge, params: build_slam(bridge, algorithm, params),
        stamp=True,
        odometry=True,
        failure="MRPT failed",
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algorithm", choices=sorted(DEFAULT_INI), required=True)
    args, _ros = ap.parse_known_args(argv)  # --ros-args ... goes to rclpy via sys.argv
    return run_node(args.algorithm)


if __name__ == "__main__":
    sys.exit(main())
