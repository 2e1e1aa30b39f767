"""A `command:` SLAM that misbehaves in what it sends (test/fixtures/faulty_slam.py), run
through the orchestrator with real processes: endless output is capped in its log file, and
every malformed message (map, pose, final trajectory, input counts) fails its own run with a
reason that names the SLAM, the topic and the field, not a traceback blaming the harness."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import pytest
from orchestrate_helpers import FAULTY, pin_domains, write_config

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN_BASE = 6  # this file's ROS_DOMAIN_IDs: 6..7
LIMITS = {
    "startup_timeout_s": 60,
    "stall_timeout_sim_s": 12,
    "wall_timeout_s": 180,
    "final_map_grace_s": 2,
    "max_log_mb": 0.05,  # 50 kB of each stream: 25 kB head, 25 kB tail
    "max_map_mb": 0.005,  # 5,000 cells: the fixture's 40 x 40 maps pass, 100 x 100 do not
}
SYNTH = {"name": "synth", "synthetic": {"length": 4, "seed": 5}}
PRINT_BYTES = 2000
EXPECTED = {
    "badmap": "the SLAM's /map: data has 1599 cells, info.width x info.height = 40 x 40 = 1600",
    "zerores": "the SLAM's /map: info.resolution is 0.0 (metres per cell: must be > 0)",
    "nanpose": "the SLAM's /slam/pose: pose.position.x is nan",
    "badquat": "the SLAM's /slam/pose: pose.orientation (0, 0, 0, 0) is not a unit quaternion",
    "badframe": "the SLAM's /slam/pose: pose frame_id is 'odom', not the map frame",
    "badfinal": "the SLAM's /slam/final_trajectory: poses[0].pose.position.y is inf",
    "badcounts": "the SLAM's /slam_bench/slam/input: scans_received is 'many', not a count",
    "bigmap": "the SLAM's /map: the map is 100 x 100 = 10000 cells (10000 in data), beyond"
    " limits.max_map_mb (0.005 MB: a cell is a byte)",
}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def faulty(mode: str, *extra: str) -> dict:
    return {"name": mode, "command": [sys.executable, str(FAULTY), mode, *extra]}


def test_slam_output_is_capped_and_malformed_messages_fail_their_run(tmp_path: Path) -> None:
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [
            faulty("chatty", "--print-bytes", str(PRINT_BYTES)),
            *(faulty(mode, "--after", "5") for mode in EXPECTED),
        ],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    code = orchestrate(load_config(write_config(tmp_path, doc)), out, out=text, report=False)
    log = text.getvalue()
    assert code == 0, log
    runs = {r["algorithm"]: r for r in json.loads((out / layout.RESULTS_JSON).read_text())["runs"]}

    chatty = runs["chatty"]
    assert chatty["status"] == "ok", chatty["reason"]
    run_dir = out / "synth" / "chatty" / "run-1"
    run_json = json.loads((run_dir / layout.RUN_JSON).read_text())
    scans = run_json["player"]["scans_published"]
    captured = run_json["processes"]["slam"]["output"]["stdout"]
    assert captured["bytes"] == scans * PRINT_BYTES > 10 * 50_000
    kept = (run_dir / "logs" / "slam.stdout.log").read_bytes()
    head, mark, tail = kept.partition(b"\n[slam_bench: ")
    assert len(head) == 25_000 and head.startswith(b"scan 000001 xxx")
    mark_line, _, tail = tail.partition(b"]\n")
    dropped = captured["dropped_bytes"]
    assert mark_line == f"{dropped} bytes of output dropped here (limits.max_log_mb)".encode()
    last = f"scan {scans:06d} ".encode()
    assert len(tail) == 25_000 and tail.endswith(
        last + b"x" * (PRINT_BYTES - len(last) - 1) + b"\n"
    )
    assert dropped == captured["bytes"] - 50_000
    assert run_json["processes"]["slam"]["output"]["stderr"]["dropped_bytes"] == 0

    for mode, reason in EXPECTED.items():
        run = runs[mode]
        assert (run["status"], run["reason"]) == ("failed", reason), (mode, log)
        err = (out / "synth" / mode / "run-1" / "logs" / "harness.stderr.log").read_text()
        assert "Traceback" not in err, (mode, err)


def test_at_a_rate_the_recorder_and_player_say_it_too(tmp_path: Path) -> None:
    """rate > 0: the recorder's thread in the harness process (its state file carries the map's
    fault) and the player's paced loop (it ends at the malformed pose) say it as in lockstep."""
    doc = {
        "iterations": 1,
        "jobs": 2,
        "rate": 2,
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [faulty(mode, "--after", "5") for mode in ("badmap", "nanpose")],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    code = orchestrate(load_config(write_config(tmp_path, doc)), out, out=text, report=False)
    assert code == 0, text.getvalue()
    runs = json.loads((out / layout.RESULTS_JSON).read_text())["runs"]
    assert {r["algorithm"]: r["reason"] for r in runs} == {
        m: EXPECTED[m] for m in ("badmap", "nanpose")
    }
    # the harness process (player and recorder): the player's SLAM_OUTPUT code for a bad pose;
    # for a bad map the recorder stopped taking maps and wrote what it had
    harness = {r["algorithm"]: r["exit_codes"]["harness"] for r in runs}
    assert harness["nanpose"] == 6 and harness["badmap"] in (0, None), harness


def test_pose_source_refuses_a_malformed_map_to_odom_and_takes_the_rest() -> None:
    """pose type "tf": the SLAM's map -> odom is checked as a pose is (here a zero rotation);
    the player's own odom -> base is not the SLAM's to get wrong. After the first fault every
    later map -> odom is ignored (the run has failed)."""
    import rclpy
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    from tf2_msgs.msg import TFMessage

    from slam_bench.nodes.pose_sources import PoseSource

    def tf(parent: str, child: str, qw: float) -> bytes:
        t = TransformStamped()
        t.header.stamp.sec, t.header.frame_id, t.child_frame_id = 5, parent, child
        t.transform.translation.x, t.transform.rotation.w = 1.0, qw
        return serialize_message(TFMessage(transforms=[t]))

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_BASE)  # nothing is published here
    try:
        node = rclpy.create_node("pose_source_check", context=ctx)
        faults: list[str] = []
        answers: list[int] = []
        source = PoseSource(
            node,
            "tf",
            "/unused",
            on_answer=answers.append,
            on_invalid=lambda exc: faults.append(str(exc)),
        )
        source._on_tf(tf("odom", "base_link", 1.0))
        source._on_tf(tf("map", "odom", 1.0))
        assert (answers, faults) == ([5 * 10**9], [])
        source._on_tf(tf("/map", "odom", 0.0))
        source._on_tf(tf("map", "odom", 0.0))
        assert faults == [
            "the SLAM's /tf (map -> odom): transforms[0].transform.rotation (0, 0, 0, 0)"
            " is not a unit quaternion"
        ]
        assert answers == [5 * 10**9] and source.received == 1
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
