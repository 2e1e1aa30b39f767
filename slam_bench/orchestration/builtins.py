"""The SLAM algorithms shipped with slam_bench (slam/registry.py), by name, as the argv that
starts each one.

Every built-in runs as `python -m slam_bench.nodes.slam_node NAME` with the interpreter running
the harness, so they work the same after a pip install and in a colcon workspace.
"""

from __future__ import annotations

import sys
from typing import Any

from slam_bench.slam.registry import BUILTINS, builtin

NODE_MODULE = "slam_bench.nodes.slam_node"


def builtin_command(name: str) -> list[str]:
    """argv of a built-in SLAM node; ConfigError for an unknown name."""
    return [sys.executable, "-m", NODE_MODULE, builtin(name).name]


def is_builtin_command(argv: list[str]) -> bool:
    """True for the argv of a built-in node (it then takes the harness-only parameters)."""
    return len(argv) >= 4 and argv[1:3] == ["-m", NODE_MODULE] and argv[3] in BUILTINS


def builtin_defaults(name: str) -> dict[str, Any]:
    """The built-in's parameters and their defaults (config/<name>.yaml): what a sweep may
    vary. Imports the SLAM's core module, so only a config that sweeps a built-in pays it."""
    return builtin(name).defaults()
