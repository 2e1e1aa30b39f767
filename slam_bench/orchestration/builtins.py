"""The SLAM algorithms shipped with slam_bench, by name, as the argv that starts each one.

Built-ins run as `python -m slam_bench.nodes.<name>_node` with the interpreter running the
harness, so they work the same after a pip install and in a colcon workspace.
"""

from __future__ import annotations

import sys

from slam_bench.errors import ConfigError

BUILTINS: dict[str, str] = {
    "odom_slam": "slam_bench.nodes.odom_slam_node",
    "tiny_slam": "slam_bench.nodes.tiny_slam_node",
    "hector_slam": "slam_bench.nodes.hector_slam_node",
    "gmapping_slam": "slam_bench.nodes.gmapping_slam_node",
    "viny_slam": "slam_bench.nodes.viny_slam_node",
    "cartographer_slam": "slam_bench.nodes.cartographer_slam_node",
}


def builtin_command(name: str) -> list[str]:
    """argv of a built-in SLAM node; ConfigError for an unknown name."""
    if name not in BUILTINS:
        raise ConfigError(f"unknown built-in SLAM {name!r} (known: {', '.join(sorted(BUILTINS))})")
    return [sys.executable, "-m", BUILTINS[name]]


def is_builtin_command(argv: list[str]) -> bool:
    """True for the argv of a built-in node (it then takes the harness-only parameters)."""
    return len(argv) >= 3 and argv[1] == "-m" and argv[2] in BUILTINS.values()
