"""Run the matrix on a Dask distributed cluster (`--executor dask --scheduler ADDRESS`).

Each run is one task, `execute_run(spec)` on a worker. What the workers need:
- slam_bench installed in the same version (the task is pickled by reference);
- the inputs at the same paths as on this machine (a worker that cannot see one fails that
  run with a reason saying so);
- the output folder: with `dask_results: auto` (default) a worker that sees it (tested with a
  marker file, see run_transfer.py) writes the run folder in place, and one that does not
  runs in a temporary folder of its own and sends the run folder back in its task result,
  which this client unpacks into the output folder. `shared` requires the shared folder (a
  run on a worker without it fails), `copy` always sends the folders back.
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
import shutil
import signal
import tarfile
import tempfile
import threading
import time
import uuid
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import DOMAIN_ID_MAX
from slam_bench.orchestration.domain_lease import DomainLease
from slam_bench.orchestration.domains import DomainPool
from slam_bench.orchestration.executor_local import OnResult, OnStart
from slam_bench.orchestration.matrix import MatrixEntry, failed_result, with_domain
from slam_bench.orchestration.run_spec import RunResult, RunSpec
from slam_bench.orchestration.run_transfer import (
    pack_run,
    remove_share_marker,
    sees_folder,
    unpack_run,
    write_share_marker,
)

POLL_S = 0.5
STOP_GRACE_S = 120.0  # after a stop, how long to wait for the workers' teardown


@dataclass(frozen=True)
class Delivery:
    """How a worker gets its run folder to the output folder (see the module docstring)."""

    mode: str = "auto"  # config_schema.DASK_RESULTS
    marker: str | None = None  # name of the share marker in the output folder
    token: str | None = None


@dataclass(frozen=True)
class RemoteRun:
    """A task's answer: the result (dir = the run's place in the client's output folder) and,
    when the run did not write there itself, its folder packed."""

    result: RunResult
    archive: bytes | None = None


def remote_execute(
    spec: RunSpec, stop_name: str | None = None, delivery: Delivery = Delivery()
) -> RemoteRun:
    """What a worker runs: execute_run with a stop event mirrored from the client's Event."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    root = _results_root(spec)
    in_place = delivery.mode == "shared" or (
        delivery.mode == "auto"
        and delivery.marker is not None
        and delivery.token is not None
        and sees_folder(root, delivery.marker, delivery.token)
    )
    missing = _unreachable(spec, check_output=in_place)
    if missing is not None:
        return RemoteRun(failed_result(spec, missing))
    if in_place:
        return RemoteRun(_execute(spec, stop_name))
    local_root = Path(tempfile.mkdtemp(prefix="slam_bench-worker-run-"))
    try:
        local_dir = local_root / Path(spec.output_dir).relative_to(root)
        result = _execute(replace(spec, output_dir=str(local_dir)), stop_name)
        archive = pack_run(local_dir) if local_dir.is_dir() else None
        return RemoteRun(replace(result, dir=spec.output_dir), archive)
    finally:
        shutil.rmtree(local_root, ignore_errors=True)


def _execute(spec: RunSpec, stop_name: str | None) -> RunResult:
    from slam_bench.orchestration.run import execute_run

    stop = threading.Event()
    finished = threading.Event()
    if stop_name is not None:
        from distributed import get_client

        client = get_client()  # only the task's own thread can look its worker's client up
        threading.Thread(
            target=_watch_stop,
            args=(client, stop_name, stop, finished),
            daemon=True,
            name="slam-bench-stop-watch",
        ).start()
    try:
        return execute_run(spec, stop)
    finally:
        finished.set()


def _results_root(spec: RunSpec) -> Path:
    return Path(spec.output_dir).parents[2]  # OUT/<sequence>/<algorithm>/run-<k>


def _unreachable(spec: RunSpec, check_output: bool) -> str | None:
    import socket

    host = socket.gethostname()
    results_root = _results_root(spec)
    if check_output and not results_root.is_dir():
        return (
            f"output folder {results_root} is not reachable from Dask worker {host}"
            " (dask_results: shared needs a filesystem shared with the workers;"
            " auto or copy sends run folders back)"
        )
    if not Path(spec.sequence.path).exists():
        return f"input {spec.sequence.path} is not reachable from Dask worker {host}"
    return None


def _watch_stop(client: Any, name: str, stop: threading.Event, finished: threading.Event) -> None:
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

    def __init__(
        self, scheduler: str | None, domain_base: int, local_jobs: int = 2, results: str = "auto"
    ) -> None:
        self.scheduler = scheduler
        self.domain_base = domain_base
        self.local_jobs = local_jobs
        self.results = results
        self._lease: DomainLease | None = None
        self._owner = ""

    def run(
        self,
        entries: Sequence[MatrixEntry],
        on_start: OnStart,
        on_result: OnResult,
        stop_event: threading.Event,
    ) -> None:
        if not entries:
            return
        root = _results_root(entries[0].spec)
        self._owner = str(root)
        marker = write_share_marker(root) if self.results == "auto" else None
        delivery = Delivery(self.results, *(marker or (None, None)))
        client, cluster = self._connect()
        try:
            self._run(client, entries, on_start, on_result, stop_event, delivery)
        finally:
            if self._lease is not None:
                self._lease.release()
            client.close()
            if cluster is not None:
                cluster.close()
            if marker is not None:
                remove_share_marker(root, marker[0])

    def _connect(self) -> tuple[Any, Any]:
        from distributed import Client, LocalCluster

        if self.scheduler is None:
            with _workers_ignore_sigint():
                cluster = LocalCluster(
                    n_workers=self.local_jobs,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                )
            return Client(cluster), cluster
        try:
            return Client(self.scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"--scheduler {self.scheduler}: cannot connect ({exc})") from None

    def _run(
        self,
        client: Any,
        entries: Sequence[MatrixEntry],
        on_start: OnStart,
        on_result: OnResult,
        stop_event: threading.Event,
        delivery: Delivery,
    ) -> None:
        """Submit while domains are free; on a stop (or a failing callback) tell the workers
        and wait for their runs to tear down before returning, so none is orphaned."""
        from distributed import Event, wait

        slots = max(1, sum(client.nthreads().values()))
        if self.domain_base + slots - 1 > DOMAIN_ID_MAX:
            raise ConfigError(
                f"domain_base {self.domain_base} + {slots} worker threads exceeds"
                f" the highest safe ROS_DOMAIN_ID {DOMAIN_ID_MAX}"
            )
        # Leased machine-wide on this (the client's) machine: covers a LocalCluster and workers
        # on this host; other hosts' runs are apart only from this client's other runs.
        self._lease = DomainLease(self.domain_base, slots, owner=self._owner)
        pool = DomainPool.of(self._lease.acquire())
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
                    future = client.submit(
                        remote_execute,
                        with_domain(entry.spec, domain),
                        stop_name,
                        delivery,
                        pure=False,
                        key=f"{entry.label}-{uuid.uuid4().hex[:8]}",
                    )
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
    """The task's RunResult, its run folder unpacked into place when it was sent back; a task
    error or a lost worker becomes a failed run. A folder that cannot be written raises (a
    full disk stops the benchmark, as with the local executor)."""
    spec = with_domain(entry.spec, domain)
    if future.status == "finished":
        answer = future.result()
        if not isinstance(answer, RemoteRun):
            return failed_result(spec, f"dask task returned {type(answer).__name__}, not RemoteRun")
        if answer.archive is not None:
            try:
                unpack_run(answer.archive, Path(spec.output_dir))
            except (ValueError, tarfile.TarError) as exc:
                return failed_result(spec, f"run folder sent back by the worker is unusable: {exc}")
        return answer.result
    if future.status == "cancelled":
        return failed_result(spec, "dask task cancelled (no teardown within the grace period)")
    error: BaseException | None
    try:
        error = future.exception()
    except Exception as err:  # e.g. the scheduler lost the task
        error = err
    return failed_result(spec, f"dask task failed: {type(error).__name__}: {error}")
