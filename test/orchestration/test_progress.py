"""orchestration/progress.py: the live progress's figures from a player's stats file, the plain
line's documented shape, the ETA's format, the matrix ETA; and (e2e) the plain fallback printing
such lines during a real short orchestrate run whose output is not a terminal."""

from __future__ import annotations

import io
import json
import re
import time
from pathlib import Path

import pytest
from orchestrate_helpers import pin_domains

from slam_bench.orchestration.progress import (
    LiveProgress,
    RunProgress,
    format_eta,
    format_plain,
    read_run_progress,
)
from slam_bench.protocol import PLAYER_STATS
from slam_bench.results import layout

DOMAIN_BASE = 23  # this file's ROS_DOMAIN_ID (e2e test): 23

PLAIN = re.compile(
    r"^\[progress\] (?P<run>\S+): (?P<played>\d+|-)/(?P<total>\d+|-) scans, "
    r"sim (?P<sim>[\d.]+|-)/(?P<sim_total>[\d.]+|-) s, RTF (?P<rtf>[\d.]+|-), "
    r"ETA (?P<eta>(\d+:)?\d+:\d\d|-) \| runs (?P<done>\d+)/(?P<all>\d+) done$"
)


def _stats(run_dir: Path, **doc: object) -> None:
    (run_dir / layout.LOGS_DIR).mkdir(parents=True, exist_ok=True)
    (run_dir / layout.LOGS_DIR / PLAYER_STATS).write_text(json.dumps(doc))


def test_progress_of_a_playing_run(tmp_path: Path) -> None:
    _stats(
        tmp_path,
        state="playing",
        scans_published=100,
        sequence_time_s=2.5,
        playback_wall_s=4.0,
        real_time_factor=0.625,
    )
    p = read_run_progress("s/a/run-1", tmp_path, scans_total=400, sim_total_s=10.0)
    assert (p.state, p.scans, p.scans_total, p.sim_s, p.rtf) == ("playing", 100, 400, 2.5, 0.625)
    assert p.eta_s == pytest.approx(12.0)  # 300 scans left at 25 scans per wall second
    line = format_plain(p, done=2, total=9)
    assert line == (
        "[progress] s/a/run-1: 100/400 scans, sim 2.5/10.0 s, RTF 0.62, ETA 0:12 | runs 2/9 done"
    )
    assert PLAIN.match(line)


def test_progress_before_the_player_wrote_anything(tmp_path: Path) -> None:
    p = read_run_progress("s/a/run-1", tmp_path, scans_total=None, sim_total_s=None)
    assert (p.state, p.scans, p.eta_s, p.rtf) == ("starting", 0, None, None)
    line = format_plain(p, 0, 1)
    assert line == "[progress] s/a/run-1: 0/- scans, sim -/- s, RTF -, ETA - | runs 0/1 done"
    assert PLAIN.match(line)


def test_half_written_or_odd_stats_read_as_starting(tmp_path: Path) -> None:
    (tmp_path / layout.LOGS_DIR).mkdir()
    (tmp_path / layout.LOGS_DIR / PLAYER_STATS).write_text('{"state": "play')
    assert read_run_progress("r", tmp_path, 10, 1.0).state == "starting"
    _stats(tmp_path, state="playing", scans_published=True, real_time_factor="fast")
    p = read_run_progress("r", tmp_path, 10, 1.0)
    assert (p.scans, p.rtf, p.eta_s) == (0, None, None)


def test_eta_from_sequence_time_without_a_scan_total(tmp_path: Path) -> None:
    _stats(
        tmp_path,
        state="playing",
        scans_published=50,
        sequence_time_s=30.0,
        playback_wall_s=10.0,
        real_time_factor=3.0,
    )
    assert read_run_progress("r", tmp_path, None, 120.0).eta_s == pytest.approx(30.0)


@pytest.mark.parametrize(
    "seconds, text",
    [(None, "-"), (0, "0:00"), (59.6, "1:00"), (125, "2:05"), (3600, "1:00:00"), (7322, "2:02:02")],
)
def test_format_eta(seconds: float | None, text: str) -> None:
    assert format_eta(seconds) == text


def test_matrix_eta_and_counts(tmp_path: Path) -> None:
    live = LiveProgress(io.StringIO(), total_runs=5, tty=False, period_s=60)
    live.run_started("a", tmp_path / "a", 100, 10.0)
    live.run_started("b", tmp_path / "b", 100, 10.0)
    assert live.matrix_eta_s(live.snapshot()[0]) is None  # nothing finished yet
    live.run_finished("a", wall_s=40.0)
    in_flight = [RunProgress("b", "playing", 50, 100, 5.0, 10.0, 1.0, 20.0)]
    # b's 20 s, then 3 runs not started at 40 s each, 2 at a time
    assert live.matrix_eta_s(in_flight) == pytest.approx(20.0 + 3 * 40.0 / 2)
    runs, done = live.snapshot()
    assert [r.label for r in runs] == ["b"] and done == 1


def test_plain_mode_prints_lines_not_escape_codes(tmp_path: Path) -> None:
    out = io.StringIO()
    _stats(
        tmp_path / "a",
        state="playing",
        scans_published=3,
        sequence_time_s=0.1,
        playback_wall_s=0.2,
        real_time_factor=0.5,
    )
    with LiveProgress(out, total_runs=1, tty=False, period_s=0.05) as live:
        live.run_started("s/a/run-1", tmp_path / "a", 6, 0.2)
        live.log("[start] s/a/run-1")
        for _ in range(100):  # the display's thread prints every 0.05 s
            if "[progress]" in out.getvalue():
                break
            time.sleep(0.05)
    lines = out.getvalue().splitlines()
    assert lines[0] == "[start] s/a/run-1"
    progress = [ln for ln in lines if ln.startswith("[progress]")]
    assert progress and all(PLAIN.match(ln) for ln in progress)
    assert "\x1b" not in out.getvalue()


def test_terminal_mode_draws_a_table(tmp_path: Path) -> None:
    _stats(
        tmp_path / "a",
        state="playing",
        scans_published=3,
        sequence_time_s=0.1,
        playback_wall_s=0.2,
        real_time_factor=0.5,
    )
    live = LiveProgress(io.StringIO(), total_runs=2, tty=True, period_s=60)
    live.run_started("s/a/run-1", tmp_path / "a", 6, 0.2)
    from rich.console import Console

    console = Console(file=io.StringIO(), width=120, color_system=None)
    console.print(live._render())
    text = console.file.getvalue()  # type: ignore[attr-defined]
    assert "runs 0/2 done, 1 running" in text
    assert re.search(r"s/a/run-1\s+playing\s+3/6\s+0\.1/0\.2\s+0\.50\s+0:00", text)


@pytest.mark.e2e
def test_plain_progress_during_a_real_orchestrate(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from slam_bench.orchestration.config import parse_config
    from slam_bench.orchestration.orchestrate import orchestrate

    pin_domains(monkeypatch, DOMAIN_BASE)
    # rate 8: ~27 s of sequence play in ~3.4 s however fast the machine, so the player writes
    # its progress (every second) a few times before the end
    cfg = parse_config(
        {
            "iterations": 1,
            "jobs": 1,
            "rate": 8,
            "limits": {"startup_timeout_s": 60, "wall_timeout_s": 240},
            "sequences": [{"name": "synth", "synthetic": {"seed": 3, "length": 12}}],
            "algorithms": ["odom_slam"],
        },
        tmp_path,
    )
    out = io.StringIO()  # not a terminal: the plain fallback
    code = orchestrate(cfg, tmp_path / "results", out=out, report=False, progress_period_s=0.3)
    log = out.getvalue()
    assert code == 0, log
    lines = [ln for ln in log.splitlines() if ln.startswith("[progress]")]
    assert lines, log
    for ln in lines:
        m = PLAIN.match(ln)
        assert m, ln
        assert m["run"] == "synth/odom_slam/run-1" and m["all"] == "1" and m["done"] == "0"
    played = [
        (int(m["played"]), int(m["total"]))
        for m in map(PLAIN.match, lines)
        if m and m["played"] != "-" and m["total"] != "-"
    ]
    assert played and max(p for p, _ in played) > 0
    scans = json.loads((tmp_path / "results" / "results.json").read_text())["runs"][0]["resources"][
        "scans_published"
    ]
    assert {t for _, t in played} == {scans}  # the total is the scans the run played
    assert all(p <= t for p, t in played)
    assert "\x1b" not in log


class _Terminal(io.StringIO):
    """A stream that says it is a terminal (what `auto` looks at)."""

    def isatty(self) -> bool:
        return True


class _Closed(io.StringIO):
    def isatty(self) -> bool:
        raise ValueError("I/O operation on closed file")


class _Bare:
    """An output object without isatty at all."""

    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        pass


def test_auto_mode_falls_back_to_plain_lines_off_a_terminal() -> None:
    """No terminal (a pipe, a CI log, a closed or bare stream): plain lines, at the plain
    period; a terminal: the rich display, at the terminal period."""
    from slam_bench.orchestration.progress import PLAIN_PERIOD_S, TTY_PERIOD_S

    for out in (io.StringIO(), _Closed(), _Bare()):
        live = LiveProgress(out, total_runs=1)  # type: ignore[arg-type]
        assert not live.tty and live.period_s == PLAIN_PERIOD_S, type(out)
    live = LiveProgress(_Terminal(), total_runs=1)
    assert live.tty and live.period_s == TTY_PERIOD_S


def test_progress_option_plain_forces_the_fallback_even_on_a_terminal() -> None:
    from slam_bench.errors import ConfigError
    from slam_bench.orchestration.orchestrate import ProgressOptions

    plain = ProgressOptions("plain", None).display(_Terminal(), 3)
    assert plain is not None and not plain.tty
    auto = ProgressOptions("auto", None).display(_Terminal(), 3)
    assert auto is not None and auto.tty
    assert ProgressOptions("off", None).display(_Terminal(), 3) is None
    with pytest.raises(ConfigError, match="progress: 'fancy' is not one of auto, plain, off"):
        ProgressOptions("fancy", None)


def test_plain_fallback_on_a_terminal_writes_no_escape_codes(tmp_path: Path) -> None:
    """--progress plain on a terminal: the same plain lines as on a pipe."""
    from slam_bench.orchestration.orchestrate import ProgressOptions

    out = _Terminal()
    _stats(
        tmp_path / "a",
        state="playing",
        scans_published=3,
        sequence_time_s=0.1,
        playback_wall_s=0.2,
        real_time_factor=0.5,
    )
    live = ProgressOptions("plain", 0.05).display(out, 1)
    assert live is not None
    with live:
        live.run_started("s/a/run-1", tmp_path / "a", 6, 0.2)
        for _ in range(100):
            if "[progress]" in out.getvalue():
                break
            time.sleep(0.05)
    progress = [ln for ln in out.getvalue().splitlines() if ln.startswith("[progress]")]
    assert progress and all(PLAIN.match(ln) for ln in progress)
    assert "\x1b" not in out.getvalue()
