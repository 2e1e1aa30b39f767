"""The live page's data: the monitor's JSON lines (`--json`) read back, joined with
the live registry (runs in flight) and results.json (finished runs)."""

from __future__ import annotations

import json
from pathlib import Path

from slam_bench.orchestration.live_registry import REGISTRY_NAME, LiveRegistry
from slam_bench.protocol import EvaluatorStatus, PlayerSummary, monitor_record
from slam_bench.service.live import MonitorLog, parse_monitor_line, snapshot

# Lines as `slam-bench monitor --json` writes them, from the statuses a real run published
# (the player's latched status, the evaluator's live metrics), through the monitor's own
# protocol.monitor_record.
PLAYER: PlayerSummary = {"state": "playing", "scans_published": 22, "last_stamp": 1304000002.105}
METRICS: EvaluatorStatus = {
    "scans_processed": 20,
    "maps_received": 1,
    "ate_rmse": 0.031,
    "occupied_proportion": 0.0488,
    "map_update_rate": 0.53,
    "sim_time": 1304000002.1,
}
RUNNING = json.dumps(
    {"run": "tiny/odom_slam/run-2", "domain": 87, **monitor_record(PLAYER, METRICS)}
)
EARLY = json.dumps(
    {
        "run": "tiny/odom_slam/run-1",
        "domain": 86,
        **monitor_record({"state": "starting", "scans_published": 0}, None),
    }
)


def test_monitor_lines_parse_back_into_numbers() -> None:
    rec = parse_monitor_line(RUNNING)
    assert rec == {
        "run": "tiny/odom_slam/run-2",
        "domain": 87,
        "player_state": "playing",
        "scans_sent": 22,
        "last_stamp": 1304000002.105,
        "scans_processed": 20,
        "maps": 1,
        "ate_rmse": 0.031,
        "occupied_proportion": 0.0488,
        "map_update_rate": 0.53,
        "sim_time": 1304000002.1,
    }
    early = parse_monitor_line(EARLY)
    assert early == {
        "run": "tiny/odom_slam/run-1",
        "domain": 86,
        "player_state": "starting",
        "scans_sent": 0,
        "last_stamp": None,
    }
    assert parse_monitor_line("monitor: watching tiny/odom_slam/run-1 of ...") is None
    assert parse_monitor_line(RUNNING[:40]) is None  # a line the monitor is still writing
    assert parse_monitor_line('{"domain": 3}') is None  # not a run's line


def test_snapshot_joins_registry_monitor_and_results(tmp_path: Path) -> None:
    results, tmp = tmp_path / "results", tmp_path / "tmp"
    results.mkdir()
    log = tmp_path / "monitor.stdout.log"
    log.write_text(EARLY + "\n" + RUNNING + "\n" + RUNNING[:40])  # the last line is unfinished
    (results / "results.json").write_text(
        json.dumps(
            {
                "runs": [
                    {
                        "sequence": "tiny",
                        "algorithm": "odom_slam",
                        "iteration": 1,
                        "status": "ok",
                        "metrics": {"ate_rmse": 0.03, "occupied_proportion": 0.05},
                        "reused": True,
                        "resources": {"scans_processed": 192},
                        "wall_time_s": 50.0,
                        "reason": None,
                    }
                ]
            }
        )
    )
    runs = ["tiny/odom_slam/run-1", "tiny/odom_slam/run-2", "tiny/tiny_slam/run-1"]
    with LiveRegistry(results, tmp / REGISTRY_NAME) as reg:
        reg.run_started("tiny/odom_slam/run-2", 87)
        snap = snapshot(
            {"id": 1}, runs, results, tmp, MonitorLog(log), running=True, scans={"tiny": 88}
        )
    rows = {r["run"]: r for r in snap["runs"]}
    assert rows["tiny/odom_slam/run-1"]["state"] == "ok"
    assert rows["tiny/odom_slam/run-1"]["reused"] is True
    assert rows["tiny/odom_slam/run-1"]["scans_processed"] == 192
    assert rows["tiny/odom_slam/run-2"]["state"] == "running"
    assert rows["tiny/odom_slam/run-2"]["scans_sent"] == 22
    assert rows["tiny/odom_slam/run-2"]["ate_rmse"] == 0.031
    assert rows["tiny/odom_slam/run-2"]["progress"] == 0.25  # 22 of 88 scans sent
    assert rows["tiny/tiny_slam/run-1"] == {"run": "tiny/tiny_slam/run-1", "state": "pending"}
    assert (snap["finished_runs"], snap["total_runs"]) == (1, 3)


def test_every_monitor_field_is_described_in_the_api_run_model() -> None:
    """The live page's rows carry the monitor's records: each of their keys is a documented
    field of the API's run model (service/models.RunView), not only an extra key."""
    from slam_bench.protocol import MonitorRecord
    from slam_bench.service.models import RunView

    keys = MonitorRecord.__required_keys__ | MonitorRecord.__optional_keys__
    assert keys <= set(RunView.model_fields), keys - set(RunView.model_fields)
