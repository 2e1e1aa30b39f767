"""The supervisor's check that a built-in SLAM received every scan and odometry message the
player sent (run.input_shortfall): a shortfall fails the run with a line that says what was
lost; no counts (an external SLAM) or full counts pass."""
from __future__ import annotations

from slam_bench.orchestration.run import input_shortfall

PLAYER = {"scans_published": 918, "odom_published": 1149}


def _state(scans: int, odom: int) -> dict:
    return {"slam_input": {"scans_received": scans, "odom_received": odom,
                           "reliability": "best_effort"}}


def test_every_message_received_passes() -> None:
    assert input_shortfall(PLAYER, _state(918, 1149)) is None


def test_an_external_slam_reports_no_counts() -> None:
    assert input_shortfall(PLAYER, {"slam_input": None}) is None
    assert input_shortfall(PLAYER, {}) is None


def test_lost_odometry_is_said() -> None:
    why = input_shortfall(PLAYER, _state(918, 1147))
    assert why == ("the SLAM received 1147 of the 1149 odometry messages the player sent "
                   "(best_effort input)")


def test_lost_scans_and_odometry_are_both_said() -> None:
    why = input_shortfall(PLAYER, _state(917, 1000))
    assert why is not None
    assert "917 of the 918 scans and 1000 of the 1149 odometry messages" in why


def test_unreadable_counts_do_not_fail_the_run() -> None:
    # the recorder keeps a message it could not parse as {"unreadable": ...}
    assert input_shortfall(PLAYER, {"slam_input": {"unreadable": "x"}}) is None
    assert input_shortfall({}, _state(1, 1)) is None  # no player stats: nothing to compare
