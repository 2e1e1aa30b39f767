"""end_orphans_of_dead_supervisors leaves run processes of other PID namespaces alone.

A benchmark in a container names its supervisor by the container's PIDs; seen from the host,
that PID is another process (PID 1: init), so without the namespace check every orchestrate
started on the host killed the container's runs (found running the container proof). Real
processes: one in a new PID namespace (unshare, as root) and one beside the test, both
carrying a run token and a supervisor that, read in the host's namespace, is dead.
"""

from __future__ import annotations

import os
import subprocess
import time

import psutil
import pytest

from slam_bench.orchestration.subreaper import (
    RUN_TOKEN_ENV,
    SUPERVISOR_ENV,
    end_orphans_of_dead_supervisors,
)

pytestmark = pytest.mark.e2e

# PID 1 exists in every namespace, but no start time reads like this: a dead supervisor.
DEAD_SUPERVISOR = "1:not-a-start-time"


def _carrier_env(token: str) -> list[str]:
    return ["env", f"{RUN_TOKEN_ENV}={token}", f"{SUPERVISOR_ENV}={DEAD_SUPERVISOR}"]


def _wait_for_child(parent: psutil.Process) -> psutil.Process:
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        kids = [k for k in parent.children() if k.name() == "sleep"]
        if kids:
            return kids[0]
        time.sleep(0.05)
    raise AssertionError("unshare started no sleep")


def test_run_processes_of_another_pid_namespace_are_not_taken_for_orphans() -> None:
    token = f"subreaper-test-{os.getpid()}"
    here = subprocess.Popen([*_carrier_env(token), "sleep", "60"])
    # Only the process inside the new namespace carries the token, not unshare itself.
    outer = subprocess.Popen(
        ["unshare", "--pid", "--fork", *_carrier_env(token), "sleep", "60"], stderr=subprocess.PIPE
    )
    inside = None
    try:
        try:
            inside = _wait_for_child(psutil.Process(outer.pid))
        except AssertionError:
            if outer.poll() is not None:
                why = outer.stderr.read().decode().strip() if outer.stderr else ""
                pytest.skip(f"unshare --pid refused here: {why}")
            raise
        assert os.readlink(f"/proc/{inside.pid}/ns/pid") != os.readlink("/proc/self/ns/pid")
        killed = end_orphans_of_dead_supervisors()
        assert here.pid in killed  # the sweep works: its own namespace's orphan dies
        assert inside.pid not in killed and inside.is_running()
    finally:
        if inside is not None and inside.is_running():
            inside.kill()
        for proc in (here, outer):
            if proc.poll() is None:
                proc.kill()
        outer.wait(timeout=10)
        here.wait(timeout=10)
