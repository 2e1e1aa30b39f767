"""Each laser perturbation's effect measured on the scans it produces (docs/perturbations.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from perturb_stream import N_BEAMS, scan_at

from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.datasets.perturb import laser

SCANS = [scan_at(0.1 * i, i) for i in range(200)]


def _rng(seed: int = 3) -> np.random.Generator:
    return np.random.default_rng(seed)


def _diffs(out: list[LaserScan]) -> np.ndarray:
    return np.concatenate(
        [
            o.ranges[s.valid_mask()].astype(np.float64) - s.ranges[s.valid_mask()]
            for s, o in zip(SCANS, out)
        ]
    )


def test_absolute_range_noise_std_within_5_percent() -> None:
    rng = _rng()
    d = _diffs([laser.range_noise(s, rng, 0.03, 0.0) for s in SCANS])
    assert abs(d.std() / 0.03 - 1) < 0.05
    assert abs(d.mean()) < 0.002


def test_relative_range_noise_scales_with_range() -> None:
    rng = _rng()
    out = [laser.range_noise(s, rng, 0.0, 0.01) for s in SCANS]
    z = np.concatenate(
        [
            (o.ranges[s.valid_mask()].astype(np.float64) / s.ranges[s.valid_mask()] - 1)
            for s, o in zip(SCANS, out)
        ]
    )
    assert abs(z.std() / 0.01 - 1) < 0.05


def test_noise_leaves_no_return_alone() -> None:
    s = SCANS[0]
    o = laser.range_noise(s, _rng(), 0.5, 0.0)
    assert np.array_equal(o.ranges[~s.valid_mask()], s.ranges[~s.valid_mask()])
    assert np.all(o.ranges[s.valid_mask()] >= s.range_min)


def test_beam_dropout_fraction() -> None:
    rng = _rng()
    out = [laser.beam_dropout(s, rng, 0.2) for s in SCANS]
    lost = np.mean(
        [
            np.mean(s.valid_mask() & ~o.valid_mask()) / np.mean(s.valid_mask())
            for s, o in zip(SCANS, out)
        ]
    )
    assert abs(lost - 0.2) < 0.01


def test_sector_dropout_is_contiguous_and_of_the_width() -> None:
    s = LaserScan(0.0, np.full(N_BEAMS, 4.0, np.float32), -math.pi, math.radians(1.0), 0.1, 30.0)
    o = laser.sector_dropout(s, _rng(), 1, 30.0)
    gone = np.flatnonzero(~o.valid_mask())
    assert len(gone) == 30
    assert np.all(np.diff(gone) == 1)


def test_fov_crop_keeps_the_middle_beams() -> None:
    s = SCANS[0]
    o = laser.fov_crop(s, 90.0)
    assert abs((o.angle_max - o.angle_min) - math.radians(90.0)) <= s.angle_increment
    assert (
        abs((o.angle_min + o.angle_max) / 2 - (s.angle_min + s.angle_max) / 2) <= s.angle_increment
    )
    first = round((o.angle_min - s.angle_min) / s.angle_increment)
    assert np.array_equal(o.ranges, s.ranges[first : first + len(o.ranges)], equal_nan=True)


def test_max_range_clip() -> None:
    s = SCANS[0]
    o = laser.max_range_clip(s, 6.0)
    assert o.range_max == 6.0
    valid = o.valid_mask()
    assert np.all(o.ranges[valid] < 6.0)
    near = s.valid_mask() & (s.ranges < 6.0)
    assert np.array_equal(valid, near)
    assert laser.max_range_clip(s, 50.0) is s


def test_spurious_returns_are_nearer_and_of_the_fraction() -> None:
    rng = _rng()
    out = [laser.spurious_returns(s, rng, 0.1) for s in SCANS]
    changed = np.concatenate([o.ranges != s.ranges for s, o in zip(SCANS, out)])
    assert abs(changed.mean() - 0.1) < 0.01
    for s, o in zip(SCANS, out):
        c = o.ranges != s.ranges
        assert np.all(o.ranges[c] >= s.range_min)
        assert np.all(o.ranges[c] < np.where(s.valid_mask(), s.ranges, s.range_max)[c])


def _points_in_base(scan: LaserScan, mount: Pose2D) -> np.ndarray:
    a = scan.angles() + mount.yaw
    ok = scan.valid_mask()
    r = scan.ranges[ok].astype(np.float64)
    return np.c_[mount.x + r * np.cos(a[ok]), mount.y + r * np.sin(a[ok])]


def test_mount_error_seen_in_the_scan_points() -> None:
    """Points placed with the told mount differ from the true ones by the requested dx, dy, dyaw."""
    true = Pose2D(0.2, -0.05, 0.1)
    told = laser.told_laser_pose(true, 0.05, -0.03, 2.0)
    p_true, p_told = _points_in_base(SCANS[0], true), _points_in_base(SCANS[0], told)
    # recover the error as the rigid transform between the two point sets, in the true laser frame
    ct, st = math.cos(true.yaw), math.sin(true.yaw)
    to_laser = np.array([[ct, st], [-st, ct]])
    q_true = (p_true - [true.x, true.y]) @ to_laser.T
    q_told = (p_told - [true.x, true.y]) @ to_laser.T
    mt, mo = q_true.mean(0), q_told.mean(0)
    u, _, vt = np.linalg.svd((q_true - mt).T @ (q_told - mo))
    rot = (u @ vt).T
    dyaw = math.atan2(rot[1, 0], rot[0, 0])
    t = mo - rot @ mt
    assert dyaw == pytest.approx(math.radians(2.0), abs=1e-9)
    assert t == pytest.approx([0.05, -0.03], abs=1e-9)
