"""`slam-bench monitor` joins a real run (its own process, same ROS domain) and shows the
evaluator's live metrics and the player's state as they change (domain 28)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys

import pytest

from slam_bench.datasets.synthetic import SyntheticOptions, generate
from slam_bench.orchestration.builtins import builtin_command
from slam_bench.orchestration.run import execute_run
from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits, RunSpec, SequenceSpec
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN = 28


@pytest.fixture(scope="module")
def monitored_run(tmp_path_factory: pytest.TempPathFactory):
    synth = generate(tmp_path_factory.mktemp("synth"), SyntheticOptions(length=12.0, seed=3))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    base = [sys.executable, "-m", "slam_bench", "monitor", "--domain-id", str(DOMAIN)]
    monitors = {
        fmt: subprocess.Popen(
            [*base, "--timeout", "240", *extra],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            start_new_session=True,
        )
        for fmt, extra in (("table", []), ("json", ["--json"]))
    }
    try:
        out = tmp_path_factory.mktemp("results") / "synthetic" / "odom_slam" / "run-1"
        spec = RunSpec(
            sequence=SequenceSpec(
                name="synthetic",
                path=str(synth.bag),
                reader_options={"preset": "mit_stata"},
                reference=str(synth.ground_truth_tum),
            ),
            algorithm=AlgorithmSpec(name="odom_slam", command=builtin_command("odom_slam")),
            iteration=1,
            output_dir=str(out),
            domain_id=DOMAIN,
            rate=1.0,
            limits=Limits(startup_timeout_s=60, wall_timeout_s=180, final_map_grace_s=5),
        )
        result = execute_run(spec)
    finally:
        outputs = {fmt: _stop(proc) for fmt, proc in monitors.items()}
    # (the run, the table's stdout and stderr, `monitor --json`'s stdout and stderr)
    return (result, *outputs["table"], *outputs["json"])


def _stop(monitor: subprocess.Popen[str]) -> tuple[str, str]:
    os.killpg(monitor.pid, signal.SIGINT)
    try:
        return monitor.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(monitor.pid, signal.SIGKILL)
        return monitor.communicate()


def test_the_run_itself_is_ok(monitored_run) -> None:
    result = monitored_run[0]
    assert result.status == layout.STATUS_OK, result.reason


def test_monitor_shows_live_metrics_that_change(monitored_run) -> None:
    _, stdout, stderr, _, _ = monitored_run
    # Each update is one line (not a tty): "player <state> ... | scans N  maps M  ATE ...";
    # updates that arrive before the evaluator's first status read "player ... | metrics -".
    metric_lines = [
        part
        for line in stdout.splitlines()
        if " | " in line and (part := line.split(" | ", 1)[1]) != "metrics -"
    ]
    assert metric_lines, f"no metric lines; stdout={stdout!r} stderr={stderr!r}"
    matches = [re.match(r"scans\s+(\d+)", line) for line in metric_lines]
    scans = [int(m.group(1)) if m else -1 for m in matches]
    assert len(set(scans)) >= 2, f"the scan count never changed: {scans}"
    assert max(scans) > 100
    ates = [
        float(m.group(1)) for line in metric_lines if (m := re.search(r"ATE ([0-9.]+) m", line))
    ]
    assert ates and all(0.0 <= a < 5.0 for a in ates), metric_lines[-3:]
    occupied = [
        float(m.group(1)) for line in metric_lines if (m := re.search(r"occupied ([0-9.]+)", line))
    ]
    assert occupied and 0.0 < occupied[-1] < 1.0


def test_monitor_sees_the_player_finish(monitored_run) -> None:
    _, stdout, _, _, _ = monitored_run
    player_states = [
        line.split()[1]
        for line in stdout.splitlines()
        if line.startswith("player ") and " | " in line
    ]
    assert "playing" in player_states or any(s.startswith("play") for s in player_states), (
        player_states[:5]
    )
    assert player_states[-1] == "finished", player_states[-5:]


def test_monitor_json_lines_are_records_that_change(monitored_run) -> None:
    """--json: one protocol.MonitorRecord per line (what the service's live page reads), the
    same run seen as the table shows it: scans counted up, the player ends "finished"."""
    _, _, _, stdout, stderr = monitored_run
    records = [json.loads(line) for line in stdout.splitlines()]
    assert records, f"no JSON lines; stderr={stderr!r}"
    scans = [r["scans_processed"] for r in records if "scans_processed" in r]
    assert len(set(scans)) >= 2 and max(scans) > 100, scans
    assert records[-1]["player_state"] == "finished", records[-3:]
    ates = [r["ate_rmse"] for r in records if r.get("ate_rmse") is not None]
    assert ates and all(0.0 <= a < 5.0 for a in ates)
