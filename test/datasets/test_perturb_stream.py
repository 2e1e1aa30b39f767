"""The perturbed stream: timing perturbations measured, determinism per seed, level 0 untouched."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from perturb_stream import events

from slam_bench.core.types import LaserScan, OdomSample, Pose2D
from slam_bench.datasets.perturb import spec, stream

EVENTS = events(500)
ALL = {
    "range_noise": {"sigma": 0.02, "relative": 0.005},
    "beam_dropout": {"fraction": 0.1},
    "sector_dropout": {"sectors": 2, "width_deg": 10},
    "fov_crop": {"fov_deg": 180},
    "max_range": {"range_m": 8},
    "spurious_returns": {"fraction": 0.05},
    "mount_error": {"dx": 0.05, "dy": 0.0, "dyaw_deg": 1},
    "odometry": {
        "sigma_per_metre": 0.02,
        "sigma_per_radian": 0.01,
        "scale": 0.02,
        "yaw_drift_deg_per_min": 1,
    },
    "scan_drop": {"fraction": 0.2},
    "scan_jitter": {"sigma_s": 0.005},
    "scan_latency": {"seconds": 0.03},
}


def _play(raw: dict, seed: int = 1, iteration: int = 0) -> list[LaserScan | OdomSample]:
    return list(stream.perturb_events(EVENTS, spec.parse(raw), seed, iteration))


def _scans(evs: list) -> list[LaserScan]:
    return [e for e in evs if isinstance(e, LaserScan)]


def test_level_zero_is_the_same_stream() -> None:
    for raw in (
        None,
        {},
        {"range_noise": {"sigma": 0}},
        {"fov_crop": {"fov_deg": 360}, "odometry": {}},
    ):
        assert stream.perturb_events(EVENTS, spec.parse(raw), 1, 0) is EVENTS
    before = pickle.dumps(EVENTS)
    assert pickle.dumps(_play({})) == before
    assert stream.laser_pose(spec.parse({}), Pose2D(0.1, 0, 0)) == Pose2D(0.1, 0, 0)


def test_deterministic_per_seed_and_different_across_seeds_and_iterations() -> None:
    a, b = pickle.dumps(_play(ALL, 1, 0)), pickle.dumps(_play(ALL, 1, 0))
    assert a == b
    assert a != pickle.dumps(_play(ALL, 2, 0))
    assert a != pickle.dumps(_play(ALL, 1, 1))


def test_one_perturbation_does_not_change_anothers_draws() -> None:
    alone = _scans(_play({"range_noise": {"sigma": 0.02}}))
    with_odom = _scans(
        _play({"range_noise": {"sigma": 0.02}, "odometry": {"sigma_per_metre": 0.1}})
    )
    assert all(np.array_equal(x.ranges, y.ranges) for x, y in zip(alone, with_odom))


def test_dropped_scan_fraction_and_odometry_kept() -> None:
    out = _play({"scan_drop": {"fraction": 0.3}})
    n_in, n_out = len(_scans(EVENTS)), len(_scans(out))
    assert abs(1 - n_out / n_in - 0.3) < 0.05
    assert [e for e in out if isinstance(e, OdomSample)] == [
        e for e in EVENTS if isinstance(e, OdomSample)
    ]


def test_latency_and_jitter_of_scan_stamps() -> None:
    clean = np.array([s.stamp for s in _scans(EVENTS)])
    late = np.array([s.stamp for s in _scans(_play({"scan_latency": {"seconds": 0.04}}))])
    assert late - clean == pytest.approx(np.full(len(clean), 0.04), abs=1e-12)
    jit = np.array([s.stamp for s in _scans(_play({"scan_jitter": {"sigma_s": 0.01}}))]) - clean
    assert abs(jit.std() / 0.01 - 1) < 0.1  # 500 scans: the std's own sampling error is ~3 %
    odo = [e.stamp for e in _play({"scan_latency": {"seconds": 0.04}}) if isinstance(e, OdomSample)]
    assert odo == [e.stamp for e in EVENTS if isinstance(e, OdomSample)]


def test_range_noise_over_the_stream() -> None:
    out = _scans(_play({"range_noise": {"sigma": 0.03}}))
    d = np.concatenate(
        [
            o.ranges[s.valid_mask()].astype(np.float64) - s.ranges[s.valid_mask()]
            for s, o in zip(_scans(EVENTS), out)
        ]
    )
    assert abs(d.std() / 0.03 - 1) < 0.05


def test_mount_error_changes_the_published_laser_pose_only() -> None:
    sp = spec.parse({"mount_error": {"dx": 0.1, "dy": 0.0, "dyaw_deg": 0}})
    assert stream.laser_pose(sp, Pose2D(0.0, 0.0, 0.0)) == Pose2D(0.1, 0.0, 0.0)
    assert pickle.dumps(list(stream.perturb_events(EVENTS, sp, 1, 0))) == pickle.dumps(EVENTS)


def test_every_perturbation_together_runs() -> None:
    out = _play(ALL)
    assert len(_scans(out)) < len(_scans(EVENTS))
    assert all(len(s.ranges) < 360 for s in _scans(out))
