"""What one benchmark run is, as plain picklable data, so any executor (local processes,
Dask workers) can carry it: `execute_run(spec) -> RunResult` in orchestration/run.py is the
single function every executor calls.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from slam_bench import protocol
from slam_bench.protocol import POSE_TYPES, Topics
from slam_bench.results.map_budget import DEFAULT_BUDGET_BYTES


@dataclass(frozen=True)
class AlgorithmSpec:
    """One SLAM under test, as the config names it and as a run starts it (one type for both:
    the config parser builds it, every run carries it)."""

    name: str
    command: list[str]  # argv of the SLAM under test (resolved: builtins become python -m ...)
    parameters: dict[str, Any] = field(default_factory=dict)  # written to a ROS params file
    remappings: dict[str, str] = field(default_factory=dict)
    pose_topic: str = Topics.POSE
    pose_type: str = POSE_TYPES[0]  # one of protocol.POSE_TYPES
    map_topic: str = Topics.MAP
    # where the SLAM may publish its final trajectory (nav_msgs/Path; optional)
    final_trajectory_topic: str = Topics.FINAL_TRAJECTORY
    env: dict[str, str] = field(default_factory=dict)
    builtin: str | None = None  # the built-in's name, where the config said `builtin:`
    iterations: int | None = None  # runs per sequence; None: the benchmark's `iterations`
    # a variant of a sweep: {family: the entry's name, values: {parameter: value}, kinds:
    # {parameter: list|linear|log}} (the report plots the family); None: not swept
    sweep: dict[str, Any] | None = None


@dataclass(frozen=True)
class SequenceSpec:
    name: str
    path: str  # a file the readers accept (prepared: a synthetic sequence is generated first)
    reader_options: dict[str, Any] = field(default_factory=dict)  # topics, frames, preset
    reference: str | None = None  # TUM file
    relations: str | None = None  # Kümmerle relations file
    floorplan: str | None = None  # map YAML of the ground-truth floor plan
    input_sha256: dict[str, str] = field(default_factory=dict)  # path -> sha256
    # base -> laser [x, y, yaw] as read when the sequence was prepared; None = read it per run
    laser_pose: tuple[float, float, float] | None = None
    # the player's perturbations (docs/perturbations.md), canonical; empty: the stream untouched
    perturb: dict[str, dict[str, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class Limits:
    """A run's limits; the defaults and what each means: protocol.DEFAULT_*."""

    startup_timeout_s: float = protocol.DEFAULT_STARTUP_TIMEOUT_S
    stall_timeout_sim_s: float = protocol.DEFAULT_STALL_TIMEOUT_SIM_S
    wall_timeout_s: float = protocol.DEFAULT_WALL_TIMEOUT_S
    final_map_grace_s: float = protocol.DEFAULT_FINAL_MAP_GRACE_S
    max_log_mb: float = 20.0  # of each process's stdout and of its stderr, logs keep this much
    max_map_mb: float = 200.0  # a /map message larger than this (its cells) fails the run


@dataclass(frozen=True)
class RunSpec:
    sequence: SequenceSpec
    algorithm: AlgorithmSpec
    iteration: int  # 1-based
    output_dir: str  # the run's own folder (layout.run_dir)
    domain_id: int  # ROS_DOMAIN_ID, unique among concurrent runs
    rate: float = 0.0  # playback rate factor; 0 = as fast as the SLAM keeps up
    start_offset_s: float = 0.0
    duration_s: float | None = None
    seed: int = 0
    limits: Limits = field(default_factory=Limits)
    metric_parameters: dict[str, Any] = field(default_factory=dict)
    config_hash: str = ""
    network: str = "loopback"  # child_env.NETWORK_MODES: what discovery the processes may use
    map_budget_bytes: int = DEFAULT_BUDGET_BYTES  # the recorder's maps/ budget (0: no limit)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class RunResult:
    sequence: str
    algorithm: str
    iteration: int
    status: str  # layout.STATUS_OK | STATUS_FAILED | STATUS_TIMEOUT
    reason: str | None
    dir: str
    metrics: dict[str, Any] = field(default_factory=dict)
    resources: protocol.Resources = field(default_factory=lambda: protocol.Resources())
    wall_time_s: float = 0.0
    exit_codes: dict[str, int | None] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
