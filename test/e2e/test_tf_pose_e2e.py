"""Pose type "tf": the SLAM's map -> odom on /tf composed with the player's odom -> base_link.

The composer's rules on plain data (no ROS), then two real runs through execute_run (domains 81,
82) with the external fixture in TF mode:
map -> odom stamped with each scan (lockstep), and republished at a fixed rate with the current
sim time (rate 1). In both, trajectory.tum must be correction(t) ∘ odometry(t) at its stamps.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from slam_bench.core.map_odom import MapOdomComposer, compose
from slam_bench.core.types import Pose2D

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "external_slam.py"
S = 1_000_000_000


def _fixture_module():
    spec = importlib.util.spec_from_file_location("external_slam_fixture", FIXTURE)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# --- the composer ---------------------------------------------------------------------------
def _collector() -> tuple[list[tuple[int, Pose2D]], MapOdomComposer]:
    out: list[tuple[int, Pose2D]] = []
    return out, MapOdomComposer(lambda ns, p: out.append((ns, p)))


def test_compose_is_map_odom_then_odom_base() -> None:
    p = compose(Pose2D(1.0, 2.0, math.pi / 2), Pose2D(1.0, 0.0, 0.1))
    assert (p.x, p.y, p.yaw) == pytest.approx((1.0, 3.0, math.pi / 2 + 0.1))


def test_pose_waits_for_the_next_stamp_and_for_odometry_then_interpolates() -> None:
    out, c = _collector()
    c.add_odom(0, Pose2D(0.0, 0.0, 0.0))
    c.add_map_odom(1 * S, Pose2D(10.0, 0.0, 0.0))
    assert out == []  # the stamp is not final: another map->odom at 1 s may replace it
    c.add_map_odom(1 * S, Pose2D(20.0, 0.0, 0.0))  # same stamp: the last one wins
    c.add_map_odom(3 * S, Pose2D(30.0, 0.0, 0.0))
    assert out == []  # 1 s is final, but odometry only reaches 0 s
    c.add_odom(2 * S, Pose2D(2.0, 4.0, 0.2))
    assert len(out) == 1 and out[0][0] == 1 * S
    assert (out[0][1].x, out[0][1].y, out[0][1].yaw) == pytest.approx((21.0, 2.0, 0.1))
    assert c.pending() == 1


def test_flush_holds_the_last_odometry_briefly_and_drops_what_odometry_cannot_explain() -> None:
    out, c = _collector()
    c.add_map_odom(0, Pose2D(5.0, 0.0, 0.0))  # before any odometry: dropped
    c.add_odom(1 * S, Pose2D(1.0, 0.0, 0.0))
    c.add_odom(2 * S, Pose2D(2.0, 0.0, 0.0))
    c.add_map_odom(2 * S + S // 5, Pose2D(0.0, 1.0, 0.0))  # 0.2 s after the last odometry
    c.add_map_odom(5 * S, Pose2D(0.0, 2.0, 0.0))  # 3 s after: the clock lingering, dropped
    c.flush()
    assert [(ns, p.x, p.y) for ns, p in out] == [(2 * S + S // 5, 2.0, 1.0)]
    assert c.dropped == 2 and c.pending() == 0


def test_yaw_interpolates_on_the_short_arc() -> None:
    out, c = _collector()
    c.add_odom(0, Pose2D(0.0, 0.0, math.pi - 0.1))
    c.add_odom(2 * S, Pose2D(0.0, 0.0, -math.pi + 0.1))
    c.add_map_odom(1 * S, Pose2D(0.0, 0.0, 0.0))
    c.flush()
    assert abs(abs(out[0][1].yaw) - math.pi) < 1e-9


# --- real runs ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory):
    from slam_bench.datasets.synthetic import SyntheticOptions, generate

    return generate(tmp_path_factory.mktemp("synth"), SyntheticOptions(length=8.0))


def _run(synthetic, out: Path, domain: int, extra: list[str], rate: float, duration: float | None):
    from slam_bench.orchestration.run import execute_run
    from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits, RunSpec, SequenceSpec

    seq = SequenceSpec(
        name="synthetic",
        path=str(synthetic.bag),
        reader_options={"preset": "mit_stata"},
        reference=str(synthetic.ground_truth_tum),
    )
    alg = AlgorithmSpec(
        name="external_tf", command=[sys.executable, str(FIXTURE), "--tf", *extra], pose_type="tf"
    )
    spec = RunSpec(
        sequence=seq,
        algorithm=alg,
        iteration=1,
        output_dir=str(out),
        domain_id=domain,
        rate=rate,
        duration_s=duration,
        limits=Limits(startup_timeout_s=30, final_map_grace_s=2, wall_timeout_s=120),
    )
    return execute_run(spec)


def _expected(synthetic, stamps: np.ndarray, duration: float | None) -> np.ndarray:
    """correction(t) ∘ odometry interpolated at t, for each stamp; odometry held at the ends of
    what the player played (the first `duration` seconds)."""
    from slam_bench.core.geometry import compose as compose_arrays
    from slam_bench.datasets.open import open_sequence

    seq = open_sequence(synthetic.bag, preset="mit_stata")
    odom = np.array([(o.stamp, o.x, o.y, o.yaw) for o in seq.odometry()])
    if duration is not None:
        start = min(odom[0, 0], next(iter(seq.scans())).stamp)
        odom = odom[odom[:, 0] <= start + duration]
    yaw = np.unwrap(odom[:, 3])
    base = np.stack(
        [np.interp(stamps, odom[:, 0], odom[:, i]) for i in (1, 2)]
        + [np.interp(stamps, odom[:, 0], yaw)],
        axis=-1,
    )
    correction = np.array([_fixture_module().tf_correction(t) for t in stamps])
    return compose_arrays(correction, base)


def _check_trajectory(out: Path, synthetic, duration: float | None = None) -> np.ndarray:
    from slam_bench.core.geometry import wrap_angle

    est = np.loadtxt(out / "trajectory.tum", ndmin=2)
    want = _expected(synthetic, est[:, 0], duration)
    assert np.abs(est[:, 1:3] - want[:, :2]).max() < 1e-6
    yaw = 2.0 * np.arctan2(est[:, 6], est[:, 7])
    assert np.abs(wrap_angle(yaw - want[:, 2])).max() < 1e-6
    assert np.all(np.diff(est[:, 0]) > 0)
    return est


@pytest.mark.e2e
def test_map_odom_stamped_per_scan_in_lockstep(synthetic, tmp_path: Path) -> None:
    res = _run(synthetic, tmp_path, 81, [], rate=0.0, duration=None)
    assert res.status == "ok", res.reason
    run = json.loads((tmp_path / "run.json").read_text())
    scans = run["player"]["scans_published"]
    est = _check_trajectory(tmp_path, synthetic)
    assert scans > 300 and len(est) == scans  # one pose per scan, at the scan stamps
    assert run["player"]["scans_timed_out"] == 0
    assert res.resources["per_scan_latency_ms"]["n"] == scans
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["ate_rmse"] is not None and 0.0 < metrics["ate_rmse"] < 2.0


@pytest.mark.e2e
def test_map_odom_at_a_fixed_rate_with_current_stamps(synthetic, tmp_path: Path) -> None:
    res = _run(synthetic, tmp_path, 82, ["--tf-rate", "30"], rate=1.0, duration=5.0)
    assert res.status == "ok", res.reason
    est = _check_trajectory(tmp_path, synthetic, duration=5.0)
    assert len(est) > 25  # ~30 Hz over 5 s, repeated stamps merged (fewer on a loaded machine)
    run = json.loads((tmp_path / "run.json").read_text())
    assert est[-1, 0] <= run["player"]["last_stamp"] + 0.6  # nothing long after the end
    assert json.loads((tmp_path / "metrics.json").read_text())["ate_rmse"] is not None
