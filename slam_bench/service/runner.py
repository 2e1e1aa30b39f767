"""The job queue: at most `max_jobs` jobs run at once, each an `orchestrate` child process.

Each job gets DIR/jobs/<id>/ with its config file (config.yaml, as a person would write it),
its own results folder (results/), the logs of its processes (logs/attempt-N/, one folder per
start: a resumed job keeps the logs of the first) and its own TMPDIR
(tmp/, where its orchestrator keeps the live registry the job's monitor reads). The
orchestrator and the monitor are orchestration.processes.ManagedProcess children: each in its
own process group (cancel signals the group) and with a parent-death signal, so a server killed
with SIGKILL takes its jobs' processes with it rather than leaving them running unwatched.

Nothing is lost that way: every finished run is in the job's runs.sqlite and results.json the
moment it ends. When the service starts again, a job the database still calls running is
queued again with `orchestrate --resume`, which reuses every run that had finished (same
config hash, same inputs) and reruns only the rest.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import psutil
import yaml

from slam_bench.errors import RunError
from slam_bench.orchestration.processes import ManagedProcess
from slam_bench.service.jobs_db import (
    CANCELLED,
    CANCELLING,
    DONE,
    FAILED,
    QUEUED,
    RUNNING,
    Job,
    JobStore,
)
from slam_bench.service.live import MonitorLog, never_ran

__all__ = ["JobFolder", "Runner"]

POLL_S = 0.25
CANCEL_GRACE_S = 30.0  # after SIGTERM, how long the orchestrator may take to stop its runs
EXIT_INTERRUPTED = (130, 143)


class JobFolder:
    def __init__(self, jobs_dir: Path, job_id: int) -> None:
        self.root = jobs_dir / str(int(job_id))
        self.config = self.root / "config.yaml"
        self.results = self.root / "results"
        self.logs = self.root / "logs"
        self.tmp = self.root / "tmp"
        self.scans = self.root / "scans.json"  # sequence -> scans, for the runs' progress

    def write_config(self, mapping: dict[str, Any], scans: dict[str, int]) -> None:
        self.root.mkdir(parents=True, exist_ok=True)
        text = (
            "# written by slam-bench serve: the job as submitted, paths resolved\n"
            + yaml.safe_dump(mapping, sort_keys=False)
        )
        self.config.write_text(text, encoding="utf-8")
        self.scans.write_text(json.dumps(scans), encoding="utf-8")

    def scan_totals(self) -> dict[str, int]:
        try:
            doc = json.loads(self.scans.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return doc if isinstance(doc, dict) else {}


class _Active:
    def __init__(
        self,
        job: Job,
        folder: JobFolder,
        orchestrate: ManagedProcess,
        monitor: ManagedProcess | None,
    ) -> None:
        self.job, self.folder = job, folder
        self.orchestrate, self.monitor = orchestrate, monitor
        self.monitor_log = MonitorLog(orchestrate.log_dir / "monitor.stdout.log")
        self.cancel_sent: float | None = None


class Runner:
    """The queue's one thread: starts queued jobs, watches running ones, records the end."""

    def __init__(
        self, store: JobStore, jobs_dir: Path, max_jobs: int, live_metrics: bool = True
    ) -> None:
        self.store, self.jobs_dir, self.max_jobs = store, jobs_dir, max_jobs
        self.live_metrics = live_metrics
        self._active: dict[int, _Active] = {}
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # --- life ------------------------------------------------------------------------------
    def start(self) -> None:
        self._recover()
        # The thread that spawns the children must live as long as they do: the parent-death
        # signal fires when the spawning thread ends, not the process.
        self._thread = threading.Thread(target=self._loop, name="job-runner", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Server shutdown (SIGINT/SIGTERM): stop the jobs' processes; they resume next start."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=60)

    def wake(self) -> None:
        self._wake.set()

    def monitor_log(self, job_id: int) -> MonitorLog | None:
        with self._lock:
            active = self._active.get(job_id)
        return active.monitor_log if active is not None else None

    def cancel(self, job_id: int) -> Job | None:
        job = self.store.get(job_id)
        if job is None:
            return None
        if not self.store.update_if(
            job_id,
            QUEUED,
            state=CANCELLED,
            finished=time.time(),
            message="cancelled before it started",
            not_run=self._never_ran(job),  # a resumed job may hold runs from before
        ):
            if self.store.update_if(job_id, RUNNING, state=CANCELLING):
                self._wake.set()  # the queue thread signals its process group
        return self.store.get(job_id)

    # --- recovery after a restart -----------------------------------------------------------
    def _recover(self) -> None:
        for job in self.store.in_state(RUNNING, CANCELLING):
            _end_left_over(job.pid, job.pid_created)  # its folder lock must be free again
            if job.state == CANCELLING:
                self.store.update(
                    job.id,
                    state=CANCELLED,
                    finished=time.time(),
                    message="cancelled (the service restarted meanwhile)",
                    not_run=self._never_ran(job),
                )
            else:
                self.store.update(
                    job.id,
                    state=QUEUED,
                    resume=1,
                    pid=None,
                    pid_created=None,
                    message="interrupted by a service restart: resumes with"
                    " --resume, finished runs kept",
                )

    # --- the loop ---------------------------------------------------------------------------
    def _loop(self) -> None:
        try:
            while not self._stop.is_set():
                self._watch()
                self._start_queued()
                self._wake.wait(POLL_S)
                self._wake.clear()
        finally:
            self._shutdown()

    def _start_queued(self) -> None:
        with self._lock:
            free = self.max_jobs - len(self._active)
        if free <= 0:
            return
        for job in self.store.in_state(QUEUED)[:free]:
            self._launch(job)

    def _launch(self, job: Job) -> None:
        # Claimed first: a cancel that comes in now finds it running and signals it.
        if not self.store.update_if(
            job.id, QUEUED, state=RUNNING, started=job.started or time.time()
        ):
            return  # cancelled meanwhile
        folder = JobFolder(self.jobs_dir, job.id)
        for d in (folder.results, folder.logs, folder.tmp):
            d.mkdir(parents=True, exist_ok=True)
        env = {
            **os.environ,
            "TMPDIR": str(folder.tmp),
            "PYTHONUNBUFFERED": "1",
            "ROS_AUTOMATIC_DISCOVERY_RANGE": os.environ.get(
                "ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"
            ),
        }
        argv = [
            sys.executable,
            "-m",
            "slam_bench",
            "orchestrate",
            str(folder.config),
            "--output",
            str(folder.results),
        ]
        if job.resume:
            argv.append("--resume")
        logs = folder.logs / f"attempt-{job.attempts + 1}"  # a resumed job keeps the first logs
        proc = ManagedProcess("orchestrate", argv, env, logs, cwd=folder.root)
        try:
            proc.start()
        except RunError as exc:
            self.store.update(
                job.id,
                state=FAILED,
                finished=time.time(),
                message=str(exc),
                not_run=self._never_ran(job),
            )
            return
        assert proc.pid is not None
        monitor = None
        if self.live_metrics:
            monitor = ManagedProcess(
                "monitor",
                [sys.executable, "-m", "slam_bench", "monitor", "--json"],
                env,
                logs,
                cwd=folder.root,
            )
            try:
                monitor.start()
            except RunError:
                monitor = None  # the page then shows states without live topic metrics
        self.store.update(
            job.id, pid=proc.pid, pid_created=_created(proc.pid), attempts=job.attempts + 1
        )
        with self._lock:
            self._active[job.id] = _Active(job, folder, proc, monitor)

    def _watch(self) -> None:
        with self._lock:
            active = list(self._active.values())
        for a in active:
            code = a.orchestrate.poll()
            current = self.store.get(a.job.id)
            state = current.state if current is not None else RUNNING
            if code is None:
                if state == CANCELLING:
                    self._cancel_running(a)
                continue
            if a.monitor is not None:
                a.monitor.stop(int_wait_s=3.0, term_wait_s=2.0)
            a.monitor_log.read()
            a.orchestrate.kill_group()
            if state == CANCELLING:
                final, message = CANCELLED, "cancelled; runs finished before are kept"
            elif code == 0:
                final, message = DONE, None
            else:
                final = FAILED
                message = _error_line(a.orchestrate) or f"orchestrate exited with code {code}"
                if code in EXIT_INTERRUPTED:
                    message = "interrupted: " + message
            self.store.update(
                a.job.id,
                state=final,
                exit_code=code,
                finished=time.time(),
                message=message,
                not_run=self._never_ran(a.job),
            )
            with self._lock:
                self._active.pop(a.job.id, None)

    def _never_ran(self, job: Job) -> list[str]:
        return never_ran(job.runs, JobFolder(self.jobs_dir, job.id).results)

    def _cancel_running(self, a: _Active) -> None:
        now = time.monotonic()
        if a.cancel_sent is None:
            a.cancel_sent = now
            a.orchestrate.send(signal.SIGTERM)  # it stops its runs and keeps finished ones
        elif now - a.cancel_sent > CANCEL_GRACE_S:
            a.orchestrate.kill_group()

    def _shutdown(self) -> None:
        """The server is stopping: stop every job's processes (SIGINT, TERM, KILL); the jobs
        stay `running` in the database, so the next start resumes them."""
        with self._lock:
            active = list(self._active.values())
            self._active.clear()
        for a in active:
            a.orchestrate.stop(int_wait_s=20.0, term_wait_s=10.0)
            if a.monitor is not None:
                a.monitor.stop(int_wait_s=2.0, term_wait_s=2.0)


def _created(pid: int) -> float | None:
    try:
        return psutil.Process(pid).create_time()
    except psutil.Error:
        return None


def _wait_gone(pid: int, created: float | None, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        now = _created(pid)
        if now is None or created is None or abs(now - created) > 1.0:
            return True
        time.sleep(0.2)
    return False


def _end_left_over(pid: int | None, created: float | None) -> None:
    """A job's old orchestrator (same pid and start time) may still be stopping its runs (it
    had a parent-death signal); one still there after that (no setpriv on this system) is
    stopped through its process group, as a cancel would, before the job resumes."""
    if pid is None or _wait_gone(pid, created, 30.0):
        return
    for sig, wait_s in ((signal.SIGTERM, CANCEL_GRACE_S), (signal.SIGKILL, 10.0)):
        try:
            os.killpg(pid, sig)
        except (ProcessLookupError, PermissionError):
            return
        if _wait_gone(pid, created, wait_s):
            return


def _error_line(proc: ManagedProcess) -> str | None:
    """The orchestrator's own one-line error (`slam-bench orchestrate: error: ...`)."""
    try:
        text = proc.stderr_path.read_bytes()[-16384:].decode("utf-8", "replace")
    except OSError:
        return None
    lines = [ln.strip() for ln in text.splitlines() if ": error: " in ln]
    if lines:
        return lines[-1].split(": error: ", 1)[1][:500]
    tail = proc.stderr_tail(lines=1, max_chars=300)
    return tail or None
