"""Wheel odometry that drifts like a real base: scale error, heading bias, random slip.

Each step's true motion (in the robot's frame) is measured with a relative scale error and
Gaussian noise whose *variance* grows with the distance (and angle) moved, so the drift per
metre does not depend on the odometry rate; the heading also gains a constant bias per second
of motion (a miscalibrated wheel base / gyro). The odometry frame starts at the true pose.
"""

from __future__ import annotations

import numpy as np

from slam_bench.core.geometry import relative, wrap_angle


def simulate(
    truth: np.ndarray,
    dt: float,
    scale_error: float,
    yaw_bias: float,
    trans_noise: float,
    rot_noise: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Odometry poses (m, 3) and body velocities (m, 2: v, omega) for true poses (m, 3).

    yaw_bias in rad/s (applied only while moving); trans_noise in m/sqrt(m);
    rot_noise in rad/sqrt(rad).
    """
    truth = np.asarray(truth, dtype=np.float64)
    step = relative(truth[:-1], truth[1:])
    dist = np.hypot(step[:, 0], step[:, 1])
    turn = np.abs(step[:, 2])
    moving = (dist > 1e-9) | (turn > 1e-9)
    noise = rng.standard_normal((len(step), 3))
    dx = step[:, 0] * (1.0 + scale_error) + trans_noise * np.sqrt(dist) * noise[:, 0]
    dy = step[:, 1] * (1.0 + scale_error) + 0.5 * trans_noise * np.sqrt(dist) * noise[:, 1]
    dyaw = step[:, 2] + yaw_bias * dt * moving + rot_noise * np.sqrt(turn) * noise[:, 2]

    yaw = truth[0, 2] + np.concatenate([[0.0], np.cumsum(dyaw)])
    c, s = np.cos(yaw[:-1]), np.sin(yaw[:-1])
    x = truth[0, 0] + np.concatenate([[0.0], np.cumsum(c * dx - s * dy)])
    y = truth[0, 1] + np.concatenate([[0.0], np.cumsum(s * dx + c * dy)])
    poses = np.stack([x, y, wrap_angle(yaw)], axis=-1)
    vel = np.zeros((len(truth), 2))
    vel[1:, 0] = dx / dt
    vel[1:, 1] = dyaw / dt
    return poses, vel
