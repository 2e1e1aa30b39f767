"""The supervisor's check that a built-in SLAM received every scan and odometry message the
player sent (run.input_shortfall): a shortfall fails the run with a line that says what was
lost; no counts (an external SLAM) or full counts pass."""

from __future__ import annotations

import json
from pathlib import Path
from typing import cast

from slam_bench.orchestration.builtins import builtin_command
from slam_bench.orchestration.run import _Supervisor, input_shortfall
from slam_bench.orchestration.run_spec import AlgorithmSpec, RunSpec, SequenceSpec
from slam_bench.protocol import PLAYER_STATS, RECORDER_STATE, PlayerStats, RecorderState, SlamInput
from slam_bench.results import layout

PLAYER: PlayerStats = {"scans_published": 918, "odom_published": 1149}


def _state(scans: int, odom: int) -> RecorderState:
    return {
        "slam_input": {"scans_received": scans, "odom_received": odom, "reliability": "best_effort"}
    }


def test_every_message_received_passes() -> None:
    assert input_shortfall(PLAYER, _state(918, 1149)) is None


def test_an_external_slam_reports_no_counts() -> None:
    assert input_shortfall(PLAYER, {"slam_input": None}) is None
    assert input_shortfall(PLAYER, {}) is None


def test_lost_odometry_is_said() -> None:
    why = input_shortfall(PLAYER, _state(918, 1147))
    assert why == (
        "the SLAM received 1147 of the 1149 odometry messages the player sent (best_effort input)"
    )


def test_lost_scans_and_odometry_are_both_said() -> None:
    why = input_shortfall(PLAYER, _state(917, 1000))
    assert why is not None
    assert "917 of the 918 scans and 1000 of the 1149 odometry messages" in why


def test_unreadable_counts_do_not_fail_the_run() -> None:
    # an older recorder kept a message it could not parse as {"unreadable": ...}
    older = cast(RecorderState, {"slam_input": {"unreadable": "x"}})
    assert input_shortfall(PLAYER, older) is None
    assert input_shortfall({}, _state(1, 1)) is None  # no player stats: nothing to compare


def _finished_run(tmp_path: Path, slam_input: SlamInput | None) -> _Supervisor:
    """A run folder as a finished run leaves it (files only, no process), judged."""
    spec = RunSpec(
        sequence=SequenceSpec(name="s", path=str(tmp_path / "s.bag")),
        algorithm=AlgorithmSpec(name="odom_slam", command=builtin_command("odom_slam")),
        iteration=1,
        output_dir=str(tmp_path / "run"),
        domain_id=1,
    )
    run = tmp_path / "run"
    (run / layout.LOGS_DIR).mkdir(parents=True)
    (run / layout.TRAJECTORY).write_text("1.0 0 0 0 0 0 0 1\n")
    (run / layout.FINAL_MAP_YAML).write_text("image: map.pgm\n")
    (run / layout.METRICS_JSON).write_text("{}")
    (run / layout.LOGS_DIR / PLAYER_STATS).write_text(json.dumps(PLAYER))
    (run / layout.LOGS_DIR / RECORDER_STATE).write_text(json.dumps({"slam_input": slam_input}))
    sup = _Supervisor(spec, None)
    sup.check_outputs()
    return sup


def test_a_shortfall_fails_the_run(tmp_path: Path) -> None:
    sup = _finished_run(tmp_path, _state(918, 1148)["slam_input"])
    assert sup.outcome.status == layout.STATUS_FAILED
    assert sup.outcome.reason == (
        "the SLAM received 1148 of the 1149 odometry messages the player sent (best_effort input)"
    )


def test_complete_input_leaves_the_run_ok(tmp_path: Path) -> None:
    assert not _finished_run(tmp_path, _state(918, 1149)["slam_input"]).outcome.failed
    assert not _finished_run(tmp_path / "external", None).outcome.failed
