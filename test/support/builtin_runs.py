"""What the end-to-end tests of the built-in SLAM nodes share: a short synthetic benchmark
prepared once, and the ATE of raw odometry that a SLAM run is compared with."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from slam_bench.core.types import Trajectory
from slam_bench.datasets.open import open_sequence
from slam_bench.metrics.trajectory import ate
from slam_bench.orchestration.config import BenchmarkConfig, parse_config
from slam_bench.orchestration.prepare import PreparedSequence, prepare_sequence

SYNTH = {"seed": 2, "length": 25}  # ~35 s at 40 Hz with one room, enough for drift to show
LIMITS: dict[str, float] = {
    "startup_timeout_s": 60,
    "stall_timeout_sim_s": 20,
    "wall_timeout_s": 240,
    "final_map_grace_s": 10,
}  # generous: 2 shared cores under load


def prepare_benchmark(
    out: Path,
    algorithms: list[str],
    *,
    synthetic: dict[str, Any] = SYNTH,
    iterations: int = 1,
    limits: dict[str, float] = LIMITS,
    name: str = "synth",
) -> tuple[BenchmarkConfig, dict[str, PreparedSequence], Path]:
    """(config, prepared sequences, output folder) of one synthetic sequence, jobs 1."""
    cfg = parse_config(
        {
            "iterations": iterations,
            "jobs": 1,
            "limits": limits,
            "sequences": [{"name": name, "synthetic": dict(synthetic)}],
            "algorithms": algorithms,
        },
        out,
    )
    prep = {s.name: prepare_sequence(s, out) for s in cfg.sequences}
    assert prep[name].error is None, prep[name].error
    return cfg, prep, out


def odometry_ate(seq_spec: Any) -> float:
    """ATE of raw odometry at its own stamps (laser_pose does not matter: base poses)."""
    seq = open_sequence(seq_spec.path, reference=seq_spec.reference)
    assert seq.reference is not None
    odom = list(seq.odometry())
    t = np.array([o.stamp for o in odom])
    xy = np.array([[o.x, o.y] for o in odom])
    yaw = np.unwrap(np.array([o.yaw for o in odom]))
    return ate(Trajectory(t, xy, yaw), seq.reference, alignment="se2").rmse
