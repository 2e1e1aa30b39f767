"""Isolation of runs, with real processes: discovery-widening variables never reach a run's
processes and their sockets bind 127.0.0.1 only (ROS_STATIC_PEERS sent DDS packets out of the
external interface); a daemon the SLAM starts outside its process group ends with the run;
Fast DDS segments of processes killed outright are removed by the next orchestrate, those of
live processes never."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
from orchestrate_helpers import pin_domains, write_config

from slam_bench.errors import InputError
from slam_bench.orchestration import fastdds_shm
from slam_bench.orchestration.child_env import PROFILE_ENV, PROFILE_NAME, widens_discovery
from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.orchestration.processes import shm_files_in_use
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

REPO = Path(__file__).resolve().parents[2]
DAEMONISING = REPO / "test" / "fixtures" / "daemonising_slam.py"
DOMAIN_BASE = 97  # this file's ROS_DOMAIN_IDs: 97 (the benchmark), 98 and 99 (shm test)
LIMITS = {
    "startup_timeout_s": 90,
    "stall_timeout_sim_s": 20,
    "wall_timeout_s": 300,
    "final_map_grace_s": 3,
}
# What a user's shell may carry from other ROS work. All loopback or nonexistent: even if
# they leaked (as before), no packet may leave this machine.
WIDENING = {
    "ROS_STATIC_PEERS": "127.0.0.2",
    "ROS_DISCOVERY_SERVER": "127.0.0.3:11811",
    "ROS_SUPER_CLIENT": "TRUE",
    "FASTRTPS_DEFAULT_PROFILES_FILE": "/nonexistent.xml",
    "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    "CYCLONEDDS_URI": "file:///nonexistent.xml",
    "NDDS_DISCOVERY_PEERS": "127.0.0.4",
    "ROS_LOCALHOST_ONLY": "0",
}


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


class TreeWatcher(threading.Thread):
    """The environment and bound UDP addresses of every descendant of `root_pid`, sampled
    while the benchmark runs."""

    def __init__(self, root_pid: int) -> None:
        super().__init__(daemon=True)
        self.root_pid = root_pid
        self.envs: dict[int, dict[str, str]] = {}
        self.names: dict[int, str] = {}
        self.udp: dict[int, set[str]] = {}
        self.done = threading.Event()

    def run(self) -> None:
        while not self.done.wait(0.2):
            try:
                kids = psutil.Process(self.root_pid).children(recursive=True)
            except psutil.Error:
                continue
            for kid in kids:
                try:
                    if kid.pid not in self.envs:
                        self.envs[kid.pid] = kid.environ()
                        self.names[kid.pid] = " ".join(kid.cmdline()[:3])
                    addrs = {c.laddr.ip for c in kid.net_connections(kind="udp")}
                    self.udp.setdefault(kid.pid, set()).update(addrs)
                except psutil.Error:
                    continue

    def stop(self) -> None:
        self.done.set()
        self.join()


@pytest.fixture(scope="module")
def daemon_benchmark(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """One benchmark, run with discovery-widening variables set, whose SLAM starts a daemon."""
    tmp = tmp_path_factory.mktemp("isolation")
    cfg = write_config(
        tmp,
        {
            "iterations": 1,
            "jobs": 1,
            "limits": LIMITS,
            "sequences": [{"name": "synth", "synthetic": {"length": 6, "seed": 5}}],
            "algorithms": [{"name": "daemon", "command": [sys.executable, str(DAEMONISING)]}],
        },
    )
    out = tmp / "out"
    env = {
        **os.environ,
        **WIDENING,
        "PYTHONPATH": str(REPO),
        "SLAM_BENCH_DOMAIN_BASE": str(DOMAIN_BASE),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }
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
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=REPO,
    )
    watcher = TreeWatcher(proc.pid)
    watcher.start()
    pid_file = out / "synth" / "daemon" / "run-1" / "daemon.pid"
    daemon_pid = None
    alive_during_run = False
    try:
        deadline = time.monotonic() + 300
        while proc.poll() is None and time.monotonic() < deadline:
            if daemon_pid is None and pid_file.is_file():
                daemon_pid = int(pid_file.read_text())
                alive_during_run = _alive(daemon_pid)
            time.sleep(0.1)
        log = proc.communicate(timeout=300)[0]
    finally:
        watcher.stop()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    daemon_pid = daemon_pid or (int(pid_file.read_text()) if pid_file.is_file() else None)
    left_running = daemon_pid is not None and _alive(daemon_pid)
    if left_running:
        assert daemon_pid is not None
        os.kill(daemon_pid, signal.SIGKILL)  # do not leave it to the machine
    return {
        "code": proc.returncode,
        "log": log,
        "out": out,
        "watcher": watcher,
        "daemon_pid": daemon_pid,
        "alive_during_run": alive_during_run,
        "left_running": left_running,
    }


def test_children_get_no_discovery_widening_variables(daemon_benchmark: dict) -> None:
    b = daemon_benchmark
    assert b["code"] == 0, b["log"]
    (run,) = json.loads((b["out"] / layout.RESULTS_JSON).read_text())["runs"]
    assert run["status"] == "ok", b["log"]  # discovery works on loopback alone
    envs = b["watcher"].envs
    harness = {pid: env for pid, env in envs.items() if "ROS_DOMAIN_ID" in env}
    assert len(harness) >= 3, b["watcher"].names  # player, recorder (+ evaluator), SLAM
    profile = b["out"] / "synth" / "daemon" / "run-1" / layout.LOGS_DIR / PROFILE_NAME
    for pid, env in harness.items():
        leaked = {k: v for k, v in env.items() if WIDENING.get(k) == v}
        assert leaked == {}, (b["watcher"].names[pid], leaked)
        assert env["ROS_DOMAIN_ID"] == str(DOMAIN_BASE)
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
        assert env[PROFILE_ENV] == str(profile)
        assert sorted(k for k in env if widens_discovery(k)) == sorted(
            ["ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", PROFILE_ENV]
        )
    assert "127.0.0.1" in profile.read_text()


def test_children_bind_loopback_only(daemon_benchmark: dict) -> None:
    b = daemon_benchmark
    udp = b["watcher"].udp
    names = b["watcher"].names
    bound = {pid: addrs for pid, addrs in udp.items() if addrs}
    # every DDS participant: the player (lockstep: the recorder is a node of its process), the
    # SLAM, and the fixture's daemon
    assert len(bound) >= 2, (bound, names)
    wide = {names[pid]: addrs for pid, addrs in bound.items() if addrs != {"127.0.0.1"}}
    assert wide == {}, wide


def test_a_daemon_started_by_the_slam_ends_with_the_run(daemon_benchmark: dict) -> None:
    b = daemon_benchmark
    assert b["code"] == 0, b["log"]
    assert b["daemon_pid"] is not None and b["alive_during_run"], b["log"]
    assert not b["left_running"], "the SLAM's daemon outlived the run"
    run_json = json.loads((b["out"] / "synth" / "daemon" / "run-1" / layout.RUN_JSON).read_text())
    assert run_json["escaped_processes_killed"] >= 1
    assert run_json["status"] == "ok"


def test_a_daemon_left_by_an_orchestrator_killed_outright_ends_at_the_next_start(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGKILL leaves the orchestrator no teardown: its run processes die of their parent-death
    signal, the escaped daemon does not, until the next orchestrate ends it."""
    pin_domains(monkeypatch, DOMAIN_BASE)
    cfg = write_config(
        tmp_path / "first",
        {
            "iterations": 1,
            "jobs": 1,
            "rate": 1,
            "limits": LIMITS,
            "sequences": [{"name": "synth", "synthetic": {"length": 6, "seed": 5}}],
            "algorithms": [{"name": "daemon", "command": [sys.executable, str(DAEMONISING)]}],
        },
    )
    out = tmp_path / "out"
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
        env={**os.environ, "PYTHONPATH": str(REPO)},
        cwd=REPO,
        start_new_session=True,
    )
    pid_file = out / "synth" / "daemon" / "run-1" / "daemon.pid"
    daemon_pid = None
    try:
        deadline = time.monotonic() + 180
        while not pid_file.is_file():
            assert time.monotonic() < deadline and proc.poll() is None, "no daemon started"
            time.sleep(0.1)
        daemon_pid = int(pid_file.read_text())
        tree = psutil.Process(proc.pid).children(recursive=True)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 20
        while any(_alive(p.pid) for p in tree if p.pid != daemon_pid):
            assert time.monotonic() < deadline, "the run's processes outlived the orchestrator"
            time.sleep(0.1)
        time.sleep(0.5)
        assert _alive(daemon_pid)  # what the killed orchestrator could not end

        # the next benchmark: its sequence is unreadable, so it stops (exit 2) before any run
        # process starts, after the start-up clean-up this test is about
        broken = tmp_path / "broken.bag"
        broken.write_bytes(b"#ROSBAG V2.0\n" + os.urandom(2048))
        cfg2 = write_config(
            tmp_path / "second",
            {
                "iterations": 1,
                "sequences": [{"name": "broken", "path": str(broken)}],
                "algorithms": ["odom_slam"],
            },
        )
        text = io.StringIO()
        with pytest.raises(InputError, match="broken"):
            orchestrate(load_config(cfg2), tmp_path / "out2", out=text, report=False)
        assert "ended 1 processes left running" in text.getvalue(), text.getvalue()
        deadline = time.monotonic() + 5
        while _alive(daemon_pid):
            assert time.monotonic() < deadline, "the daemon survived the next start"
            time.sleep(0.1)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        if daemon_pid is not None and _alive(daemon_pid):
            os.kill(daemon_pid, signal.SIGKILL)


# ---------------------------------------------------------------------------------------------

NODE = (
    "import rclpy, sys; rclpy.init(); node = rclpy.create_node('shm_probe');"
    " print('ready', flush=True); rclpy.spin(node)"
)


def _ros_node(domain: int) -> subprocess.Popen:
    """A real rclpy process with Fast DDS's default transports (shared memory included)."""
    env = {k: v for k, v in os.environ.items() if not widens_discovery(k)}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen(
        [sys.executable, "-c", NODE], stdout=subprocess.PIPE, text=True, env=env
    )


def _shm_files(pid: int) -> set[str]:
    """The /dev/shm files of this process (mapped or open)."""
    files: set[str] = set()
    with open(f"/proc/{pid}/maps", encoding="utf-8", errors="replace") as fh:
        for line in fh:
            i = line.find("/dev/shm/fastrtps")
            if i >= 0:
                files.add(line[i:].strip())
    for fd in os.scandir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(fd.path)
        except OSError:
            continue
        if target.startswith("/dev/shm/fastrtps"):
            files.add(target)
    return files


def _wait_segments(proc: subprocess.Popen) -> set[str]:
    assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        files = _shm_files(proc.pid)
        if any(Path(f).name.endswith("_el") for f in files):
            return files
        time.sleep(0.1)
    raise AssertionError("the node never created its Fast DDS segment")


def test_the_next_start_removes_segments_of_dead_owners_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)
    monkeypatch.setattr(fastdds_shm, "MIN_AGE_S", 0.3)  # instead of waiting 10 s
    live = _ros_node(DOMAIN_BASE + 2)
    dead = None
    try:
        live_files = _wait_segments(live)
        # Another benchmark ending on this machine may remove the dead node's files first
        # (each run removes unused files newer than its start): then try again.
        for _attempt in range(4):
            dead = _ros_node(DOMAIN_BASE + 1)
            dead_files = _wait_segments(dead)
            dead.kill()  # SIGKILL: it cannot remove its segments
            dead.wait()
            time.sleep(0.4)
            in_use = shm_files_in_use()
            orphaned = {f for f in dead_files if f not in in_use}
            own = {f for f in orphaned if "_port" not in f}  # its own segment and lock
            if own and all(Path(f).exists() for f in own):
                break
        else:
            raise AssertionError(f"the dead node's files vanished before the test: {dead_files}")
        assert all(Path(f).exists() for f in live_files)

        # a benchmark that starts no run process: its sequence is unreadable (exit 2), which it
        # finds after the start-up clean-up
        broken = tmp_path / "broken.bag"
        broken.write_bytes(b"#ROSBAG V2.0\n" + os.urandom(2048))
        cfg = write_config(
            tmp_path,
            {
                "iterations": 1,
                "sequences": [{"name": "broken", "path": str(broken)}],
                "algorithms": ["odom_slam"],
            },
        )
        text = io.StringIO()
        with pytest.raises(InputError, match="broken"):
            orchestrate(load_config(cfg), tmp_path / "out", out=text, report=False)
        assert "Fast DDS shared-memory files" in text.getvalue(), text.getvalue()

        assert [f for f in orphaned if Path(f).exists()] == []
        assert [f for f in live_files if not Path(f).exists()] == []
        assert live.poll() is None
    finally:
        for p in (dead, live):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


SUBREAPER_PROBE = r"""
import json, os, subprocess, sys, time
from slam_bench.orchestration.subreaper import (RUN_TOKEN_ENV, become_subreaper, carriers,
                                                end_carriers, new_token, reap)
assert become_subreaper()
token = new_token()
daemon = ("import os, sys, time\n"
          "if os.fork(): os.wait(); sys.exit(0)\n"
          "os.setsid()\n"
          "if os.fork(): os._exit(0)\n"
          "print(os.getpid(), flush=True); time.sleep(300)\n")
child = subprocess.Popen([sys.executable, "-c", daemon], stdout=subprocess.PIPE, text=True,
                         env={**os.environ, RUN_TOKEN_ENV: token})
pid = int(child.stdout.readline())
child.wait()
time.sleep(0.2)
ppid = int(open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[1])
found = carriers(token)
killed = end_carriers(token)
# A launcher whose child is in its group: teardown kills the launcher first, the child comes
# to us, then the group kill makes it our zombie, which reap() must collect.
launcher = subprocess.Popen([sys.executable, "-c", "import subprocess, sys, time;"
                             " p = subprocess.Popen(['sleep', '300']); print(p.pid, flush=True);"
                             " time.sleep(300)"], stdout=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, RUN_TOKEN_ENV: token})
member = int(launcher.stdout.readline())
end = time.monotonic() + 5  # seen once in CI (two test workers) as not yet listed: look again
while True:
    others = [p for p in carriers(token) if p != launcher.pid]
    if member in others or time.monotonic() > end:
        break
    time.sleep(0.05)
launcher.kill(); launcher.wait(); time.sleep(0.2)
os.killpg(launcher.pid, 9); time.sleep(0.2)
state = open(f"/proc/{member}/stat").read().rsplit(")", 1)[1].split()[0]
reap(others)
print(json.dumps({"me": os.getpid(), "daemon": pid, "ppid": ppid, "found": found,
                  "killed": killed, "gone": not os.path.exists(f"/proc/{pid}"),
                  "member_state": state, "member_gone": not os.path.exists(f"/proc/{member}"),
                  "others": others, "member": member}))
"""


def test_an_escaped_daemon_is_reparented_to_the_supervisor_then_ended_and_reaped() -> None:
    done = subprocess.run(
        [sys.executable, "-c", SUBREAPER_PROBE],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout)
    assert got["ppid"] == got["me"]  # the orphan came to the subreaper, not to init
    assert got["found"] == [got["daemon"]] and got["killed"] == [got["daemon"]]
    assert got["gone"]  # killed and reaped: not even a zombie is left
    assert got["others"] == [got["member"]] and got["member_state"] == "Z"
    assert got["member_gone"]  # the orphaned group member's zombie was reaped too
