"""One real benchmark run, end to end: player -> odom_slam -> recorder (+ evaluator) -> files,
over real DDS (domain 20), on a short synthetic sequence (~15 m), in lockstep: the player and
the recorder are nodes of the harness process, the SLAM runs in its own.
Checks every per-run file of results/layout.py exists and holds something sensible."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import yaml
from PIL import Image

from slam_bench.datasets.synthetic import SyntheticOptions, generate
from slam_bench.metrics.maps import compute_map_metrics
from slam_bench.metrics.maps.io import load_map
from slam_bench.orchestration.builtins import builtin_command
from slam_bench.orchestration.run import execute_run
from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits, RunSpec, SequenceSpec
from slam_bench.results import layout

pytestmark = pytest.mark.e2e


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory):
    return generate(tmp_path_factory.mktemp("synth"), SyntheticOptions(length=15.0))


@pytest.fixture(scope="module")
def run(synthetic, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("results") / "synthetic" / "odom_slam" / "run-1"
    spec = RunSpec(
        sequence=SequenceSpec(
            name="synthetic",
            path=str(synthetic.bag),
            reader_options={"preset": "mit_stata"},
            reference=str(synthetic.ground_truth_tum),
        ),
        algorithm=AlgorithmSpec(
            name="odom_slam", command=builtin_command("odom_slam"), parameters={"odom_wait_s": 3.0}
        ),  # exactness, even when loaded
        iteration=1,
        output_dir=str(out),
        domain_id=20,
        rate=0.0,
        limits=Limits(startup_timeout_s=30, wall_timeout_s=120, final_map_grace_s=5),
    )
    return execute_run(spec), out


def test_run_is_ok(run) -> None:
    result, out = run
    assert result.status == layout.STATUS_OK, result.reason
    assert result.dir == str(out)
    rj = json.loads((out / layout.RUN_JSON).read_text())
    # the recorder (and the evaluator in it) runs in the harness process with the player
    assert rj["status"] == "ok" and set(rj["exit_codes"]) == {"slam", "harness"}
    assert "--recorder-args" in rj["commands"]["harness"]
    assert all(code == 0 for code in rj["exit_codes"].values()), rj["exit_codes"]
    assert rj["commands"]["slam"][:4] == builtin_command("odom_slam")
    for proc in rj["processes"].values():
        with pytest.raises(ProcessLookupError):
            os.killpg(proc["pid"], 0)  # no process group outlives the run


def test_trajectory_has_one_pose_per_scan(run) -> None:
    result, out = run
    rj = json.loads((out / layout.RUN_JSON).read_text())
    scans = rj["player"]["scans_published"]
    assert scans > 100  # 15 m at 0.8 m/s, 40 Hz
    rows = [line.split() for line in (out / layout.TRAJECTORY).read_text().splitlines()]
    assert len(rows) == scans and all(len(r) == 8 for r in rows)
    stamps = [float(r[0]) for r in rows]
    assert stamps == sorted(stamps)
    assert result.resources["scans_processed"] == scans


def test_input_counts_reach_run_json_and_match(run) -> None:
    """A built-in's counts of what it received reach run.json through the recorder and match
    what the player sent, message for message."""
    _, out = run
    rj = json.loads((out / layout.RUN_JSON).read_text())
    got = rj["recorder"]["slam_input"]
    assert got == {
        "scans_received": rj["player"]["scans_published"],
        "odom_received": rj["player"]["odom_published"],
        "reliability": "reliable",
    }
    assert rj["player"]["scans_timed_out"] == 0


def test_trajectory_is_the_interpolated_odometry(run, synthetic) -> None:
    """odom_slam's pose is the odometry at the scan stamp: any lost, late or out-of-order
    odometry message between the player and the SLAM shows up here."""
    from slam_bench.datasets.open import open_sequence

    _, out = run
    seq = open_sequence(synthetic.bag, preset="mit_stata")
    odom = np.array([(o.stamp, o.x, o.y) for o in seq.odometry()])
    est = np.loadtxt(out / layout.TRAJECTORY)
    expected_x = np.interp(est[:, 0], odom[:, 0], odom[:, 1])
    expected_y = np.interp(est[:, 0], odom[:, 0], odom[:, 2])
    assert np.abs(est[:, 1] - expected_x).max() < 1e-6
    assert np.abs(est[:, 2] - expected_y).max() < 1e-6


def test_maps_and_gif(run) -> None:
    _, out = run
    updates = sorted((out / layout.MAPS_DIR).glob("map_*.yaml"))
    assert len(updates) >= 2
    stamps = [yaml.safe_load(p.read_text())["stamp"] for p in updates]
    assert stamps == sorted(stamps)
    assert all(p.with_suffix(".png").is_file() for p in updates)  # lossless, compressed
    final = yaml.safe_load((out / layout.FINAL_MAP_YAML).read_text())
    assert final["resolution"] == pytest.approx(0.05) and (out / layout.FINAL_MAP_PGM).is_file()
    with Image.open(out / layout.MAP_GIF) as gif:
        assert getattr(gif, "n_frames", 1) >= 2 and max(gif.size) <= 480


def test_metrics(run) -> None:
    result, out = run
    m = json.loads((out / layout.METRICS_JSON).read_text())
    for key in (
        "ate_rmse",
        "ate",
        "rpe",
        "relations",
        "occupied_proportion",
        "corners",
        "enclosed_areas",
        "parameters",
        "notes",
    ):
        assert key in m, key
    rmse = float((out / layout.RMSE_TXT).read_text())
    assert 0.0 < rmse < 2.0 and rmse == pytest.approx(m["ate_rmse"])  # odometry drift over 15 m
    assert 0.0 < float((out / layout.OCCUPIED_TXT).read_text()) < 1.0
    # The text files hold the metrics of the final map as stored (map.pgm + map.yaml), computed
    # again here from that file; a floor of rooms has corners.
    again = compute_map_metrics(load_map(out / layout.FINAL_MAP_YAML))
    corners = int((out / layout.CORNERS_TXT).read_text())
    assert corners == m["corners"] == again["corners"] and corners > 0
    assert int((out / layout.ENCLOSED_TXT).read_text()) == m["enclosed_areas"]
    assert m["enclosed_areas"] == again["enclosed_areas"]
    assert result.metrics["ate_rmse"] == m["ate_rmse"]


def test_resources(run) -> None:
    result, out = run
    r = json.loads((out / layout.RESOURCES_JSON).read_text())
    for key in (
        "wall_time_s",
        "cpu_seconds",
        "peak_rss_bytes",
        "cpu_percent",
        "per_scan_latency_ms",
        "scans_processed",
        "sequence_duration_s",
        "real_time_factor",
        "harness_cpu_seconds",
    ):
        assert key in r, key
    assert r["cpu_seconds"] > 0 and r["peak_rss_bytes"] > 10_000_000
    assert r["per_scan_latency_ms"]["n"] == r["scans_processed"]
    assert r["per_scan_latency_ms"]["median"] > 0
    assert r["sequence_duration_s"] > 10 and r["real_time_factor"] > 0
    assert r["harness_cpu_seconds"] > 0
    assert set(r["harness_cpu_by_process"]) == {"harness"}
    assert r["harness_cpu_by_process"]["harness"] == r["harness_cpu_seconds"]
    for name in ("harness", "slam"):
        assert (out / layout.LOGS_DIR / f"{name}.stdout.log").is_file()
        assert (out / layout.LOGS_DIR / f"{name}.stderr.log").is_file()
