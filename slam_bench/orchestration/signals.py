"""Ctrl-C and `kill` during a benchmark: stop launching, tear the runs in flight down, save.

The first SIGINT/SIGTERM only sets the stop event that every executor and every run watches;
the orchestrator then waits for the runs' own teardown (bounded by their supervision) and
writes results.json before it exits with 128 + the signal number. Further signals while that
happens are acknowledged and ignored, so a second Ctrl-C cannot leave orphans behind.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType, TracebackType
from typing import Any, TextIO

HANDLED = (signal.SIGINT, signal.SIGTERM)


class StopOnSignals:
    """Context manager; only the main thread can install handlers (elsewhere it does nothing)."""

    def __init__(self, stop_event: threading.Event, out: TextIO | None = None) -> None:
        self.stop_event = stop_event
        self.out = out or sys.stderr
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopOnSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in HANDLED:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        if self.signum is None:
            self.signum = signum
            print(
                f"orchestrate: {name}: stopping the runs in flight and saving results"
                " (this takes a few seconds)",
                file=self.out,
                flush=True,
            )
        else:
            print(
                f"orchestrate: {name} again: still tearing down, please wait",
                file=self.out,
                flush=True,
            )
        self.stop_event.set()

    @property
    def exit_code(self) -> int | None:
        """128 + signal number once a signal arrived (130 for SIGINT, 143 for SIGTERM)."""
        return None if self.signum is None else 128 + self.signum
