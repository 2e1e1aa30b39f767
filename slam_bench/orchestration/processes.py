"""Child processes of a run: each in its own process group, logged to files, reaped with rusage,
torn down SIGINT -> SIGTERM -> SIGKILL so nothing outlives the run.

Why not plain Popen.wait: os.wait4 also returns the child's exact CPU time, which the resource
figures need even for a process that has already exited (a sampler cannot see it any more).
Its ru_maxrss is the child's own peak only where it is above what the child inherited: Linux
starts a child's maxrss from its parent's memory at fork (a vfork: the parent's high-water
mark), so a figure no larger than the orchestrator's own ru_maxrss right after the spawn says
nothing about the child. Above it, it is exact, to the end of the process, where a sampler
(resources.py) reads the high-water mark only until its last sample: a node that peaks in its
last half second (a final evaluation, the end of a SLAM) is seen only by wait4.
`own_peak_rss_bytes` is that exact figure, or None.
Popen is only used to spawn; its returncode is set from our own wait4.

Each child is also started with a parent-death signal (util-linux `setpriv --pdeathsig KILL`,
which then execs the command): if the orchestrator (or the Dask worker) is killed outright and
cannot tear its runs down, the kernel kills their processes instead of leaving them running.
(Not covered: the orchestrator dying in the millisecond between a spawn and setpriv's prctl.)
"""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from slam_bench.errors import RunError
from slam_bench.orchestration.capped_log import CappedLog

SHM_DIR = Path("/dev/shm")
SETPRIV = shutil.which("setpriv")  # util-linux (Priority: required on Debian)


def _spawn_argv(argv: list[str], env: dict[str, str], cwd: Path | None) -> list[str]:
    """argv behind a parent-death signal where setpriv exists; the command is checked here, so
    a missing executable is still an error at start rather than an exit code of setpriv."""
    exe = argv[0]
    if os.sep in exe:
        path = Path(cwd or ".") / exe
        found: Path | str | None = path if path.is_file() and os.access(path, os.X_OK) else None
    else:
        found = shutil.which(exe, path=env.get("PATH", os.defpath))
    if found is None:
        raise FileNotFoundError(2, "No such file or directory (or not executable)", exe)
    return [SETPRIV, "--pdeathsig", "KILL", "--", *argv] if SETPRIV else list(argv)


@dataclass
class ManagedProcess:
    name: str
    argv: list[str]
    env: dict[str, str]
    log_dir: Path
    cwd: Path | None = None
    popen: subprocess.Popen | None = None
    returncode: int | None = None
    started_wall: float | None = None  # time.monotonic()
    ended_wall: float | None = None
    cpu_seconds: float | None = None
    peak_rss_bytes: int | None = None  # wait4's ru_maxrss (see the module docstring)
    inherited_rss_bound: int | None = None  # the orchestrator's ru_maxrss after the spawn
    signals_sent: list[str] = field(default_factory=list)
    # bytes of stdout and of stderr the log files keep (capped_log.py); None: all of it
    output_limit_bytes: int | None = None
    captures: dict[str, CappedLog] = field(default_factory=dict)

    @property
    def own_peak_rss_bytes(self) -> int | None:
        """The child's own peak RSS from wait4, where ru_maxrss is above anything it could
        have inherited; else None (then only a sampler knows)."""
        if self.peak_rss_bytes is None or self.inherited_rss_bound is None:
            return None
        return self.peak_rss_bytes if self.peak_rss_bytes > self.inherited_rss_bound else None

    @property
    def stdout_path(self) -> Path:
        return self.log_dir / f"{self.name}.stdout.log"

    @property
    def stderr_path(self) -> Path:
        return self.log_dir / f"{self.name}.stderr.log"

    @property
    def pid(self) -> int | None:
        return self.popen.pid if self.popen is not None else None

    def start(self) -> ManagedProcess:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        if self.output_limit_bytes is not None:
            self._start_capped(self.output_limit_bytes)
        else:
            with open(self.stdout_path, "wb") as out, open(self.stderr_path, "wb") as err:
                self._spawn(out.fileno(), err.fileno())
        # after Popen returns the child has exec'd: what it inherited is fixed, and the
        # orchestrator's own maxrss only grows, so this bounds it
        self.inherited_rss_bound = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        self.started_wall = time.monotonic()
        return self

    def _start_capped(self, limit: int) -> None:
        self.captures = {
            "stdout": CappedLog(self.stdout_path, limit),
            "stderr": CappedLog(self.stderr_path, limit),
        }
        try:
            self._spawn(self.captures["stdout"].write_fd, self.captures["stderr"].write_fd)
        except BaseException:
            self.close_logs()
            raise
        for capture in self.captures.values():
            capture.close_child_end()

    def _spawn(self, out: int, err: int) -> None:
        try:
            self.popen = subprocess.Popen(
                _spawn_argv(self.argv, self.env, self.cwd),
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
                env=self.env,
                cwd=self.cwd,
                start_new_session=True,
                close_fds=True,
            )
        except OSError as exc:
            raise RunError(f"cannot start {self.name} ({self.argv[0]}): {exc.strerror}") from None

    def close_logs(self) -> None:
        """The group has ended: capped logs get their tail and their sizes (idempotent)."""
        for capture in self.captures.values():
            capture.close()

    def poll(self) -> int | None:
        """Exit code once the process has ended (reaps it and records its rusage)."""
        if self.returncode is not None or self.popen is None:
            return self.returncode
        try:
            pid, status, usage = os.wait4(self.popen.pid, os.WNOHANG)
        except ChildProcessError:
            pid, status, usage = self.popen.pid, 0, None
        if pid == 0:
            return None
        self.returncode = os.waitstatus_to_exitcode(status) if usage is not None else 0
        self.popen.returncode = self.returncode  # keep Popen from reaping it again
        self.ended_wall = time.monotonic()
        if usage is not None:
            self.cpu_seconds = round(usage.ru_utime + usage.ru_stime, 3)
            self.peak_rss_bytes = int(usage.ru_maxrss) * 1024  # Linux reports KiB
        return self.returncode

    def alive(self) -> bool:
        return self.popen is not None and self.poll() is None

    def wait(self, timeout_s: float) -> int | None:
        deadline = time.monotonic() + timeout_s
        while self.alive():
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.02)
        return self.returncode

    def send(self, sig: signal.Signals) -> None:
        """Signal the whole process group (the leader may have spawned helpers)."""
        if self.popen is None:
            return
        try:
            os.killpg(self.popen.pid, sig)
            self.signals_sent.append(sig.name)
        except (ProcessLookupError, PermissionError):
            pass

    def stop(self, int_wait_s: float = 5.0, term_wait_s: float = 3.0) -> int | None:
        """SIGINT, then SIGTERM, then SIGKILL; then SIGKILL whatever is left in the group."""
        if self.popen is None:
            return None
        for sig, wait_s in (
            (signal.SIGINT, int_wait_s),
            (signal.SIGTERM, term_wait_s),
            (signal.SIGKILL, 5.0),
        ):
            if not self.alive():
                break
            self.send(sig)
            self.wait(wait_s)
        self.kill_group()
        return self.returncode

    def kill_group(self) -> None:
        """Leftovers of the group (children of a launcher) must not outlive the run."""
        if self.popen is None:
            return
        try:
            os.killpg(self.popen.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.poll()

    def stderr_tail(self, lines: int = 5, max_chars: int = 600, prefix: str = "") -> str:
        """The last lines of stderr, on one line (for a run's reason); only those that start
        with `prefix` where there are any (one node's errors in a process of two nodes)."""
        capture = self.captures.get("stderr")
        if capture is not None:
            if self.returncode is not None:
                capture.settle(0.5)  # what it wrote before exiting is read by now
            text = capture.recent().decode("utf-8", "replace")
        else:
            try:
                text = self.stderr_path.read_bytes()[-8192:].decode("utf-8", "replace")
            except OSError:
                return ""
        kept = [ln.strip() for ln in text.splitlines() if ln.strip()]
        tail = ([ln for ln in kept if ln.startswith(prefix)] or kept)[-lines:]
        return " | ".join(tail)[-max_chars:]

    def describe(self) -> dict:
        wall = None
        if self.started_wall is not None and self.ended_wall is not None:
            wall = round(self.ended_wall - self.started_wall, 3)
        return {
            "argv": self.argv,
            "pid": self.pid,
            "exit_code": self.returncode,
            "wall_time_s": wall,
            "cpu_seconds": self.cpu_seconds,
            "peak_rss_bytes": self.peak_rss_bytes,
            "own_peak_rss_bytes": self.own_peak_rss_bytes,
            "signals_sent": self.signals_sent,
            "stdout": str(self.stdout_path),
            "stderr": str(self.stderr_path),
            # {bytes, dropped_bytes} of each capped stream (null: not capped)
            "output": {k: c.describe() for k, c in self.captures.items()} or None,
        }


def shm_files_in_use() -> set[str]:
    """Every /dev/shm path some live process has open or mapped (read from /proc)."""
    used: set[str] = set()
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            with open(f"/proc/{entry.name}/maps", encoding="utf-8", errors="replace") as fh:
                for line in fh:
                    i = line.find("/dev/shm/")
                    if i >= 0:
                        used.add(line[i:].strip().removesuffix(" (deleted)"))
        except OSError:
            pass
        try:
            for fd in os.scandir(f"/proc/{entry.name}/fd"):
                try:
                    target = os.readlink(fd.path)
                except OSError:
                    continue
                if target.startswith("/dev/shm/"):
                    used.add(target)
        except OSError:
            pass
    return used


def clean_fastdds_shm(created_after: float) -> list[str]:
    """Remove Fast DDS shared-memory files our processes left behind.

    Fast DDS names them by random ids and ports, not pids, so "ours" means: created after the
    run started (`created_after`, a time.time()) and not open or mapped by any live process.
    Files of concurrent runs that are still alive are in use, hence kept.
    """
    try:
        candidates = [
            p for p in SHM_DIR.iterdir() if p.name.startswith(("fastrtps_", "sem.fastrtps_"))
        ]
    except OSError:
        return []
    if not candidates:
        return []
    used = shm_files_in_use()
    removed = []
    for path in candidates:
        try:
            if path.stat().st_mtime < created_after or str(path) in used:
                continue
            path.unlink()
            removed.append(path.name)
        except OSError:
            continue
    return removed
