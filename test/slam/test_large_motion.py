"""Large motion between scans (an old ~1 Hz log): the synthetic LARGE_MOTION variant has the
asked motion statistics, is deterministic per seed and leaves the default untouched; the two scan
matchers with the large-motion sweep (tiny_slam, hector_slam), run offline on it as the SLAM node
feeds them, end well below odometry's error. gmapping_slam, viny_slam and cartographer_slam are
not held to that here: no test checks them on this variant yet (issue 27 compares them with their
originals on it)."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from slam_bench.core.geometry import relative
from slam_bench.core.types import Trajectory
from slam_bench.core.wire import as_received
from slam_bench.datasets.open import open_sequence
from slam_bench.datasets.synthetic import SyntheticOptions, generate
from slam_bench.datasets.synthetic.options import LARGE_MOTION
from slam_bench.errors import ConfigError
from slam_bench.metrics.trajectory.ate import ate
from slam_bench.slam.hector_slam import HectorSlam
from slam_bench.slam.motion_window import OdometryErrorModel, sweep_offsets
from slam_bench.slam.odom_pairing import pair_in_log_order
from slam_bench.slam.registry import builtin
from slam_bench.slam.tiny_slam import TinySlam

CORES = ("odom_slam", "tiny_slam", "hector_slam")


def _read_tum(path: Path) -> np.ndarray:
    rows = [line.split() for line in path.read_text().splitlines() if not line.startswith("#")]
    return np.array(rows, dtype=np.float64)


@pytest.fixture(scope="module")
def variant(tmp_path_factory: pytest.TempPathFactory):
    return generate(
        tmp_path_factory.mktemp("large_motion"), SyntheticOptions.from_dict(dict(LARGE_MOTION))
    )


def test_variant_has_the_motion_of_a_1hz_log(variant) -> None:
    gt = _read_tum(variant.ground_truth_tum)
    poses = np.column_stack([gt[:, 1:3], 2 * np.arctan2(gt[:, 6], gt[:, 7])])
    step = relative(poses[:-1], poses[1:])
    dist = np.hypot(step[:, 0], step[:, 1])
    turn = np.degrees(np.abs(step[:, 2]))
    moving = (dist > 0.05) | (turn > 1.0)  # not the still time at both ends
    assert 0.8 <= np.median(dist[moving]) <= 1.2
    assert 14.0 <= np.median(turn[moving]) <= 20.0
    assert 40.0 <= np.percentile(turn[moving], 95) <= 52.0
    # the turn rate limit holds on the weave as on the corners (0.72 rad/s at 0.9 Hz)
    assert turn.max() <= math.degrees(LARGE_MOTION["max_turn_rate"] / LARGE_MOTION["rate"]) + 1


def test_variant_deterministic_per_seed(variant, tmp_path: Path) -> None:
    again = generate(tmp_path / "a", SyntheticOptions.from_dict(dict(LARGE_MOTION)))
    for a, b in ((variant.bag, again.bag), (variant.ground_truth_tum, again.ground_truth_tum)):
        assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    other = generate(tmp_path / "b", SyntheticOptions.from_dict({**LARGE_MOTION, "seed": 2}))
    assert other.ground_truth_tum.read_bytes() != variant.ground_truth_tum.read_bytes()


def test_new_options_leave_the_default_cache_key_alone() -> None:
    keys = set(SyntheticOptions().to_dict())
    assert not keys & {"weave_amplitude", "weave_wavelength", "acceleration"}
    assert "weave_amplitude" in SyntheticOptions(weave_amplitude=0.1).to_dict()


@pytest.mark.parametrize(
    "key, value", [("weave_amplitude", 0.5), ("weave_wavelength", 0.5), ("acceleration", 0.0)]
)
def test_bad_motion_option_is_config_error(key: str, value: float) -> None:
    with pytest.raises(ConfigError, match=f"synthetic.{key}"):
        SyntheticOptions.from_dict({key: value})


def _run(core, seq) -> Trajectory:
    stamps, poses = [], []
    for scan, odom in pair_in_log_order(as_received(seq.events())):
        p = core.process(scan, odom)
        stamps.append(scan.stamp)
        poses.append((p.x, p.y, p.yaw))
    a = np.array(poses)
    return Trajectory(np.array(stamps), a[:, :2], a[:, 2])


@pytest.fixture(scope="module")
def variant_ate(variant) -> dict[str, tuple[float, Any]]:
    seq = open_sequence(variant.bag, reference=variant.ground_truth_tum)
    assert seq.reference is not None
    out: dict[str, tuple[float, Any]] = {}
    for name in CORES:
        core = builtin(name).make_core(laser_pose=seq.laser_pose)
        out[name] = (ate(_run(core, seq), seq.reference, alignment="se2").rmse, core)
    return out


@pytest.mark.parametrize("name", ["tiny_slam", "hector_slam"])
def test_core_no_worse_than_odometry_on_large_motion(variant_ate, name: str) -> None:
    odom_ate = variant_ate["odom_slam"][0]
    assert odom_ate > 1.0  # the variant's odometry drifts: there is something to correct
    rmse, core = variant_ate[name]
    assert rmse <= odom_ate
    # and well below it: without the motion sweep tiny ended at 4.9 m, hector at 0.62 m,
    # against odometry's 2.0 m (seed 1); with it both are within a few cm
    assert rmse <= 0.1 * odom_ate
    assert core.swept > 0  # the large-motion search ran


def test_no_sweep_at_40hz(tmp_path: Path) -> None:
    """At the default rate the window is narrower than one step: the cores behave as before."""
    out = generate(tmp_path, SyntheticOptions.from_dict({"length": 3.0}))
    seq = open_sequence(out.bag, reference=out.ground_truth_tum)
    for cls in (TinySlam, HectorSlam):
        core = cls(laser_pose=seq.laser_pose)
        _run(core, seq)
        assert core.swept == 0


def test_window_grows_with_motion() -> None:
    model = OdometryErrorModel()
    small = model.window(np.array([0.02, 0.0, 0.02]))
    large = model.window(np.array([1.0, 0.1, math.radians(40)]))
    assert small[0] < 0.01 and small[1] < math.radians(1)
    assert large[0] > 0.1 and large[1] > math.radians(10)
    jump = model.window(np.array([50.0, 0.0, 3.0]))  # a glitch of the log: bounded cost
    assert jump == (model.max_xy, model.max_yaw)
    assert list(sweep_offsets(0.005, 0.01)) == [0.0]
    offs = sweep_offsets(0.25, 0.1)
    assert len(offs) == 7 and 0.0 in offs and np.max(np.diff(offs)) <= 0.1 + 1e-12
