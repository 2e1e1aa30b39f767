"""A SLAM that is not built on slam_bench's node code, benchmarked through execute_run: the
contract (topics, sim time, a pose as nav_msgs/Odometry) is all it needs. Also the failure
paths: a crash and a SLAM that never subscribes are recorded, not raised, and leave no process.
Real processes, real DDS (domains 21-27, 29)."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from slam_bench.orchestration.run import execute_run
from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits, RunSpec, SequenceSpec
from slam_bench.results import layout

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "external_slam.py"


def _spec(
    datasets_dir: Path, out: Path, domain: int, extra_args: list[str], limits: Limits
) -> RunSpec:
    intel = datasets_dir / "intel"
    seq = SequenceSpec(
        name="intel",
        path=str(intel / "intel-odom.clf"),
        reference=str(intel / "intel-reference.tum"),
    )
    alg = AlgorithmSpec(
        name="external",
        command=[sys.executable, str(FIXTURE), *extra_args],
        parameters={"pose_topic": "/external/odom"},
        pose_topic="/external/odom",
        pose_type="Odometry",
    )
    return RunSpec(
        sequence=seq,
        algorithm=alg,
        iteration=1,
        output_dir=str(out),
        domain_id=domain,
        rate=0.0,
        duration_s=120.0,
        limits=limits,
    )


def _no_survivors(run_dir: Path) -> None:
    run = json.loads((run_dir / layout.RUN_JSON).read_text())
    for name, proc in run["processes"].items():
        assert proc["exit_code"] is not None, name
        with pytest.raises(ProcessLookupError):
            os.killpg(proc["pid"], 0)  # the whole group is gone


@pytest.mark.e2e
def test_external_slam_publishing_odometry(datasets_dir: Path, tmp_path: Path) -> None:
    res = execute_run(
        _spec(
            datasets_dir,
            tmp_path,
            21,
            [],
            Limits(startup_timeout_s=30, final_map_grace_s=3, wall_timeout_s=90),
        )
    )
    assert res.status == layout.STATUS_OK, res.reason
    run = json.loads((tmp_path / layout.RUN_JSON).read_text())
    published = run["player"]["scans_published"]
    lines = (tmp_path / layout.TRAJECTORY).read_text().splitlines()
    assert published > 20 and len(lines) == published
    assert res.resources["per_scan_latency_ms"]["n"] == published  # stamps matched, lockstep
    assert res.metrics["ate_rmse"] is not None and res.metrics["ate_rmse"] > 0
    assert float((tmp_path / layout.RMSE_TXT).read_text()) == pytest.approx(res.metrics["ate_rmse"])
    assert list((tmp_path / layout.MAPS_DIR).glob("map_*.yaml"))
    _no_survivors(tmp_path)


@pytest.mark.e2e
def test_lost_first_pose_costs_the_start_up_wait_not_the_run(
    datasets_dir: Path, tmp_path: Path
) -> None:
    """Lockstep: no answer to the first scan within the start-up timeout is not yet a stall (the
    pose may have been lost before discovery completed); the second scan gets its own chance."""
    spec = _spec(
        datasets_dir,
        tmp_path,
        29,
        ["--skip-first-pose"],
        Limits(startup_timeout_s=6, stall_timeout_sim_s=5, final_map_grace_s=2, wall_timeout_s=120),
    )
    res = execute_run(replace(spec, duration_s=40.0))
    assert res.status == layout.STATUS_OK, res.reason
    run = json.loads((tmp_path / layout.RUN_JSON).read_text())
    assert run["player"]["scans_timed_out"] == 1
    lines = (tmp_path / layout.TRAJECTORY).read_text().splitlines()
    assert len(lines) == run["player"]["scans_published"] - 1 > 5
    _no_survivors(tmp_path)


@pytest.mark.e2e
def test_crash_is_recorded_with_exit_code_and_stderr(datasets_dir: Path, tmp_path: Path) -> None:
    res = execute_run(
        _spec(
            datasets_dir,
            tmp_path,
            22,
            ["--crash-after", "5"],
            Limits(startup_timeout_s=30, final_map_grace_s=2, wall_timeout_s=90),
        )
    )
    assert res.status == layout.STATUS_FAILED
    assert "exited with code 3" in (res.reason or "") and "simulated crash" in (res.reason or "")
    assert res.exit_codes["slam"] == 3
    # what the SLAM had published before dying is kept
    assert len((tmp_path / layout.TRAJECTORY).read_text().splitlines()) == 5
    _no_survivors(tmp_path)


@pytest.mark.e2e
def test_slam_that_never_subscribes_is_a_startup_timeout(
    datasets_dir: Path, tmp_path: Path
) -> None:
    res = execute_run(
        _spec(
            datasets_dir,
            tmp_path,
            23,
            ["--ignore-scans"],
            Limits(startup_timeout_s=4, final_map_grace_s=1, wall_timeout_s=60),
        )
    )
    assert res.status == layout.STATUS_FAILED
    assert (res.reason or "").startswith("startup timeout")
    _no_survivors(tmp_path)


@pytest.mark.e2e
def test_slam_that_stops_answering_is_a_stall(datasets_dir: Path, tmp_path: Path) -> None:
    res = execute_run(
        _spec(
            datasets_dir,
            tmp_path,
            24,
            ["--hang-after", "5"],
            Limits(
                startup_timeout_s=30, stall_timeout_sim_s=3, final_map_grace_s=1, wall_timeout_s=60
            ),
        )
    )
    assert res.status == layout.STATUS_TIMEOUT
    assert (res.reason or "").startswith("stalled")
    assert len((tmp_path / layout.TRAJECTORY).read_text().splitlines()) == 5
    _no_survivors(tmp_path)


@pytest.mark.e2e
def test_wall_clock_limit_is_a_timeout(datasets_dir: Path, tmp_path: Path) -> None:
    spec = _spec(
        datasets_dir,
        tmp_path,
        25,
        [],
        Limits(startup_timeout_s=30, final_map_grace_s=1, wall_timeout_s=8),
    )
    spec = RunSpec(**{**spec.__dict__, "rate": 1.0})  # real time: 120 s of data > 8 s limit
    res = execute_run(spec)
    assert res.status == layout.STATUS_TIMEOUT
    assert "wall-clock limit" in (res.reason or "")
    _no_survivors(tmp_path)


@pytest.mark.e2e
def test_stop_event_tears_the_run_down(datasets_dir: Path, tmp_path: Path) -> None:
    import threading

    stop = threading.Event()
    spec = _spec(
        datasets_dir,
        tmp_path,
        26,
        [],
        Limits(startup_timeout_s=30, final_map_grace_s=1, wall_timeout_s=60),
    )
    spec = RunSpec(**{**spec.__dict__, "rate": 1.0})
    timer = threading.Timer(8.0, stop.set)
    timer.start()
    try:
        res = execute_run(spec, stop_event=stop)
    finally:
        timer.cancel()
    assert res.status == layout.STATUS_FAILED and res.reason == "stopped by the orchestrator"
    assert res.wall_time_s < 60  # 8 s to the stop, then a quick teardown (loaded machine: slack)
    _no_survivors(tmp_path)


def test_unreadable_sequence_is_a_failed_run_not_an_exception(tmp_path: Path) -> None:
    seq = SequenceSpec(name="missing", path=str(tmp_path / "nope.bag"))
    alg = AlgorithmSpec(name="external", command=[sys.executable, str(FIXTURE)])
    res = execute_run(
        RunSpec(
            sequence=seq, algorithm=alg, iteration=1, output_dir=str(tmp_path / "run"), domain_id=27
        )
    )
    assert res.status == layout.STATUS_FAILED and "nope.bag" in (res.reason or "")
    assert (tmp_path / "run" / layout.RUN_JSON).is_file()
