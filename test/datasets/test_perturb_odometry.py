"""The odometry perturbation measured on the odometry it produces: scale, noise per metre, drift."""

from __future__ import annotations

import math

import numpy as np
import pytest
from perturb_stream import odom_at

from slam_bench.core.types import OdomSample
from slam_bench.datasets.perturb.odometry import OdometryPerturber


def _straight(n: int, step: float = 0.01, dt: float = 0.025) -> list[OdomSample]:
    return [OdomSample(i * dt, i * step, 0.0, 0.0) for i in range(n)]


def _run(samples: list[OdomSample], seed: int = 5, **kw: float) -> list[OdomSample]:
    p = OdometryPerturber(np.random.default_rng(seed), **kw)
    return [p(o) for o in samples]


def _length(samples: list[OdomSample]) -> float:
    xy = np.array([(o.x, o.y) for o in samples])
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


def test_scale_error_scales_the_path() -> None:
    clean = [odom_at(0.025 * i) for i in range(2000)]
    out = _run(clean, scale=0.05)
    assert _length(out) / _length(clean) == pytest.approx(1.05, rel=1e-9)
    assert out[0] == clean[0]
    assert [o.yaw for o in out] == pytest.approx([o.yaw for o in clean], abs=1e-9)


def test_noise_per_metre_position_std_after_the_path() -> None:
    """Over many runs of a 4 m straight path the end position's std is sigma * sqrt(4 m)."""
    clean = _straight(401)  # 4 m in 1 cm steps
    ends = np.array(
        [[(o := _run(clean, seed=s, sigma_per_metre=0.05)[-1]).x - 4.0, o.y] for s in range(800)]
    )
    radial = math.sqrt(float((ends**2).sum(1).mean()))
    assert radial == pytest.approx(0.05 * 2.0, rel=0.05)


def test_noise_per_radian_heading_std_after_turning() -> None:
    turn = [OdomSample(0.025 * i, 0.0, 0.0, 0.01 * i) for i in range(401)]  # 4 rad on the spot
    ends = np.array(
        [
            _run(turn, seed=s, sigma_per_radian=0.02)[-1].yaw
            - math.atan2(math.sin(4.0), math.cos(4.0))
            for s in range(800)
        ]
    )
    ends = np.arctan2(np.sin(ends), np.cos(ends))
    assert math.sqrt(float((ends**2).mean())) == pytest.approx(0.02 * 2.0, rel=0.05)


def test_yaw_drift_per_minute() -> None:
    still = [OdomSample(0.5 * i, 1.0, 2.0, 0.0) for i in range(121)]  # one minute, not moving
    out = _run(still, yaw_drift_deg_per_min=3.0)
    assert math.degrees(out[-1].yaw) == pytest.approx(3.0, abs=1e-9)
    assert (out[-1].x, out[-1].y) == pytest.approx((1.0, 2.0), abs=1e-12)


def test_level_zero_reintegration_reproduces_the_input() -> None:
    clean = [odom_at(0.025 * i) for i in range(1000)]
    out = _run(clean)
    got, want = (
        np.array([(o.x, o.y, o.yaw) for o in out]),
        np.array([(o.x, o.y, o.yaw) for o in clean]),
    )
    assert np.abs(got - want).max() < 1e-9
