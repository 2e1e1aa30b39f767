"""Issue 10 item 12: `slam-bench monitor` without --domain-id says what it waits for while no
benchmark runs, and finds a running benchmark's domains itself through the live registry the
orchestrator keeps under the system temp dir (TMPDIR points it at this test's own folder).
ROS_DOMAIN_ID 80 (this file's)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from slam_bench.orchestration import live_registry
from slam_bench.orchestration.live_registry import LiveRegistry, live_runs

REPO = Path(__file__).resolve().parents[2]
DOMAIN = 80


def env_for(tmp: Path) -> dict[str, str]:
    return {
        **os.environ,
        "TMPDIR": str(tmp),
        "PYTHONPATH": str(REPO),
        "PYTHONUNBUFFERED": "1",
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "SLAM_BENCH_DOMAIN_BASE": str(DOMAIN),
    }


@pytest.mark.e2e
def test_registry_lists_live_runs_and_drops_dead_benchmarks(tmp_path: Path) -> None:
    folder = tmp_path / "live"
    folder.mkdir()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    stale = folder / f"{dead.stdout.strip()}.json"
    stale.write_text(
        json.dumps(
            {
                "pid": int(dead.stdout),
                "create_time": 1.0,
                "output": "/x",
                "runs": [{"domain": 3, "run": "a/b/run-1"}],
            }
        )
    )
    assert live_runs(folder) == ([], 0)  # its orchestrator is gone
    with LiveRegistry(tmp_path / "out", folder) as reg:
        assert not stale.exists()  # removed by the next orchestrator
        assert live_runs(folder) == ([], 1)
        reg.run_started("s/odom/run-1", 81)
        reg.run_started("s/odom/run-2", 82)
        runs, n = live_runs(folder)
        out = str(tmp_path / "out")
        assert n == 1 and [(r.domain, r.run, r.output) for r in runs] == [
            (81, "s/odom/run-1", out),
            (82, "s/odom/run-2", out),
        ]
        reg.run_finished(81)
        assert [r.domain for r in live_runs(folder)[0]] == [82]
    assert live_runs(folder) == ([], 0) and list(folder.iterdir()) == []


@pytest.mark.e2e
def test_monitor_without_a_benchmark_says_what_it_waits_for(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "slam_bench", "monitor", "--timeout", "3"],
        capture_output=True,
        text=True,
        timeout=60,
        env=env_for(tmp_path),
    )
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert "waiting for a benchmark run to start" in lines[0]
    assert "no slam-bench orchestrate is running on this machine" in lines[0]
    assert str(tmp_path / live_registry.REGISTRY_NAME) in lines[0]


@pytest.mark.e2e
def test_monitor_finds_a_running_benchmark_by_itself(tmp_path: Path) -> None:
    cfg = tmp_path / "bench.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "iterations": 1,
                "jobs": 1,
                "rate": 1,
                "limits": {"startup_timeout_s": 60, "wall_timeout_s": 180, "final_map_grace_s": 2},
                "sequences": [{"name": "s", "synthetic": {"length": 6, "seed": 5}}],
                "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
            }
        )
    )
    out = tmp_path / "out"
    env = env_for(tmp_path)
    monitor = subprocess.Popen(
        [sys.executable, "-m", "slam_bench", "monitor", "--timeout", "240"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )
    try:
        bench = subprocess.run(
            [
                sys.executable,
                "-m",
                "slam_bench",
                "orchestrate",
                str(cfg),
                "--output",
                str(out),
                "--no-report",
            ],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
        )
        time.sleep(2.0)  # one registry poll: the monitor notices the run has ended
    finally:
        os.killpg(monitor.pid, signal.SIGINT)
        try:
            stdout, stderr = monitor.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(monitor.pid, signal.SIGKILL)
            stdout, stderr = monitor.communicate()
    assert bench.returncode == 0, bench.stdout + bench.stderr
    assert "ok" in bench.stdout
    assert "waiting for a benchmark run to start" in stderr.splitlines()[0], stderr
    assert (
        f"watching s/odom/run-1 of the benchmark writing to {out.resolve()}"
        f" (ROS_DOMAIN_ID {DOMAIN})"
    ) in stderr, stderr
    assert f"s/odom/run-1 (ROS_DOMAIN_ID {DOMAIN}) ended" in stderr, stderr
    rows = [line for line in stdout.splitlines() if line.startswith(f"s/odom/run-1 [{DOMAIN}] ")]
    scans = [int(line.split(" | ")[1].split()[1]) for line in rows if " | scans " in line]
    assert len(set(scans)) >= 2 and max(scans) > 50, rows[-3:]
    assert any("player finished" in line for line in rows), rows[-3:]
    assert list((tmp_path / live_registry.REGISTRY_NAME).glob("*.json")) == []
