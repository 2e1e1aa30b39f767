"""How every harness node starts and stops, so SIGINT/SIGTERM always mean "finish cleanly".

rclpy's own signal handler shuts the context down from inside the handler, after which a node
can no longer publish or flush; run.py relies on the recorder and evaluator finishing their
work after SIGINT. So the nodes install a handler that only sets a flag, and spin in short
slices until it is set.

They spin with rclpy's EventsExecutor (C++, in rclpy.experimental since Jazzy 7.1.4) where it
exists: the SingleThreadedExecutor rebuilds its wait set in Python on every wake-up, which
cost the recorder and the player about 0.3 ms of CPU per message received (one pose per scan;
benchmarks/bench_harness.py measures it). Where it is missing, the SingleThreadedExecutor.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable

import rclpy
from rclpy.clock import Clock
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from slam_bench import protocol


class StopFlag:
    """Set by SIGINT/SIGTERM (or by the node itself); `wait`-able from other threads."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signal_name: str | None = None

    def install(self) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handler)

    def _handler(self, signum: int, _frame: object) -> None:
        self.signal_name = signal.Signals(signum).name
        self.event.set()

    def is_set(self) -> bool:
        return self.event.is_set()

    def set(self) -> None:
        self.event.set()


def init_ros(args: list[str] | None = None) -> StopFlag:
    """rclpy.init without rclpy's signal handlers, plus our flag-only handler."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    flag = StopFlag()
    flag.install()
    return flag


def new_executor() -> Executor:
    """The cheapest executor this rclpy has: EventsExecutor, else SingleThreadedExecutor."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # pragma: no cover - rclpy before 7.1.4
        return SingleThreadedExecutor()
    return EventsExecutor()


def spin_until(
    node: Node, stop: StopFlag, slice_s: float = 0.1, also_stop: Callable[[], bool] | None = None
) -> None:
    """Spin `node` until the flag is set (or `also_stop()` is true)."""
    executor = new_executor()
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=slice_s)
            if also_stop is not None and also_stop():
                break
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=0.5)


class BackgroundSpin:
    """Spin `node` in a thread of its own, with its own executor, until close(): a second node
    of a process whose work (a map written, a state file) must not hold up the first node's
    callbacks (the player's answers, timed). An exception in a callback ends the spinning;
    `error` keeps it for the owner to report, and `on_error()` (the owner's stop) is called."""

    def __init__(
        self,
        node: Node,
        name: str,
        slice_s: float = 0.1,
        on_error: Callable[[], None] | None = None,
    ) -> None:
        self.node, self.slice_s, self.on_error = node, slice_s, on_error
        self.error: BaseException | None = None
        self._stop = StopFlag()  # never installed as a signal handler: close() sets it
        self._thread = threading.Thread(target=self._spin, name=name, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            spin_until(self.node, self._stop, self.slice_s)  # its executor is this thread's
        except BaseException as exc:  # reported by the owner (close() returns it)
            self.error = exc
            if self.on_error is not None:
                self.on_error()

    def close(self) -> BaseException | None:
        """Stop spinning and release the node (for drain() or another executor); the error
        that ended the spinning early, if any. Again: nothing more (a `finally` may ask)."""
        if not self._stop.is_set():
            self._stop.set()
            self._thread.join()
        return self.error


def drain(node: Node, progress: Callable[[], int], idle_s: float = 0.3, max_s: float = 5.0) -> None:
    """After a stop signal, keep handling what is already queued (poses still in flight when
    SIGINT arrived) until `progress()` has not changed for idle_s, at most max_s."""
    executor = new_executor()
    executor.add_node(node)
    try:
        import time

        end = time.monotonic() + max_s
        last, last_change = progress(), time.monotonic()
        while rclpy.ok() and time.monotonic() < end and time.monotonic() - last_change < idle_s:
            executor.spin_once(timeout_sec=0.02)
            now = progress()
            if now != last:
                last, last_change = now, time.monotonic()
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=0.5)


def shutdown(node: Node | None) -> None:
    """Destroy the node and the context, tolerating an already shut down context."""
    try:
        if node is not None:
            node.destroy_node()
    finally:
        if rclpy.ok():
            rclpy.shutdown()


class ReadyAnnouncer:
    """Publishes "ready" (latched) on protocol.ready_topic(name) once `matched()` says the pose
    subscription is matched to the SLAM's publisher: discovery between two nodes varies from ms
    to seconds, and poses published before the match would be lost (volatile durability)."""

    def __init__(self, node: Node, name: str, matched: Callable[[], bool]) -> None:
        from std_msgs.msg import String

        from slam_bench.nodes import qos

        self._matched = matched
        self._msg = String(data="ready")
        self._pub = node.create_publisher(String, protocol.ready_topic(name), qos.latched_qos())
        self._timer = node.create_timer(0.02, self._check, clock=_steady_clock())
        self.done = False

    def _check(self) -> None:
        if not self.done and self._matched():
            self._pub.publish(self._msg)
            self.done = True
            self._timer.cancel()


def _steady_clock() -> Clock:
    from rclpy.clock import Clock, ClockType

    return Clock(clock_type=ClockType.STEADY_TIME)
