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
from enum import IntEnum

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
    "PLAYER_POSE_STREAM",
    "RECORDER_STATE",
    "SLAM_INPUT_TOPIC",
    "TF_POSE_TYPE",
    "TRAJECTORY_METRICS",
    "Frames",
    "PlayerExit",
    "PlayerState",
    "Topics",
    "add_frame_args",
    "add_pose_args",
    "input_shortfall",
    "ready_topic",
    "shortfall_text",
]


class PlayerExit(IntEnum):
    """Exit codes of the player process; the supervisor maps them to run outcomes."""

    OK = 0
    INPUT = 2  # bad input (the sequence could not be read): the one-line error is on stderr
    STALLED = 3  # no pose or map for the stall timeout
    STARTUP = 4  # the SLAM never subscribed to the scan topic (or never answered the first scan)
    RECORDER = 5  # the recorder in the player's process (lockstep) could not write its files
    SLAM_OUTPUT = 6  # the SLAM sent a malformed pose (stats `slam_fault` names topic and field)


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


def input_shortfall(sent: dict, received: dict) -> list[tuple[str, int, int]]:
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


# Files the harness nodes hand the supervisor inside a run's logs folder (written by the nodes,
# read by orchestration/run.py).
# A run's limits by default (orchestration/run_spec.Limits; the player's own options, for a
# player started by hand, default to the same): stated once, here, where both layers read them.
DEFAULT_STARTUP_TIMEOUT_S = 30.0  # the SLAM must subscribe to /scan within this
DEFAULT_STALL_TIMEOUT_SIM_S = 30.0  # no map or pose for this much sim time = stalled
DEFAULT_WALL_TIMEOUT_S = 1800.0
DEFAULT_FINAL_MAP_GRACE_S = 10.0  # after the last scan, wait this long for the final map

PLAYER_STATS = "player.stats.json"
RECORDER_STATE = "recorder.state.json"
RECORDER_PARTIAL_TRAJECTORY = "recorder.trajectory.partial.tum"  # a recorder subscribing itself
PLAYER_POSE_STREAM = "player.poses.partial.tum"  # a benchmark run's: the recorder reads it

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
