"""The protocol between slam_bench's processes, in one ROS-free place.

The orchestrator (no rclpy) starts the player, the SLAM, the recorder and the evaluator (rclpy)
and reads what they leave behind; both sides import their names from here, so a rename breaks
at import time on both sides instead of only in an end-to-end run. What lives here:
- the player's exit codes and playback states (its stats file and its latched status topic);
- the pose types a SLAM may answer with, and the default topics and frames of the contract
  (docs/slam-contract.md);
- the topics of the harness's own channel (live metrics, status, ready handshakes);
- the files the nodes hand the supervisor inside a run's logs folder;
- the names of the metrics, as the config, the evaluator and metrics.json spell them (and the
  metrics.json section of a SLAM's final trajectory);
- the pose/map/frame command-line options that the player, recorder and evaluator share.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from enum import IntEnum
from pathlib import Path
from typing import Any, TypedDict, TypeVar, cast

__all__ = [
    "DEFAULT_FRAMES",
    "EVALUATOR_STATUS_TOPIC",
    "FINAL_TRAJECTORY_SECTION",
    "MAPS_WRITTEN_TOPIC",
    "MAP_METRICS",
    "MAP_METRIC_VALUES",
    "MESSAGE_POSE_TYPES",
    "METRIC_SECTIONS",
    "OCCUPIED_ALL_CELLS",
    "PLAYER_STATS",
    "PLAYER_STATUS_TOPIC",
    "POSE_TYPES",
    "RECORDER_PARTIAL_TRAJECTORY",
    "RECORDER_STATE",
    "SLAM_INPUT_TOPIC",
    "TF_POSE_TYPE",
    "TRAJECTORY_METRICS",
    "Frames",
    "EvaluatorStatus",
    "LatencySummary",
    "LiveEntry",
    "LiveRunEntry",
    "MonitorRecord",
    "PlayerExit",
    "PlayerState",
    "PlayerStats",
    "PlayerSummary",
    "RecorderExit",
    "RecorderState",
    "Resources",
    "ResourcesLatency",
    "SlamInput",
    "read_record",
    "Topics",
    "add_frame_args",
    "add_pose_args",
    "input_shortfall",
    "monitor_record",
    "ready_topic",
    "shortfall_text",
]


class PlayerExit(IntEnum):
    """Exit codes of the player process; the supervisor maps them to run outcomes."""

    OK = 0
    INPUT = 2  # bad input (the sequence could not be read): the one-line error is on stderr
    STALLED = 3  # no pose or map for the stall timeout
    STARTUP = 4  # the SLAM never subscribed to the scan topic (or never answered the first scan)
    RECORDER = 5  # the recorder in the harness process could not start or write its files
    SLAM_OUTPUT = 6  # the SLAM sent a malformed pose (stats `slam_fault` names topic and field)


class RecorderExit(IntEnum):
    """Exit codes of the recorder (its own process, or its part of the harness's)."""

    OK = 0
    EVALUATION = 1  # the files are written; the evaluation (metrics.json) failed
    FILES = 2  # it could not write its files: nothing to evaluate


class PlayerState:
    """The `state` field of the player's stats file and status topic."""

    STARTING = "starting"
    PLAYING = "playing"
    FINISHED = "finished"
    STALLED = "stalled"
    STARTUP_TIMEOUT = "startup_timeout"
    INTERRUPTED = "interrupted"
    FAILED = "failed"


# Pose outputs that are one message each, and "tf": map -> odom on /tf composed with the
# player's odom -> base_link.
MESSAGE_POSE_TYPES = ("PoseStamped", "PoseWithCovarianceStamped", "Odometry")
TF_POSE_TYPE = "tf"
POSE_TYPES = (*MESSAGE_POSE_TYPES, TF_POSE_TYPE)


class Topics:
    """Default topics of the SLAM contract (a config may remap or rename them)."""

    SCAN = "/scan"
    ODOM = "/odom"
    POSE = "/slam/pose"
    MAP = "/map"
    # optional: the SLAM's whole trajectory as it sees it once the sequence has ended (e.g. a
    # graph SLAM's final optimisation), nav_msgs/Path, reliable + transient local
    FINAL_TRAJECTORY = "/slam/final_trajectory"
    TF = "/tf"
    TF_STATIC = "/tf_static"
    CLOCK = "/clock"


class Frames:
    """Default frames: map -> odom from the SLAM (pose type tf), odom -> base from the player."""

    MAP = "map"
    ODOM = "odom"
    BASE = "base_link"


DEFAULT_FRAMES = (Frames.MAP, Frames.ODOM, Frames.BASE)

# The harness's own channel: live metrics and status under /slam_bench/ (docs/metrics.md §5).
PLAYER_STATUS_TOPIC = "/slam_bench/player/status"  # latched std_msgs/String, JSON stats
EVALUATOR_STATUS_TOPIC = "/slam_bench/status"
MAPS_WRITTEN_TOPIC = "/slam_bench/recorder/map_written"  # std_msgs/Int64 stamp ns, latched
# A built-in SLAM's counts of what it received (latched std_msgs/String, JSON {scans_received,
# odom_received, reliability}), published when the player announces the end and again for each
# message after it; the recorder keeps the last in its state file (slam_input) and the
# supervisor compares it with what the player sent.
SLAM_INPUT_TOPIC = "/slam_bench/slam/input"
INPUT_STREAMS = (("scans", "scans"), ("odometry messages", "odom"))  # (said as, key stem)


def input_shortfall(
    sent: Mapping[str, Any], received: Mapping[str, Any]
) -> list[tuple[str, int, int]]:
    """(what, received, sent) for each input stream of which the SLAM received fewer messages
    than the player sent: `sent` holds the player's {scans,odom}_published (its status or stats),
    `received` the SLAM's {scans,odom}_received (SLAM_INPUT_TOPIC). Missing counts compare as
    nothing missing."""
    out = []
    for said, key in INPUT_STREAMS:
        got, put = received.get(f"{key}_received"), sent.get(f"{key}_published")
        if isinstance(got, int) and isinstance(put, int) and got < put:
            out.append((said, got, put))
    return out


def shortfall_text(short: list[tuple[str, int, int]]) -> str:
    """input_shortfall's list in words ("917 of the 918 scans and 3 of the 5 odometry
    messages"), one wording for the SLAM's log and the run's reason."""
    return " and ".join(f"{got} of the {sent} {what}" for what, got, sent in short)


def ready_topic(node: str) -> str:
    """Latched topic on which a harness node says its pose subscription is matched to the
    SLAM's publisher; the player waits for it so the first poses are not lost."""
    return f"/slam_bench/{node}/ready"


# A run's limits by default (orchestration/run_spec.Limits; the player's own options, for a
# player started by hand, default to the same): stated once, here, where both layers read them.
DEFAULT_STARTUP_TIMEOUT_S = 30.0  # the SLAM must subscribe to /scan within this
DEFAULT_STALL_TIMEOUT_SIM_S = 30.0  # no map or pose for this much sim time = stalled
DEFAULT_WALL_TIMEOUT_S = 1800.0
DEFAULT_FINAL_MAP_GRACE_S = 10.0  # after the last scan, wait this long for the final map

# Files the harness nodes hand the supervisor inside a run's logs folder (written by the nodes,
# read by orchestration/run.py; their records: PlayerStats, RecorderState below).
PLAYER_STATS = "player.stats.json"
RECORDER_STATE = "recorder.state.json"
RECORDER_PARTIAL_TRAJECTORY = "recorder.trajectory.partial.tum"  # a recorder subscribing itself

# Metric names: the config's `metrics:` sections, the evaluator's parameters, metrics.json keys.
MAP_METRICS = ("occupied_proportion", "corners", "enclosed_areas")
# The occupied proportion over every cell, unknown as free (the paper's reading, docs/metrics.md
# §2.1): a metrics.json key beside occupied_proportion, with that section's parameters.
OCCUPIED_ALL_CELLS = "occupied_proportion_all_cells"
MAP_METRIC_VALUES = ("occupied_proportion", OCCUPIED_ALL_CELLS, "corners", "enclosed_areas")
TRAJECTORY_METRICS = ("ate", "rpe", "relations")
METRIC_SECTIONS = (*MAP_METRICS, *TRAJECTORY_METRICS)
# metrics.json key of the TRAJECTORY_METRICS computed on the SLAM's final trajectory
FINAL_TRAJECTORY_SECTION = "final_trajectory"


# --- records one process writes and another reads -------------------------------------------
# Each is written in one place and read in one place; a field renamed on one side fails mypy on
# the other. They travel as JSON (files in logs/, latched String topics). Every key is optional
# to a reader (total=False): a file may not be written yet, and older runs' files lack newer keys.


class LatencySummary(TypedDict):
    """Per-scan latency of the SLAM's answers, ms (None without answers)."""

    median: float | None
    p95: float | None
    mean: float | None
    max: float | None
    n: int


class PlayerSummary(TypedDict, total=False):
    """The player's status: its latched status topic, and the head of its stats file."""

    state: str  # PlayerState
    reason: str | None
    slam_fault: str | None  # the SLAM's first malformed pose (its topic and field)
    scans_published: int
    odom_published: int
    first_stamp: float | None
    last_stamp: float | None
    last_clock: float | None


class PlayerStats(PlayerSummary, total=False):
    """logs/player.stats.json: the progress every second while playing (summary, rate,
    sequence time, wall time, real-time factor), everything at the end."""

    rate: float
    sequence_time_s: float
    playback_wall_s: float
    real_time_factor: float | None
    scans_timed_out: int
    clock_messages: int
    poses_received: int
    poses_streamed: int  # handed to the recorder (or flushed to --poses-out) when it finished
    maps_received: int
    sequence_duration_s: float
    per_scan_latency_ms: LatencySummary


class SlamInput(TypedDict, total=False):
    """What a built-in SLAM says it received (SLAM_INPUT_TOPIC)."""

    scans_received: int
    odom_received: int
    reliability: str


class RecorderState(TypedDict, total=False):
    """logs/recorder.state.json: rewritten while the run goes, durable at the end."""

    done: bool
    maps: int
    last_map_stamp: float | None
    poses: int  # pose messages (or map->odom transforms) received: the player's poses_received
    trajectory_poses: int  # what trajectory.tum holds so far
    last_pose_stamp: float | None
    map_write_s: float
    final_trajectory_poses: int | None  # None: the SLAM published no final trajectory
    map_storage: dict[str, Any]  # results/map_budget.MapBudget.summary()
    slam_input: SlamInput | None
    slam_fault: str | None  # the SLAM's first malformed map, final trajectory or input counts


class ResourcesLatency(TypedDict):
    """resources.json's per-scan latency (the player's LatencySummary, fewer figures)."""

    median: float | None
    p95: float | None
    n: int


class Resources(TypedDict, total=False):
    """resources.json of a run (orchestration/run.py writes it; the report, the run index and
    the benchmarks read it, and results.json carries it). The keys up to harness_cpu_seconds
    are the ones docs/results-layout.md promises; the rest are additive."""

    wall_time_s: float
    cpu_seconds: float | None  # the SLAM's
    peak_rss_bytes: int | None  # the SLAM's
    cpu_percent: list[float]  # the SLAM's, sampled
    per_scan_latency_ms: ResourcesLatency
    scans_processed: int
    sequence_duration_s: float | None
    real_time_factor: float | None
    harness_cpu_seconds: float | None
    harness_cpu_by_process: dict[str, float | None]
    harness_peak_rss_by_process: dict[str, int | None]
    harness_cpu_during_playback_by_process: dict[str, float | None]
    harness_cpu_fraction_of_slam: float | None
    scans_published: int | None
    scans_timed_out: int | None
    playback_wall_s: float | None
    rate: float


class EvaluatorStatus(TypedDict, total=False):
    """The evaluator's live values, JSON on EVALUATOR_STATUS_TOPIC (latched), once a period."""

    ate_rmse: float | None
    occupied_proportion: float | None
    map_update_rate: float | None  # maps per sim-time second over the last updates
    scans_processed: int  # poses received
    maps_received: int
    sim_time: float | None  # of the latest pose
    wall_elapsed_s: float
    has_reference: bool
    run_dir: str


class LiveRunEntry(TypedDict):
    """A run in flight, in the live registry (orchestration/live_registry.py)."""

    domain: int  # its ROS_DOMAIN_ID
    run: str  # "sequence/algorithm/run-k"
    since: float  # time.time() when it started


class LiveEntry(TypedDict):
    """One orchestrator's file in the live registry: <registry>/<pid>.json."""

    pid: int
    create_time: float | None  # psutil's, so that a reused pid is not taken for it
    output: str  # its results folder
    started: float
    runs: list[LiveRunEntry]


class MonitorRecord(TypedDict, total=False):
    """One line of `slam-bench monitor --json`: a run's latest player status and live metrics
    (the service's live page reads these)."""

    run: str  # "sequence/algorithm/run-k" (the live registry's; absent with --domain-id)
    domain: int
    player_state: str  # PlayerState
    scans_sent: int
    last_stamp: float | None
    scans_processed: int
    maps: int
    ate_rmse: float | None
    occupied_proportion: float | None
    map_update_rate: float | None
    sim_time: float | None


def monitor_record(player: PlayerSummary | None, metrics: EvaluatorStatus | None) -> MonitorRecord:
    """A run's line of `slam-bench monitor --json`, from the player's latched status and the
    evaluator's live metrics as they arrived."""
    p: PlayerSummary = player or {}
    m: EvaluatorStatus = metrics or {}
    out: MonitorRecord = {}
    if player is not None:
        out["player_state"] = str(p.get("state", "?"))
        out["scans_sent"] = int(p.get("scans_published") or 0)
        out["last_stamp"] = p.get("last_stamp")
    if metrics is not None:
        out["scans_processed"] = int(m.get("scans_processed") or 0)
        out["maps"] = int(m.get("maps_received") or 0)
        out["ate_rmse"] = m.get("ate_rmse")
        out["occupied_proportion"] = m.get("occupied_proportion")
        out["map_update_rate"] = m.get("map_update_rate")
        out["sim_time"] = m.get("sim_time")
    return out


R = TypeVar("R", PlayerStats, RecorderState)


def read_record(path: Path, kind: type[R]) -> R | None:
    """A record file as its writer left it; None while it does not exist or is half-written
    (its writer replaces it atomically, but a reader may come before the first write)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return cast(R, doc) if isinstance(doc, dict) else None


def add_pose_args(p: argparse.ArgumentParser) -> None:
    """Where the SLAM's answers are: the pose topic and type, and the map topic."""
    p.add_argument("--pose-topic", default=Topics.POSE)
    p.add_argument("--pose-type", default=POSE_TYPES[0], help=" | ".join(POSE_TYPES))
    p.add_argument("--map-topic", default=Topics.MAP)


def add_frame_args(p: argparse.ArgumentParser) -> None:
    """The frames of pose type "tf" (map -> odom from the SLAM, odom -> base from the player);
    the player also publishes its odometry in the odom and base frames given here."""
    p.add_argument("--map-frame", default=Frames.MAP, help="pose type tf: the SLAM's map frame")
    p.add_argument("--odom-frame", default=Frames.ODOM, help="the odometry frame")
    p.add_argument("--base-frame", default=Frames.BASE, help="the robot's base frame")
