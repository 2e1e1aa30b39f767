"""Shared fixtures. Every ROS process a test starts stays on loopback.

Tests without the `e2e` marker (pytest.ini) form the fast unit group (`make test-fast`): they
must start no process and need no ROS. `_unit_tests_stay_in_process` holds them to it, so an
unmarked test that spawns a child or imports rclpy fails at once with the reason, instead of
slowing the fast loop or failing only on a machine without ROS.
"""

from __future__ import annotations

import _posixsubprocess
import importlib.abc
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

REPO = Path(__file__).resolve().parents[1]
DATASETS = REPO.parent / "shared" / "datasets"

MARK_HINT = "mark the test @pytest.mark.e2e (or the file: pytestmark = pytest.mark.e2e)"

# Every way a Python process starts another: subprocess ends in its own reference to
# _posixsubprocess.fork_exec or in os.posix_spawn; multiprocessing's spawn and forkserver call
# _posixsubprocess.fork_exec; fork, os.spawn*, pty and multiprocessing's fork go through os.fork
# or os.forkpty; os.system runs a shell.
_SPAWNERS = (
    (subprocess, "_fork_exec"),
    (_posixsubprocess, "fork_exec"),
    (os, "fork"),
    (os, "forkpty"),
    (os, "posix_spawn"),
    (os, "posix_spawnp"),
    (os, "system"),
)


def _is_ros(name: str) -> bool:
    """rclpy, the rcl/rmw/rosidl layers and the message packages (geometry_msgs, ...)."""
    top = name.partition(".")[0]
    return top.startswith(("rclpy", "rcl_", "rmw", "rosidl", "rpyutils")) or top.endswith(
        ("_msgs", "_interfaces")
    )


class _NoRos(importlib.abc.MetaPathFinder):
    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        if _is_ros(name):
            raise ImportError(f"unit test imports ROS ({name}): {MARK_HINT}")
        return None


@pytest.fixture(autouse=True)
def _unit_tests_stay_in_process(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch
) -> Iterator[None]:
    if request.node.get_closest_marker("e2e") is not None:
        yield
        return

    def refuse(*_args: object, **_kwargs: object) -> None:
        raise RuntimeError(f"unit test starts a process: {MARK_HINT}")

    for module, name in _SPAWNERS:
        if hasattr(module, name):
            monkeypatch.setattr(module, name, refuse)
    # ROS already imported by an earlier e2e test is hidden too, so a unit test behaves the same
    # in `make test` as in `make test-fast` (where nothing imported it).
    for name in [m for m in sys.modules if _is_ros(m)]:
        monkeypatch.delitem(sys.modules, name)
    finder = _NoRos()
    sys.meta_path.insert(0, finder)
    try:
        yield
    finally:
        sys.meta_path.remove(finder)


@pytest.fixture(scope="session")
def datasets_dir() -> Path:
    if not DATASETS.is_dir():
        pytest.skip(f"{DATASETS} is absent (outside the workplace): real-dataset tests skipped")
    return DATASETS


@pytest.fixture
def no_domain_base_env(monkeypatch: pytest.MonkeyPatch) -> None:
    """The shell's SLAM_BENCH_DOMAIN_BASE must not change what a config file loads to."""
    from slam_bench.orchestration.config import DOMAIN_BASE_ENV

    monkeypatch.delenv(DOMAIN_BASE_ENV, raising=False)
