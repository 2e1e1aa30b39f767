"""ManagedProcess, the way every run process is started: a missing executable is a one-line
RunError, and a child dies with its parent even when the parent is killed outright."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from slam_bench.errors import RunError
from slam_bench.orchestration.processes import SETPRIV, ManagedProcess

REPO = Path(__file__).resolve().parents[2]


def test_missing_executable_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(RunError, match=r"cannot start slam \(no-such-slam-binary\)"):
        ManagedProcess("slam", ["no-such-slam-binary"], dict(os.environ), tmp_path).start()
    with pytest.raises(RunError, match="cannot start slam"):
        ManagedProcess("slam", [str(tmp_path / "missing.sh")], dict(os.environ), tmp_path).start()


@pytest.mark.e2e
def test_exit_code_and_cpu_time_are_the_commands_own(tmp_path: Path) -> None:
    p = ManagedProcess(
        "busy",
        [
            sys.executable,
            "-c",
            "import time\nt=time.process_time()\n"
            "while time.process_time()-t<0.3: pass\nraise SystemExit(7)",
        ],
        dict(os.environ),
        tmp_path,
    ).start()
    while p.poll() is None:
        time.sleep(0.02)
    assert p.returncode == 7 and p.cpu_seconds is not None and p.cpu_seconds >= 0.3
    assert p.argv[0] == sys.executable  # recorded as given, without the setpriv prefix


@pytest.mark.e2e
def test_a_peak_in_the_last_instant_is_the_childs_own(tmp_path: Path) -> None:
    """A child that touches more memory than the orchestrator ever held and exits at once (no
    sampler sees it) gets that peak from wait4; one smaller than what it could have inherited
    gets None, not the orchestrator's size."""
    import resource

    mine = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    big = mine + 150 * 2**20
    p = ManagedProcess(
        "big", [sys.executable, "-c", f"b = b'x' * {big}"], dict(os.environ), tmp_path
    ).start()
    small = ManagedProcess("small", ["true"], dict(os.environ), tmp_path).start()
    for proc in (p, small):
        while proc.poll() is None:
            time.sleep(0.02)
    assert p.own_peak_rss_bytes is not None and p.own_peak_rss_bytes >= big
    assert p.describe()["own_peak_rss_bytes"] == p.own_peak_rss_bytes
    assert small.peak_rss_bytes is not None and small.own_peak_rss_bytes is None


@pytest.mark.e2e
@pytest.mark.skipif(SETPRIV is None, reason="util-linux setpriv is not installed")
def test_child_dies_when_its_parent_is_killed_outright(tmp_path: Path) -> None:
    parent = textwrap.dedent(f"""
        import os, sys, time
        from pathlib import Path
        from slam_bench.orchestration.processes import ManagedProcess
        p = ManagedProcess("sleeper", ["sleep", "60"], dict(os.environ), Path({str(tmp_path)!r}))
        print(p.start().pid, flush=True)
        time.sleep(60)
    """)
    proc = subprocess.Popen(
        [sys.executable, "-c", parent],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        start_new_session=True,
    )
    assert proc.stdout is not None
    child = int(proc.stdout.readline())
    try:
        # setpriv sets the signal, then execs the command: wait for the exec, or a parent killed
        # within that first millisecond (which a loaded CI machine stretches) races it.
        deadline = time.monotonic() + 10
        while psutil.Process(child).cmdline()[:1] != ["sleep"]:
            assert time.monotonic() < deadline, psutil.Process(child).cmdline()
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                if psutil.Process(child).status() == psutil.STATUS_ZOMBIE:
                    break
            except psutil.NoSuchProcess:
                break
            time.sleep(0.05)
        else:
            pytest.fail(f"child {child} outlived its killed parent")
    finally:
        try:
            os.killpg(child, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_missing_executable_with_capped_logs_leaves_no_thread(tmp_path: Path) -> None:
    import threading

    before = threading.active_count()
    with pytest.raises(RunError, match="cannot start slam"):
        ManagedProcess(
            "slam", ["no-such-slam-binary"], dict(os.environ), tmp_path, output_limit_bytes=100
        ).start()
    assert threading.active_count() == before


@pytest.mark.e2e
def test_capped_logs_keep_head_and_tail_and_the_reason_its_last_lines(tmp_path: Path) -> None:
    """A child that prints far more than output_limit_bytes: each log keeps the first and last
    halves with a line saying how much was dropped; the stderr tail (a run's reason) is the
    child's last lines, and a daemon it leaves holding the pipe does not hold close() up."""
    script = textwrap.dedent(
        """
        import subprocess, sys
        for i in range(2000):
            print(f"out {i:04d} " + "o" * 90, flush=True)
            print(f"err {i:04d} " + "e" * 90, file=sys.stderr, flush=True)
        print("the last words", file=sys.stderr, flush=True)
        subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
        sys.exit(3)
        """
    )
    proc = ManagedProcess(
        "slam", [sys.executable, "-c", script], dict(os.environ), tmp_path, output_limit_bytes=4000
    ).start()
    assert proc.wait(30) == 3
    assert proc.stderr_tail(lines=2) == f"err 1999 {'e' * 90} | the last words"
    t0 = time.monotonic()
    proc.kill_group()  # the sleeping daemon, which holds the pipes too
    proc.close_logs()
    assert time.monotonic() - t0 < 5
    out = proc.describe()["output"]
    assert out["stdout"] == {"bytes": 2000 * 100, "dropped_bytes": 2000 * 100 - 4000}
    kept = proc.stdout_path.read_bytes()
    head, _, rest = kept.partition(b"\n[slam_bench: 196000 bytes of output dropped here")
    assert head == b"".join(f"out {i:04d} {'o' * 90}\n".encode() for i in range(20))
    assert rest.endswith(b"".join(f"out {i:04d} {'o' * 90}\n".encode() for i in range(1980, 2000)))
    assert proc.describe()["output"]["stderr"]["bytes"] == 2000 * 100 + len("the last words\n")
