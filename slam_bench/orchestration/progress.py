"""Live progress of a benchmark while it runs: for each run in flight, the scans played of the
total, the sequence time, the real-time factor and an ETA; and the matrix's runs done.

Where the numbers come from: each run's player rewrites logs/player.stats.json every second
while it plays (scans_published, sequence_time_s, playback_wall_s, real_time_factor; see
docs/results-layout.md), and the totals are counted once when the sequence is prepared. So the
orchestrator reads a small file per run in flight and stays a plain process (no rclpy, no ROS
subscription), and a run whose folder is elsewhere (a Dask worker without the shared folder)
simply shows no scan counts.

On a terminal, a rich display redrawn in place; otherwise (CI logs, a pipe) plain lines, one
per run in flight every `period_s`, of this shape:

    [progress] RUN: PLAYED/TOTAL scans, sim T/TOTAL s, RTF X, ETA M:SS | runs DONE/ALL done
    [progress] synth/tiny_slam/run-1: 2400/6147 scans, sim 60.0/153.7 s, RTF 2.51, ETA 0:25 \
| runs 3/9 done

(one line; `-` for what is not known yet). The start and end lines of orchestrate.Progress go
through `log()` so that they print above the display, never through it.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from slam_bench.protocol import PLAYER_STATS, PlayerState
from slam_bench.results import layout

__all__ = ["LiveProgress", "RunProgress", "format_eta", "format_plain", "read_run_progress"]

TTY_PERIOD_S = 1.0
PLAIN_PERIOD_S = 10.0


@dataclass(frozen=True)
class RunProgress:
    """One run in flight, as its player's stats file and the prepared totals tell."""

    label: str
    state: str  # PlayerState, or "starting" before the player has written anything
    scans: int
    scans_total: int | None
    sim_s: float | None
    sim_total_s: float | None
    rtf: float | None
    eta_s: float | None


def read_run_progress(
    label: str, run_dir: Path | str, scans_total: int | None, sim_total_s: float | None
) -> RunProgress:
    """Progress of one run from its player's stats file (absent or half-read: starting)."""
    stats: dict[str, Any] = {}
    try:
        doc = json.loads((Path(run_dir) / layout.LOGS_DIR / PLAYER_STATS).read_text("utf-8"))
        stats = doc if isinstance(doc, dict) else {}
    except (OSError, ValueError):
        pass
    scans = _int(stats.get("scans_published")) or 0
    sim = _num(stats.get("sequence_time_s"))
    wall = _num(stats.get("playback_wall_s"))
    rtf = _num(stats.get("real_time_factor"))
    eta = None
    if scans_total and scans and wall and wall > 0:
        eta = max(0.0, (scans_total - scans) * wall / scans)  # at the pace so far
    elif sim_total_s and sim is not None and rtf:
        eta = max(0.0, (sim_total_s - sim) / rtf)
    return RunProgress(
        label,
        str(stats.get("state") or PlayerState.STARTING),
        scans,
        scans_total,
        sim,
        sim_total_s,
        rtf,
        eta,
    )


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _int(v: Any) -> int | None:
    return int(v) if isinstance(v, int) and not isinstance(v, bool) else None


def format_eta(seconds: float | None) -> str:
    """h:mm:ss, or m:ss under an hour; '-' when unknown."""
    if seconds is None:
        return "-"
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    m, sec = divmod(rest, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


def _of(value: float | int | None, total: float | int | None, digits: int) -> str:
    def one(v: float | int | None) -> str:
        return "-" if v is None else f"{v:.{digits}f}"

    return f"{one(value)}/{one(total)}"


def format_plain(p: RunProgress, done: int, total: int) -> str:
    """The documented plain line (module docstring) of one run in flight."""
    rtf = "-" if p.rtf is None else f"{p.rtf:.2f}"
    return (
        f"[progress] {p.label}: {_of(p.scans, p.scans_total, 0)} scans, "
        f"sim {_of(p.sim_s, p.sim_total_s, 1)} s, RTF {rtf}, ETA {format_eta(p.eta_s)}"
        f" | runs {done}/{total} done"
    )


@dataclass
class _InFlight:
    label: str
    run_dir: str
    scans_total: int | None
    sim_total_s: float | None


class LiveProgress:
    """The display of one benchmark; thread-safe (executors call back from their threads)."""

    def __init__(
        self,
        out: TextIO,
        total_runs: int,
        *,
        tty: bool | None = None,
        period_s: float | None = None,
    ) -> None:
        self.out = out
        self.total = total_runs
        self.done = 0
        self.tty = _isatty(out) if tty is None else tty
        self.period_s = period_s or (TTY_PERIOD_S if self.tty else PLAIN_PERIOD_S)
        self._runs: dict[str, _InFlight] = {}
        self._walls: list[float] = []
        self._jobs = 1
        self._t0 = time.monotonic()
        self._lock = threading.Lock()
        self._out_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._live: Any = None  # rich.live.Live on a terminal

    # --- what the orchestrator tells it --------------------------------------------------
    def run_started(
        self, label: str, run_dir: Path | str, scans_total: int | None, sim_total_s: float | None
    ) -> None:
        with self._lock:
            self._runs[label] = _InFlight(label, str(run_dir), scans_total, sim_total_s)
            self._jobs = max(self._jobs, len(self._runs))

    def run_finished(self, label: str, wall_s: float | None, reused: bool = False) -> None:
        with self._lock:
            self._runs.pop(label, None)
            self.done += 1
            if wall_s is not None and not reused:
                self._walls.append(wall_s)

    def log(self, line: str) -> None:
        """A line of the benchmark's log, printed above the live display."""
        with self._lock:
            live = self._live
        with self._out_lock:  # whole lines: the display's thread and the executors' print
            if live is not None:
                live.console.print(line, markup=False, highlight=False, soft_wrap=True)
            else:
                self.out.write(line + "\n")
                self.out.flush()

    # --- the display -------------------------------------------------------------------
    def snapshot(self) -> tuple[list[RunProgress], int]:
        with self._lock:
            runs, done = list(self._runs.values()), self.done
        return [
            read_run_progress(r.label, r.run_dir, r.scans_total, r.sim_total_s) for r in runs
        ], done

    def matrix_eta_s(self, in_flight: list[RunProgress]) -> float | None:
        """Runs not started × mean wall of the finished ones / runs at once, plus the longest
        ETA of those in flight; None before any run has finished."""
        with self._lock:
            walls, done, jobs = list(self._walls), self.done, self._jobs
        if not walls:
            return None
        waiting = max(0, self.total - done - len(in_flight))
        longest = max((p.eta_s or 0.0 for p in in_flight), default=0.0)
        return longest + waiting * (sum(walls) / len(walls)) / max(1, jobs)

    def start(self) -> LiveProgress:
        if self.tty:
            self._live = _rich_live(self.out, self._render)
            self._live.start()
        self._thread = threading.Thread(target=self._loop, name="progress", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        with self._lock:
            live, self._live = self._live, None
        if live is not None:
            live.stop()

    def _loop(self) -> None:
        while not self._stop.wait(self.period_s):
            if self.tty:
                with self._lock:
                    live = self._live
                if live is not None:
                    live.update(self._render())
            else:
                runs, done = self.snapshot()
                for p in runs:
                    self.log(format_plain(p, done, self.total))

    def _render(self) -> Any:
        from rich.table import Table

        runs, done = self.snapshot()
        elapsed = format_eta(time.monotonic() - self._t0)
        title = (
            f"runs {done}/{self.total} done, {len(runs)} running, {elapsed} elapsed,"
            f" ETA {format_eta(self.matrix_eta_s(runs))}"
        )
        table = Table(title=title, title_justify="left", box=None, pad_edge=False)
        for name in ("run", "state", "scans", "sim [s]", "RTF", "ETA"):
            table.add_column(name, justify="left" if name in ("run", "state") else "right")
        for p in runs:
            table.add_row(
                p.label,
                p.state,
                _of(p.scans, p.scans_total, 0),
                _of(p.sim_s, p.sim_total_s, 1),
                "-" if p.rtf is None else f"{p.rtf:.2f}",
                format_eta(p.eta_s),
            )
        return table

    def __enter__(self) -> LiveProgress:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _isatty(out: TextIO) -> bool:
    try:
        return out.isatty()
    except (AttributeError, ValueError):
        return False


def _rich_live(out: TextIO, render: Any) -> Any:
    from rich.console import Console
    from rich.live import Live

    return Live(
        render(),
        console=Console(file=out),
        refresh_per_second=2,
        transient=True,
        redirect_stdout=False,
        redirect_stderr=False,
    )
