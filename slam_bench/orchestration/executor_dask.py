"""Run the matrix on a Dask distributed cluster (`--executor dask --scheduler ADDRESS`).

Each run is one task, `execute_run(spec)` on a worker. What the workers need:
- slam_bench installed in the same version (the task is pickled by reference);
- the inputs and the output folder at the same paths as on this machine: a shared
  filesystem. Workers write each run folder in place; nothing is copied back. A worker that
  cannot see the output folder or the input fails that run with a reason saying so.
Domain ids: this client keeps a pool of base .. base + (total worker threads) - 1 and gives
every task a free one when it submits it, so no two runs in flight ever share an id, whatever
worker they land on. It therefore assumes it is the only client submitting runs to the
cluster. Interruption: a named distributed.Event that each task watches; when set, the task
sets its run's stop_event so execute_run tears the run down on the worker.
Without --scheduler a LocalCluster (processes, one thread each, jobs workers) is started on
127.0.0.1.
"""
from __future__ import annotations

import os
import signal
import threading
import time
import uuid
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import DOMAIN_ID_MAX
from slam_bench.orchestration.domains import DomainPool
from slam_bench.orchestration.executor_local import OnResult, OnStart
from slam_bench.orchestration.matrix import MatrixEntry, failed_result, with_domain
from slam_bench.orchestration.run_spec import RunResult, RunSpec

POLL_S = 0.5
STOP_GRACE_S = 120.0  # after a stop, how long to wait for the workers' teardown


def remote_execute(spec: RunSpec, stop_name: str | None = None) -> RunResult:
    """What a worker runs: execute_run with a stop event mirrored from the client's Event."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    missing = _unreachable(spec)
    if missing is not None:
        return failed_result(spec, missing)
    from slam_bench.orchestration.run import execute_run

    stop = threading.Event()
    finished = threading.Event()
    if stop_name is not None:
        from distributed import get_client

        client = get_client()  # only the task's own thread can look its worker's client up
        threading.Thread(target=_watch_stop, args=(client, stop_name, stop, finished),
                         daemon=True, name="slam-bench-stop-watch").start()
    try:
        return execute_run(spec, stop)
    finally:
        finished.set()


def _unreachable(spec: RunSpec) -> str | None:
    import socket

    host = socket.gethostname()
    results_root = Path(spec.output_dir).parents[2]
    if not results_root.is_dir():
        return (f"output folder {results_root} is not reachable from Dask worker {host}"
                " (the dask executor needs a filesystem shared with the workers)")
    if not Path(spec.sequence.path).exists():
        return f"input {spec.sequence.path} is not reachable from Dask worker {host}"
    return None


def _watch_stop(client: Any, name: str, stop: threading.Event,
                finished: threading.Event) -> None:
    from distributed import Event

    try:
        event = Event(name, client=client)
        while not finished.is_set():
            if event.wait(timeout=POLL_S):
                stop.set()
                return
    except Exception:  # the scheduler is gone: the run's own limits still end it
        return


class DaskExecutor:
    """Same contract as LocalExecutor.run; runs go wherever the scheduler puts them."""

    def __init__(self, scheduler: str | None, domain_base: int, local_jobs: int = 2) -> None:
        self.scheduler = scheduler
        self.domain_base = domain_base
        self.local_jobs = local_jobs

    def run(self, entries: Sequence[MatrixEntry], on_start: OnStart, on_result: OnResult,
            stop_event: threading.Event) -> None:
        client, cluster = self._connect()
        try:
            self._run(client, entries, on_start, on_result, stop_event)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    def _connect(self) -> tuple[Any, Any]:
        from distributed import Client, LocalCluster

        if self.scheduler is None:
            with _workers_ignore_sigint():
                cluster = LocalCluster(n_workers=self.local_jobs, threads_per_worker=1,
                                       processes=True, host="127.0.0.1",
                                       dashboard_address=None)
            return Client(cluster), cluster
        try:
            return Client(self.scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"--scheduler {self.scheduler}: cannot connect ({exc})") from None

    def _run(self, client: Any, entries: Sequence[MatrixEntry], on_start: OnStart,
             on_result: OnResult, stop_event: threading.Event) -> None:
        """Submit while domains are free; on a stop (or a failing callback) tell the workers
        and wait for their runs to tear down before returning, so none is orphaned."""
        from distributed import Event, wait

        slots = max(1, sum(client.nthreads().values()))
        if self.domain_base + slots - 1 > DOMAIN_ID_MAX:
            raise ConfigError(f"domain_base {self.domain_base} + {slots} worker threads exceeds"
                              f" the highest safe ROS_DOMAIN_ID {DOMAIN_ID_MAX}")
        pool = DomainPool(self.domain_base, slots)
        stop_name = f"slam-bench-stop-{uuid.uuid4().hex}"
        remote_stop = Event(stop_name, client=client)
        pending = deque(entries)
        in_flight: dict[Any, tuple[MatrixEntry, int, float]] = {}
        stop_sent_at: float | None = None
        fatal: Exception | None = None
        try:
            while pending or in_flight:
                while pending and not stop_event.is_set():
                    domain = pool.acquire(timeout=0)
                    if domain is None:
                        break
                    entry = pending.popleft()
                    try:
                        on_start(entry, domain)
                    except Exception as exc:  # e.g. disk full: launch nothing more, drain
                        pool.release(domain)
                        fatal = fatal or exc
                        stop_event.set()
                        break
                    future = client.submit(remote_execute, with_domain(entry.spec, domain),
                                           stop_name, pure=False,
                                           key=f"{entry.label}-{uuid.uuid4().hex[:8]}")
                    in_flight[future] = (entry, domain, time.time())
                if stop_event.is_set():
                    pending.clear()
                    if stop_sent_at is None:
                        remote_stop.set()
                        stop_sent_at = time.monotonic()
                    elif time.monotonic() - stop_sent_at > STOP_GRACE_S:
                        client.cancel(list(in_flight))
                if not in_flight:
                    continue
                try:
                    done = wait(list(in_flight), timeout=POLL_S, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    continue
                for future in done.done:
                    entry, domain, started = in_flight.pop(future)
                    pool.release(domain)
                    try:
                        on_result(entry, _outcome(future, entry, domain), started, domain)
                    except Exception as exc:  # e.g. disk full: stop, drain, then re-raise
                        fatal = fatal or exc
                        stop_event.set()
        except BaseException:
            stop_event.set()
            remote_stop.set()
            raise
        if fatal is not None:
            raise fatal


@contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """Ctrl-C reaches the whole terminal process group; LocalCluster workers started while
    SIGINT is ignored inherit that, so only the orchestrator reacts (by stopping the runs
    through the Event) and no worker dies in the middle of a run's teardown."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _outcome(future: Any, entry: MatrixEntry, domain: int) -> RunResult:
    """The task's RunResult; a task error or a lost worker becomes a failed run."""
    spec = with_domain(entry.spec, domain)
    if future.status == "finished":
        result = future.result()
        if isinstance(result, RunResult):
            return result
        return failed_result(spec, f"dask task returned {type(result).__name__}, not RunResult")
    if future.status == "cancelled":
        return failed_result(spec, "dask task cancelled (no teardown within the grace period)")
    try:
        exc = future.exception()
    except Exception as err:  # e.g. the scheduler lost the task
        exc = err
    return failed_result(spec, f"dask task failed: {type(exc).__name__}: {exc}")
