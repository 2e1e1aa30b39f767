"""Faults in the matrix, with real processes: a SLAM that crashes, hangs or never publishes a
map, and the orchestrator itself killed mid-benchmark then resumed. Each fault
must end only its own run, be recorded with its reason, and leave no process behind."""

from __future__ import annotations

import io
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
from orchestrate_helpers import FAULTY, pin_domains, write_config

from slam_bench import protocol
from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.orchestration.processes import clean_fastdds_shm, shm_files_in_use
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

REPO = Path(__file__).resolve().parents[2]
DOMAIN_BASE = 56  # this file's ROS_DOMAIN_IDs: 56..57
# Generous for the runs that must be ok on a loaded 2-core machine; the faulty ones still end.
LIMITS = {
    "startup_timeout_s": 60,
    "stall_timeout_sim_s": 12,
    "wall_timeout_s": 180,
    "final_map_grace_s": 2,
}
SYNTH = {"name": "synth", "synthetic": {"length": 6, "seed": 5}}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def faulty(mode: str, *extra: str) -> dict:
    return {"name": f"faulty_{mode}", "command": [sys.executable, str(FAULTY), mode, *extra]}


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def group_members(pgid: int) -> list[int]:
    out = []
    for p in psutil.process_iter(["pid"]):
        try:
            if os.getpgid(p.pid) == pgid and alive(p.pid):
                out.append(p.pid)
        except (ProcessLookupError, psutil.NoSuchProcess):
            continue
    return out


def shm_of(pids: list[int]) -> set[str]:
    """The Fast DDS shared-memory files these processes have mapped right now."""
    found: set[str] = set()
    for pid in pids:
        try:
            with open(f"/proc/{pid}/maps", encoding="utf-8", errors="replace") as fh:
                for line in fh:
                    i = line.find("/dev/shm/")
                    if i >= 0 and "fastrtps" in line:
                        found.add(line[i:].strip().removesuffix(" (deleted)"))
        except OSError:
            continue
    return found


class ShmWatcher(threading.Thread):
    """Collects the shared-memory files our child processes map while a benchmark runs, so
    that afterwards we check exactly those, not files of other users of this machine."""

    def __init__(self, root_pid: int) -> None:
        super().__init__(daemon=True)
        self.root_pid = root_pid
        self.seen: set[str] = set()
        self.done = threading.Event()

    def run(self) -> None:
        while not self.done.wait(0.3):
            try:
                kids = psutil.Process(self.root_pid).children(recursive=True)
            except psutil.Error:
                continue
            self.seen |= shm_of([k.pid for k in kids])

    def leftovers(self) -> list[str]:
        """Files our processes used that still exist although no live process uses them.
        The low well-known port files (fastrtps_port7000...) are shared by every domain and
        legitimately stay while any ROS process on the machine runs: not ours to judge."""
        self.done.set()
        self.join()
        used = shm_files_in_use()
        return sorted(
            p
            for p in self.seen
            if Path(p).exists() and p not in used and not re.search(r"fastrtps_port7\d\d\d($|_)", p)
        )


def test_faults_end_only_their_own_runs(tmp_path: Path) -> None:
    # A corrupt bag is an input error before any run now (test_bad_inputs.py), not a fault.
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [
            {"name": "odom", "builtin": "odom_slam"},
            faulty("crash", "--after", "15"),
            faulty("hang", "--after", "15"),
            faulty("nomap"),
        ],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    watcher = ShmWatcher(os.getpid())
    watcher.start()
    code = orchestrate(load_config(write_config(tmp_path, doc)), out, out=text, report=False)
    log = text.getvalue()
    assert code == 0, log
    runs = {
        (r["sequence"], r["algorithm"]): r
        for r in json.loads((out / layout.RESULTS_JSON).read_text())["runs"]
    }
    assert len(runs) == 4, log

    assert runs["synth", "odom"]["status"] == "ok", log

    crash = runs["synth", "faulty_crash"]
    assert crash["status"] == "failed"
    assert "exited with code 3" in crash["reason"]
    assert "simulated crash after 15 scans" in crash["reason"]  # the stderr tail
    assert crash["exit_codes"]["slam"] == 3

    hang = runs["synth", "faulty_hang"]
    assert hang["status"] in ("timeout", "failed") and hang["reason"], log
    hang_dir = out / "synth" / "faulty_hang" / "run-1"
    run_json = json.loads((hang_dir / layout.RUN_JSON).read_text())
    slam_pid = run_json["processes"]["slam"]["pid"]
    assert "SIGKILL" in run_json["processes"]["slam"]["signals_sent"]  # it ignored INT/TERM
    stderr = (hang_dir / "logs" / "slam.stderr.log").read_text()
    child_pid = int(stderr.split("child pid ")[1].split(")")[0])
    assert not alive(slam_pid) and not alive(child_pid)
    assert group_members(slam_pid) == []
    # the recorder runs in the harness process with the player, and still wrote its files
    state = json.loads((hang_dir / "logs" / "recorder.state.json").read_text())
    assert state["done"] is True and state["poses"] >= 15, state
    assert (hang_dir / layout.TRAJECTORY).is_file()

    nomap = runs["synth", "faulty_nomap"]
    assert nomap["status"] == "failed" and "no map" in nomap["reason"]

    assert "Runs not ok:" in log and "synth/faulty_crash/run-1: failed" in log
    # Runs use no shared memory (child_env.py: the loopback Fast DDS profile has only UDP on
    # 127.0.0.1), so none can be left behind.
    assert watcher.seen == set() and watcher.leftovers() == []


def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def _kill_everything_under(pid: int) -> None:
    """After a failed assertion: SIGKILL the orchestrator and every run's process group, which
    would otherwise go on loading the machine for the tests that follow."""
    try:
        tree = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        tree = []
    for p in tree:
        try:
            os.killpg(os.getpgid(p.pid), signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _playing(stats: Path) -> bool:
    try:
        return json.loads(stats.read_text()).get("state") == "playing"
    except (OSError, ValueError):
        return False


def _finished(out: Path) -> list[dict]:
    try:
        return json.loads((out / layout.RESULTS_JSON).read_text())["runs"]
    except (OSError, ValueError, KeyError):
        return []


def test_sigterm_mid_benchmark_then_resume(tmp_path: Path) -> None:
    # rate 1: each run plays for ~6 s, so the second is surely still playing at the SIGTERM
    doc = {
        "iterations": 3,
        "jobs": 1,
        "rate": 1,
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    cfg = write_config(tmp_path, doc)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [
        sys.executable,
        "-m",
        "slam_bench",
        "orchestrate",
        str(cfg),
        "--output",
        str(out),
        "--no-report",
    ]
    log_path = tmp_path / "first.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=REPO)
    watcher = ShmWatcher(proc.pid)
    watcher.start()
    try:
        _wait_for(
            lambda: any(r["status"] == "ok" for r in _finished(out)), 120, "the first run to finish"
        )
        _wait_for(lambda: log_path.read_text().count("[start]") >= 2, 30, "the second run")
        stats = out / "synth" / "odom" / "run-2" / layout.LOGS_DIR / protocol.PLAYER_STATS
        _wait_for(lambda: _playing(stats), 60, "the second run to play")
        tree = psutil.Process(proc.pid).children(recursive=True)
        assert len(tree) >= 2, log_path.read_text()  # the harness (player, recorder), the SLAM
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=90) == 143, log_path.read_text()
    finally:
        if proc.poll() is None:
            _kill_everything_under(proc.pid)
    leftovers = [p.pid for p in tree if alive(p.pid)]
    assert leftovers == [], log_path.read_text()
    # Runs use no shared memory (child_env.py: the loopback Fast DDS profile has only UDP on
    # 127.0.0.1), so none can be left behind.
    assert watcher.seen == set() and watcher.leftovers() == []
    first = _finished(out)
    done = [r for r in first if r["status"] == "ok"]
    assert len(done) == 1 and done[0]["iteration"] == 1
    stopped = [r for r in first if r["iteration"] == 2]
    assert stopped and stopped[0]["status"] == "failed"
    assert "stopped" in stopped[0]["reason"]
    assert not any(r["iteration"] == 3 for r in first)  # never launched
    run1_json = out / "synth" / "odom" / "run-1" / layout.RUN_JSON
    mtime = run1_json.stat().st_mtime_ns

    second = subprocess.run(
        [*cmd, "--resume"], capture_output=True, text=True, env=env, cwd=REPO, timeout=240
    )
    assert second.returncode == 0, second.stdout + second.stderr
    assert "synth/odom/run-1" in second.stdout and "reused (--resume)" in second.stdout
    assert second.stdout.count("[start]") == 2  # runs 2 and 3 only
    final = _finished(out)
    assert [(r["iteration"], r["status"], r["reused"]) for r in final] == [
        (1, "ok", True),
        (2, "ok", False),
        (3, "ok", False),
    ]
    assert run1_json.stat().st_mtime_ns == mtime  # the reused run was not touched


def test_orchestrate_killed_outright_takes_its_runs_with_it(tmp_path: Path) -> None:
    """SIGKILL leaves the orchestrator no chance to tear down; the parent-death signal every
    run process is started with (processes.py) must end them anyway."""
    doc = {
        "iterations": 1,
        "jobs": 1,
        "rate": 1,
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    cfg = write_config(tmp_path, doc)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    started = time.time()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "slam_bench",
            "orchestrate",
            str(cfg),
            "--output",
            str(out),
            "--no-report",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        cwd=REPO,
        start_new_session=True,
    )
    tree: list[psutil.Process] = []
    try:
        stats = out / "synth" / "odom" / "run-1" / layout.LOGS_DIR / protocol.PLAYER_STATS
        _wait_for(lambda: _playing(stats), 90, "the run to play")
        tree = psutil.Process(proc.pid).children(recursive=True)
        assert len(tree) >= 2  # the harness (player, recorder), the SLAM
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        _wait_for(
            lambda: not any(alive(p.pid) for p in tree),
            20,
            "the run's processes to die with the orchestrator",
        )
    finally:
        _kill_everything_under(proc.pid)
        for p in tree:
            if alive(p.pid):
                os.killpg(os.getpgid(p.pid), signal.SIGKILL)
        # Killed processes cannot remove their Fast DDS segments and the orchestrator that
        # would have is dead too: clean up as it would (what no live process uses any more).
        clean_fastdds_shm(started)


def test_disk_full_mid_benchmark_keeps_earlier_results(tmp_path: Path) -> None:
    """The output folder is a 400 MiB tmpfs in a private mount namespace; once the first run
    has finished the test fills it. The orchestrator must stop with a clear error, exit 1,
    and results.json must still be complete JSON with the first run in it."""
    import shutil

    if shutil.which("unshare") is None:
        pytest.skip("unshare is not available")
    probe = subprocess.run(
        ["unshare", "-m", "sh", "-c", f"mount -t tmpfs -o size=1m tmpfs {tmp_path}"],
        capture_output=True,
    )
    if probe.returncode != 0:
        pytest.skip("no permission to mount a tmpfs in a private mount namespace")
    doc = {
        "iterations": 3,
        "jobs": 1,
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    cfg = write_config(tmp_path / "cfg", doc)
    out, keep = tmp_path / "full", tmp_path / "keep"
    out.mkdir()
    keep.mkdir()
    script = (
        'mount -t tmpfs -o size=400m tmpfs "$0" || exit 99; '
        '"$1" -m slam_bench orchestrate "$2" --output "$0" --no-report; rc=$?; '
        'cp "$0/results.json" "$3/" 2>/dev/null; exit $rc'
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        ["unshare", "-m", "sh", "-c", script, str(out), sys.executable, str(cfg), str(keep)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=REPO,
        start_new_session=True,
    )
    inside = Path(f"/proc/{proc.pid}/root") / out.relative_to("/")
    try:
        _wait_for(
            lambda: any(r["status"] == "ok" for r in _finished(inside)),
            120,
            "the first run to finish",
        )
        with open(inside / "filler", "wb") as fh:
            try:
                while True:
                    fh.write(b"\0" * (1 << 20))
                    fh.flush()
            except OSError:
                pass
        stdout, _ = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            _kill_everything_under(proc.pid)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 1, stdout
    error = [ln for ln in stdout.splitlines() if ln.startswith("orchestrate: error:")]
    assert len(error) == 1 and "the disk holding" in error[0] and "is full" in error[0], stdout
    assert "results saved before this are intact" in error[0]
    runs = json.loads((keep / layout.RESULTS_JSON).read_text())["runs"]
    assert runs[0]["iteration"] == 1 and runs[0]["status"] == "ok"


def test_output_folder_deleted_mid_benchmark_stops_with_exit_1(tmp_path: Path) -> None:
    """The output folder removed while a run plays: the orchestrator must not go on failing
    the remaining runs into a recreated folder (without runs.sqlite or its lock) and exit 0,
    but stop with exit 1 and one line saying so, and leave the folder deleted."""
    import shutil

    doc = {
        "iterations": 3,
        "jobs": 1,
        "rate": 1,  # each run plays for ~6 s: the first is surely still playing at the removal
        "limits": LIMITS,
        "sequences": [SYNTH],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    cfg = write_config(tmp_path / "cfg", doc)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "slam_bench", "orchestrate", str(cfg), "--output", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--no-report", "--progress", "plain"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=REPO,
        start_new_session=True,
    )
    try:
        stats = out / "synth" / "odom" / "run-1" / "logs" / protocol.PLAYER_STATS
        _wait_for(lambda: _playing(stats), 120, "the first run to play")
        shutil.rmtree(out)
        stdout, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            _kill_everything_under(proc.pid)
            proc.wait()
    assert proc.returncode == 1, stdout
    errors = [ln for ln in stdout.splitlines() if "error" in ln]
    assert len(errors) == 1, stdout
    assert errors[0] == (
        f"orchestrate: error: the output folder {out} was deleted while the benchmark ran; stopped"
    ), stdout
    assert "[start] synth/odom/run-2" not in stdout, stdout  # no run started after it
    assert not out.exists(), sorted(str(p) for p in out.rglob("*"))
