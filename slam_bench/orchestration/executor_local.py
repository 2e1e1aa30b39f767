"""Run the matrix on this machine: N runs at a time, each in its own thread calling
execute_run (which owns the run's processes). A run that fails, hangs or crashes only ends
its own thread; the others go on. Each concurrent run gets its own ROS_DOMAIN_ID."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

from slam_bench.orchestration.domains import DomainPool
from slam_bench.orchestration.matrix import MatrixEntry, failed_result, with_domain
from slam_bench.orchestration.run_spec import RunResult, RunSpec

RunFn = Callable[[RunSpec, "threading.Event | None"], RunResult]
OnStart = Callable[[MatrixEntry, int], None]
OnResult = Callable[[MatrixEntry, RunResult, float, int], None]


def default_run_fn() -> RunFn:
    from slam_bench.orchestration.run import execute_run

    return execute_run


class LocalExecutor:
    """`jobs` runs in parallel; domains base .. base + jobs - 1, or the `domain_ids` given
    (the orchestrator's machine-wide lease: as many runs at once as ids)."""

    def __init__(
        self,
        jobs: int,
        domain_base: int,
        run_fn: RunFn | None = None,
        domain_ids: Sequence[int] | None = None,
    ) -> None:
        self.jobs = jobs if domain_ids is None else len(domain_ids)
        self.pool = (
            DomainPool(domain_base, jobs) if domain_ids is None else DomainPool.of(domain_ids)
        )
        self.run_fn = run_fn or default_run_fn()
        self._fatal: BaseException | None = None
        self._fatal_lock = threading.Lock()

    def run(
        self,
        entries: Sequence[MatrixEntry],
        on_start: OnStart,
        on_result: OnResult,
        stop_event: threading.Event,
    ) -> None:
        """Returns when every run has ended or was skipped because stop_event was set.
        An exception from a callback (e.g. the disk is full) stops launching and is re-raised
        here once the runs in flight have been torn down."""
        with ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="run") as pool:
            for entry in entries:
                pool.submit(self._one, entry, on_start, on_result, stop_event)
        if self._fatal is not None:
            raise self._fatal

    def _one(
        self,
        entry: MatrixEntry,
        on_start: OnStart,
        on_result: OnResult,
        stop_event: threading.Event,
    ) -> None:
        if stop_event.is_set():
            return
        domain = self.pool.acquire()
        assert domain is not None
        try:
            if stop_event.is_set():
                return
            spec = with_domain(entry.spec, domain)
            started = time.time()
            try:
                on_start(entry, domain)
                try:
                    result = self.run_fn(spec, stop_event)
                except Exception as exc:  # execute_run must not raise; if it does, record it
                    result = failed_result(spec, f"harness error: {type(exc).__name__}: {exc}")
                on_result(entry, result, started, domain)
            except BaseException as exc:
                with self._fatal_lock:
                    if self._fatal is None:
                        self._fatal = exc
                stop_event.set()
        finally:
            self.pool.release(domain)
