"""The player's playback window and rate, on a real player process (domain 85) replaying a
CARMEN log whose stamps go back: --start-offset and --duration cut the log in log order, the
odometry just before the window goes out first, and --rate is never exceeded."""

from __future__ import annotations

import json

import pytest
from backwards_log import stamps, write_clf
from player_probe import play_and_listen

from slam_bench.core import wire
from slam_bench.core.types import LaserScan, OdomSample
from slam_bench.datasets.open import open_sequence

DOMAIN = 85
START_OFFSET_S, DURATION_S, RATE = 3.0, 6.0, 2.0


@pytest.fixture(scope="module")
def played(tmp_path_factory: pytest.TempPathFactory):
    """(the log, the stamps (ns) a subscriber got on /scan and /odom, the player's statistics)."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan as LaserScanMsg

    from slam_bench.nodes import qos

    folder = tmp_path_factory.mktemp("window")
    log = write_clf(folder / "backwards.clf")
    stats_path = folder / "player.stats.json"
    # --soft-wait 3: the /odom subscription must be matched before the pre-window odometry goes
    # out (there is no pose publisher here, so the player waits all of it).
    got = play_and_listen(
        [
            "--sequence",
            str(log),
            "--rate",
            str(RATE),
            "--start-offset",
            str(START_OFFSET_S),
            "--duration",
            str(DURATION_S),
            "--soft-wait",
            "3",
            "--startup-timeout",
            "60",
            "--stall-timeout-sim",
            "1000",
            "--stats-out",
            str(stats_path),
        ],
        DOMAIN,
        {
            "scan": ("/scan", LaserScanMsg, qos.sensor_qos()),
            "odom": ("/odom", Odometry, qos.sensor_qos()),
        },
    )
    stamps_ns = {
        key: [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs]
        for key, msgs in got.items()
    }
    return list(open_sequence(log).events()), stamps_ns, json.loads(stats_path.read_text())


def _window(events: list) -> tuple[list, OdomSample | None]:
    """The events the window holds, in log order, and the odometry just before it opens."""
    start = events[0].stamp + START_OFFSET_S
    inside: list = []
    before = None
    for ev in events:
        if not inside and ev.stamp < start:
            before = ev if isinstance(ev, OdomSample) else before
            continue
        if ev.stamp > start + DURATION_S:
            break
        inside.append(ev)
    return inside, before


@pytest.mark.e2e
def test_window_is_cut_in_log_order(played) -> None:
    events, got, stats = played
    inside, _ = _window(events)
    want = [wire.stamp_to_ns(e.stamp) for e in inside if isinstance(e, LaserScan)]
    assert got["scan"] == want  # every scan of the window, in log order, nothing else
    assert stats["scans_published"] == len(want) and stats["state"] == "finished"
    assert any(b < a for a, b in zip(want, want[1:])), "the window should hold steps back"
    assert 0 < len(want) < sum(isinstance(e, LaserScan) for e in events)


@pytest.mark.e2e
def test_odometry_before_the_window_goes_first(played) -> None:
    events, got, _ = played
    inside, before = _window(events)
    assert before is not None
    want = [wire.stamp_to_ns(before.stamp)] + [
        wire.stamp_to_ns(e.stamp) for e in inside if isinstance(e, OdomSample)
    ]
    assert got["odom"] == want


@pytest.mark.e2e
def test_rate_is_never_exceeded(played) -> None:
    """Sim time advances at most RATE times as fast as wall time (slower only when loaded)."""
    _, _, stats = played
    assert stats["sequence_duration_s"] > 0.9 * DURATION_S
    assert stats["playback_wall_s"] >= stats["sequence_duration_s"] / RATE * 0.95
    assert stats["real_time_factor"] <= RATE * 1.05


def test_the_log_really_steps_back() -> None:
    s = stamps()
    assert sum(b < a for a, b in zip(s, s[1:])) >= 20
