"""Planar rigid alignment of an estimate onto a reference (SE(2), no scale).

A SLAM map frame is arbitrary, so ATE is usually taken after the rigid motion that best
overlays the estimate on the reference. In 2D the least-squares rotation has a closed form
(the 2D case of Horn / Umeyama without scale): with both point sets centred,
theta = atan2(sum(a × b), sum(a · b)), then t = mean_ref - R(theta) mean_est.
"""

from __future__ import annotations

import numpy as np

from slam_bench.core.geometry import compose

ALIGNMENTS = ("se2", "none")


def fit_se2(source_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
    """Transform (x, y, yaw) minimising sum |T ⊕ source_i - target_i|² over positions."""
    src = np.asarray(source_xy, dtype=np.float64).reshape(-1, 2)
    dst = np.asarray(target_xy, dtype=np.float64).reshape(-1, 2)
    if len(src) != len(dst) or len(src) == 0:
        raise ValueError("fit_se2: need two non-empty point sets of equal length")
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_s, dst - mu_d
    dot = float(np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    cross = float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]))
    theta = float(np.arctan2(cross, dot))  # (0, 0) for coincident points: no rotation
    c, s = np.cos(theta), np.sin(theta)
    t = mu_d - np.array([c * mu_s[0] - s * mu_s[1], s * mu_s[0] + c * mu_s[1]])
    return np.array([t[0], t[1], theta])


def align(
    estimate: np.ndarray, reference: np.ndarray, method: str = "se2"
) -> tuple[np.ndarray, np.ndarray]:
    """(aligned estimate poses (n, 3), transform (x, y, yaw)) for `method` in ALIGNMENTS."""
    est = np.asarray(estimate, dtype=np.float64).reshape(-1, 3)
    if method == "none":
        return est.copy(), np.zeros(3)
    if method == "se2":
        transform = fit_se2(est[:, :2], np.asarray(reference, dtype=np.float64)[:, :2])
        return compose(transform, est), transform
    raise ValueError(f"unknown alignment {method!r}: expected one of {', '.join(ALIGNMENTS)}")
