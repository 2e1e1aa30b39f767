"""Odometry perturbation: odometry is cumulative, so its increments are perturbed and re-integrated.

The noise is a random walk in travelled distance and turned angle (variance linear in them), so
the error after a path does not depend on the odometry's rate: `sigma_per_metre` is the position
std (m) after one metre, `sigma_per_radian` the heading std (rad) after one radian turned.
The player's TF odom->base comes from the same samples, so it stays consistent with /odom.
"""

from __future__ import annotations

import math

import numpy as np

from slam_bench.core.types import OdomSample


class OdometryPerturber:
    """Stateful across one run's odometry: keeps the last true and the last published pose."""

    def __init__(
        self,
        rng: np.random.Generator,
        sigma_per_metre: float = 0.0,
        sigma_per_radian: float = 0.0,
        scale: float = 0.0,
        yaw_drift_deg_per_min: float = 0.0,
    ) -> None:
        self.rng = rng
        self.k_t = sigma_per_metre
        self.k_r = sigma_per_radian
        self.scale = 1.0 + scale
        self.drift = math.radians(yaw_drift_deg_per_min) / 60.0
        self._true: OdomSample | None = None
        self._out: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __call__(self, o: OdomSample) -> OdomSample:
        prev, self._true = self._true, o
        if prev is None:  # the first sample is the origin both odometries share
            self._out = (o.x, o.y, o.yaw)
            return o
        c, s = math.cos(prev.yaw), math.sin(prev.yaw)
        gx, gy = o.x - prev.x, o.y - prev.y
        lx, ly = c * gx + s * gy, -s * gx + c * gy  # increment in the previous base frame
        dyaw = math.atan2(math.sin(o.yaw - prev.yaw), math.cos(o.yaw - prev.yaw))
        d = math.hypot(lx, ly)
        n = self.rng.standard_normal(3)
        st = self.k_t * math.sqrt(d / 2.0)  # per axis, so the 2D position variance is k_t^2 d
        lx = self.scale * lx + st * n[0]
        ly = self.scale * ly + st * n[1]
        dt = max(0.0, o.stamp - prev.stamp)
        dyaw = dyaw + self.k_r * math.sqrt(abs(dyaw)) * n[2] + self.drift * dt
        x, y, yaw = self._out
        c, s = math.cos(yaw), math.sin(yaw)
        self._out = (x + c * lx - s * ly, y + s * lx + c * ly, yaw + dyaw)
        yaw_out = math.atan2(math.sin(self._out[2]), math.cos(self._out[2]))
        return OdomSample(o.stamp, self._out[0], self._out[1], yaw_out)
