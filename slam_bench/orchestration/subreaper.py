"""Processes that escape a run's process group end with the run.

Every run process starts in its own process group and teardown kills the groups, but a SLAM
that starts a daemon (setsid, double fork) moves it out of reach: before this module such a
daemon kept running after the run. Two mechanisms catch it:

- every process of a run carries the run's token in its environment (RUN_TOKEN_ENV), which
  children inherit through fork, exec, setsid and double forks; teardown kills every process
  on the machine that still carries the token (read from /proc/<pid>/environ);
- the process that supervises runs (the orchestrator, or a Dask worker) is a child subreaper
  (prctl PR_SET_CHILD_SUBREAPER, Linux 3.4+): orphaned descendants are re-parented to it
  rather than to init, so they stay in its process tree and it reaps them once killed.

Being a subreaper also means the group members that outlive their parent during teardown (a
launcher's children) come to us rather than to init: teardown notes the run's processes before
it stops them and reaps those, so no zombies pile up in a long benchmark.

A supervisor killed outright (SIGKILL) cannot end anything; its run processes die of their
parent-death signal, but an escaped daemon does not. So each run process also carries its
supervisor's identity (SUPERVISOR_ENV: PID and start time, which a reused PID does not share),
and every orchestrate starts by ending the token carriers whose supervisor is gone
(end_orphans_of_dead_supervisors); those of a live supervisor are never touched.

Not caught: a descendant that replaces its whole environment (env -i) and escapes the group.
"""

from __future__ import annotations

import ctypes
import os
import signal
import time
import uuid

PR_SET_CHILD_SUBREAPER = 36  # <linux/prctl.h>
RUN_TOKEN_ENV = "SLAM_BENCH_RUN_TOKEN"
SUPERVISOR_ENV = "SLAM_BENCH_SUPERVISOR"  # "<pid>:<start time in clock ticks>"
REAP_WAIT_S = 2.0

_subreaper = False


def become_subreaper() -> bool:
    """Make this process the reaper of its orphaned descendants (idempotent); False where the
    kernel or libc does not offer it."""
    global _subreaper
    if _subreaper:
        return True
    try:
        # CDLL(None): the symbols already loaded into this process, libc's prctl among them;
        # find_library would start ldconfig for a name we already have.
        libc = ctypes.CDLL(None, use_errno=True)
        _subreaper = libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        _subreaper = False
    return _subreaper


def new_token() -> str:
    return uuid.uuid4().hex


def _start_time(pid: int) -> str | None:
    """Field 22 of /proc/<pid>/stat: with the PID, names one process for good."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            return fh.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def supervisor_id() -> str:
    """This process as a run's supervisor, for SUPERVISOR_ENV."""
    return f"{os.getpid()}:{_start_time(os.getpid())}"


def _environ(pid: int) -> dict[bytes, bytes] | None:
    try:
        with open(f"/proc/{pid}/environ", "rb") as fh:
            raw = fh.read()
    except OSError:  # gone, or another user's
        return None
    env = {}
    for item in raw.split(b"\0"):
        key, sep, value = item.partition(b"=")
        if sep:
            env[key] = value
    return env


def _pid_namespace(pid: int | str) -> str | None:
    try:
        return os.readlink(f"/proc/{pid}/ns/pid")
    except OSError:
        return None


def end_orphans_of_dead_supervisors() -> list[int]:
    """SIGKILL the run processes whose supervisor no longer exists; returns their PIDs.

    Only processes of this PID namespace: a benchmark in a container names its supervisor by
    the container's PIDs, which mean another process (or none) out here."""
    token_key, sup_key = RUN_TOKEN_ENV.encode(), SUPERVISOR_ENV.encode()
    me = os.getpid()
    own_namespace = _pid_namespace(me)
    orphans = []
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit() or int(entry.name) == me:
            continue
        if _pid_namespace(entry.name) != own_namespace:
            continue
        env = _environ(int(entry.name))
        if not env or token_key not in env or sup_key not in env:
            continue
        pid_text, _, started = env[sup_key].decode("ascii", "replace").partition(":")
        if not pid_text.isdigit() or _start_time(int(pid_text)) == started:
            continue  # its supervisor lives: its run is still going
        if _alive(int(entry.name)):
            orphans.append(int(entry.name))
    for pid in orphans:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            continue
    reap(orphans)
    return orphans


def carriers(token: str) -> list[int]:
    """PIDs of the live processes whose environment holds this run token."""
    needle = f"{RUN_TOKEN_ENV}={token}".encode()
    found = []
    me = os.getpid()
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit() or int(entry.name) == me:
            continue
        try:
            with open(f"/proc/{entry.name}/environ", "rb") as fh:
                env = fh.read()
        except OSError:  # gone, or another user's
            continue
        if needle in env.split(b"\0"):
            found.append(int(entry.name))
    return found


def end_carriers(token: str) -> list[int]:
    """SIGKILL every process still carrying the token, then reap those re-parented to us.
    Returns the PIDs killed. Repeats while new ones appear (a daemon may fork as it dies)."""
    killed: list[int] = []
    for _ in range(5):
        pids = [p for p in carriers(token) if p not in killed]
        if not pids:
            break
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            except (ProcessLookupError, PermissionError):
                continue
        reap(pids)
    return killed


def reap(pids: list[int]) -> None:
    """Wait for exactly these PIDs where they are (or became) our children, up to REAP_WAIT_S.
    Never waitpid(-1): that would take the exit statuses the run's own ManagedProcesses wait
    for, so the caller must not pass those either."""
    pending = set(pids)
    deadline = time.monotonic() + REAP_WAIT_S
    while pending and time.monotonic() < deadline:
        for pid in list(pending):
            try:
                done, _ = os.waitpid(pid, os.WNOHANG)
                if done == pid:
                    pending.discard(pid)
            except ChildProcessError:  # not ours: its parent (or init) reaps it
                if not _alive(pid):
                    pending.discard(pid)
        if pending:
            time.sleep(0.02)


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            state = fh.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")
