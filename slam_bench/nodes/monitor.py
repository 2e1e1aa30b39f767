"""The monitor: prints the live metrics of running benchmarks in a terminal.

It only listens to the latched JSON status topics (/slam_bench/status from the evaluator,
/slam_bench/player/status from the player), so it can join a run at any moment.
- One domain (`--domain-id N`): the two lines refresh in place on a terminal; otherwise (a log,
  a pipe) each update is a new line.
- Found by itself (no domain given): the orchestrators on this machine list the domains of
  their runs in flight (orchestration/live_registry.py); the monitor joins each of those
  domains (one rclpy context per domain, a run per line, prefixed with its name), follows runs
  as they start and end, and says on stderr what it is waiting for while none runs.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO, cast

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String

from slam_bench import protocol
from slam_bench.nodes import lifecycle, qos
from slam_bench.orchestration.live_registry import LiveRun, live_runs, registry_dir
from slam_bench.protocol import monitor_record

POLL_S = 1.0  # how often the registry of live benchmarks is read again


def format_metrics(status: protocol.EvaluatorStatus) -> str:
    def num(key: str, fmt: str) -> str:
        v = status.get(key)
        return "-" if v is None else format(v, fmt)

    return (
        f"scans {status.get('scans_processed', 0):>6}  maps {status.get('maps_received', 0):>4}"
        f"  ATE {num('ate_rmse', '.3f')} m  occupied {num('occupied_proportion', '.4f')}"
        f"  map rate {num('map_update_rate', '.2f')} Hz  sim t {num('sim_time', '.1f')} s"
    )


def format_player(status: protocol.PlayerSummary) -> str:
    last = status.get("last_stamp")
    return (
        f"player {status.get('state', '?'):<16}"
        f" scans sent {status.get('scans_published', 0):>6}"
        f"  last stamp {last if last is not None else '-'}"
    )


class MonitorNode(Node):
    def __init__(
        self,
        out: TextIO,
        context: Context | None = None,
        on_update: Callable[[], None] | None = None,
        as_json: bool = False,
    ) -> None:
        super().__init__("slam_bench_monitor", context=context)
        self.out = out
        self.as_json = as_json
        self.on_update = on_update  # set: someone else renders (the multi-run monitor)
        self.tty = out.isatty()
        self.metrics: protocol.EvaluatorStatus | None = None
        self.player: protocol.PlayerSummary | None = None
        self.updates = 0
        latched = qos.latched_qos()
        self.create_subscription(String, protocol.EVALUATOR_STATUS_TOPIC, self._on_metrics, latched)
        self.create_subscription(String, protocol.PLAYER_STATUS_TOPIC, self._on_player, latched)

    def _on_metrics(self, msg: String) -> None:
        self.metrics = cast(protocol.EvaluatorStatus, _parse(msg.data))
        self._render()

    def _on_player(self, msg: String) -> None:
        self.player = cast(protocol.PlayerSummary, _parse(msg.data))
        self._render()

    def lines(self) -> list[str]:
        return [
            format_player(self.player) if self.player else "player -",
            format_metrics(self.metrics) if self.metrics else "metrics -",
        ]

    def _render(self) -> None:
        self.updates += 1
        if self.on_update is not None:
            self.on_update()
            return
        if self.as_json:
            self.out.write(json.dumps(monitor_record(self.player, self.metrics)) + "\n")
            self.out.flush()
            return
        lines = self.lines()
        if self.tty:
            if self.updates > 1:
                self.out.write("\x1b[2F")  # back to the start of the previous two lines
            self.out.write("".join(f"\x1b[2K{line}\n" for line in lines))
        else:
            self.out.write(" | ".join(lines) + "\n")
        self.out.flush()


def _parse(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except ValueError:
        return {"state": "unparseable status"}
    return value if isinstance(value, dict) else {"state": str(value)}


def run_monitor(
    updates: int = 0, timeout_s: float = 0.0, out: TextIO = sys.stdout, as_json: bool = False
) -> int:
    """Spin until SIGINT, `updates` status messages (0 = no limit) or `timeout_s` (0 = none)."""
    stop = lifecycle.init_ros(None)
    node = None
    start = time.monotonic()
    print(
        f"monitor: listening for a run's status on ROS_DOMAIN_ID"
        f" {os.environ.get('ROS_DOMAIN_ID', '0')}",
        file=sys.stderr,
        flush=True,
    )
    try:
        node = MonitorNode(out, as_json=as_json)

        def done() -> bool:
            return bool(
                (updates and node.updates >= updates)
                or (timeout_s and time.monotonic() - start > timeout_s)
            )

        lifecycle.spin_until(node, stop, also_stop=done)
        return 0 if node.updates else 1
    finally:
        lifecycle.shutdown(node)


@dataclass
class _Watch:
    """One run being watched: its own rclpy context on the run's domain."""

    run: LiveRun
    context: Context
    node: MonitorNode
    executor: SingleThreadedExecutor

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=0.5)
        self.node.destroy_node()
        self.context.try_shutdown()


class AutoMonitor:
    """Every run in flight on this machine, found through the live registry."""

    def __init__(
        self, out: TextIO, err: TextIO, folder: Path | None = None, as_json: bool = False
    ) -> None:
        self.out, self.err, self.folder = out, err, folder or registry_dir()
        self.as_json = as_json
        self.tty = out.isatty() and not as_json
        self.watches: dict[tuple[int, int, str], _Watch] = {}
        self.updates = 0
        self._drawn = 0
        self._waiting_said = False

    def poll(self) -> None:
        runs, benchmarks = live_runs(self.folder)
        wanted = {(r.pid, r.domain, r.run): r for r in runs}
        for key in [k for k in self.watches if k not in wanted]:
            w = self.watches.pop(key)
            self._say(f"monitor: {w.run.run} (ROS_DOMAIN_ID {w.run.domain}) ended")
            w.close()
        for key, run in wanted.items():
            if key not in self.watches:
                self.watches[key] = self._watch(run)
                self._say(
                    f"monitor: watching {run.run} of the benchmark writing to"
                    f" {run.output} (ROS_DOMAIN_ID {run.domain})"
                )
        if self.watches:
            self._waiting_said = False
        elif not self._waiting_said:
            self._waiting_said = True
            what = (
                "no run in flight yet"
                if benchmarks
                else "no slam-bench orchestrate is running on this machine"
            )
            self._say(
                f"monitor: waiting for a benchmark run to start ({what}; benchmarks"
                f" register their runs' ROS domains in {self.folder})"
            )

    def spin_once(self, timeout_s: float) -> None:
        if not self.watches:
            time.sleep(timeout_s)
            return
        for w in list(self.watches.values()):
            w.executor.spin_once(timeout_sec=timeout_s / len(self.watches))

    def close(self) -> None:
        for w in self.watches.values():
            w.close()
        self.watches.clear()

    def _watch(self, run: LiveRun) -> _Watch:
        context = Context()
        rclpy.init(
            context=context, domain_id=run.domain, signal_handler_options=SignalHandlerOptions.NO
        )
        node = MonitorNode(self.out, context=context, on_update=self._render)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        return _Watch(run, context, node, executor)

    def _say(self, text: str) -> None:
        self.err.write(text + "\n")
        self.err.flush()
        self._drawn = 0  # the status block starts again below the message

    def _render(self) -> None:
        self.updates += 1
        if self.as_json:  # one object per run, every run again: each block a full picture
            for w in self.watches.values():
                rec = monitor_record(w.node.player, w.node.metrics)
                rec["run"], rec["domain"] = w.run.run, w.run.domain
                self.out.write(json.dumps(rec) + "\n")
            self.out.flush()
            return
        lines = [
            f"{w.run.run} [{w.run.domain}] " + " | ".join(w.node.lines())
            for w in self.watches.values()
        ]
        if self.tty:
            if self._drawn:
                self.out.write(f"\x1b[{self._drawn}F")
            self.out.write("".join(f"\x1b[2K{line}\n" for line in lines) + "\x1b[J")
            self._drawn = len(lines)
        else:  # a log or a pipe: every run's line again, so each block is a full picture
            self.out.write("\n".join(lines) + "\n")
        self.out.flush()


def run_auto_monitor(
    updates: int = 0,
    timeout_s: float = 0.0,
    out: TextIO = sys.stdout,
    err: TextIO = sys.stderr,
    folder: Path | None = None,
    as_json: bool = False,
) -> int:
    """Like run_monitor, over every run the live registry lists (see the module docstring)."""
    stop = lifecycle.StopFlag()
    stop.install()
    monitor = AutoMonitor(out, err, folder, as_json)
    start = time.monotonic()
    last_poll = -POLL_S
    try:
        while not stop.is_set():
            now = time.monotonic()
            if now - last_poll >= POLL_S:
                monitor.poll()
                last_poll = now
            monitor.spin_once(0.1)
            if (updates and monitor.updates >= updates) or (timeout_s and now - start > timeout_s):
                break
        return 0 if monitor.updates else 1
    finally:
        monitor.close()
