"""The unit group's guard (conftest.py): an unmarked test that starts a process, by any of the
routes Python has, or imports ROS, fails with the hint to mark it e2e. If a Python upgrade opens
a route the guard does not cover, this file says so; no process starts either way."""

from __future__ import annotations

import importlib
import multiprocessing
import os
import subprocess
import sys
from typing import Any

import pytest

HINT = "mark the test @pytest.mark.e2e"


@pytest.mark.parametrize("close_fds", [True, False])  # False takes subprocess's posix_spawn path
def test_subprocess_is_refused(close_fds: bool) -> None:
    with pytest.raises(RuntimeError, match=HINT):
        subprocess.run(["true"], close_fds=close_fds)
    with pytest.raises(RuntimeError, match=HINT):
        subprocess.check_output([sys.executable, "-c", "pass"])


@pytest.mark.parametrize("method", ["fork", "spawn", "forkserver"])
def test_multiprocessing_is_refused(method: str) -> None:
    ctx: Any = multiprocessing.get_context(method)  # typeshed's BaseContext lacks Process
    proc = ctx.Process(target=os.getpid)
    with pytest.raises(RuntimeError, match=HINT):
        proc.start()


def test_os_level_spawns_are_refused() -> None:
    for start in (
        os.fork,
        lambda: os.system("true"),
        lambda: os.spawnlp(os.P_WAIT, "true", "true"),
        lambda: os.posix_spawnp("true", ["true"], dict(os.environ)),
    ):
        with pytest.raises(RuntimeError, match=HINT):
            start()


@pytest.mark.parametrize(
    "name", ["rclpy", "rclpy.serialization", "geometry_msgs.msg", "builtin_interfaces.msg"]
)
def test_ros_imports_are_refused(name: str) -> None:
    with pytest.raises(ImportError, match=HINT):
        importlib.import_module(name)


@pytest.mark.e2e
def test_an_e2e_test_may_start_processes() -> None:
    assert subprocess.run(["true"]).returncode == 0
    assert os.system("true") == 0
