"""Two benchmarks on one machine: machine-wide ROS_DOMAIN_ID leases (two orchestrates with the
same domain_base cross-talked, both "ok" with ATE ~94 m) and one orchestrator per output folder
(a second one on the same --output deleted the first one's running folder)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from orchestrate_helpers import pin_domains, write_config

from slam_bench import protocol
from slam_bench.errors import ConfigError
from slam_bench.orchestration.domain_lease import DomainLease, holders
from slam_bench.orchestration.output_lock import OutputLock
from slam_bench.results import layout

REPO = Path(__file__).resolve().parents[2]
DOMAIN_BASE = 90  # this file's ROS_DOMAIN_IDs: 90..94 (two benchmarks of two jobs, then 94)
LIMITS = {
    "startup_timeout_s": 90,
    "stall_timeout_sim_s": 20,
    "wall_timeout_s": 300,
    "final_map_grace_s": 3,
}
SYNTH = {"name": "synth", "synthetic": {"length": 6, "seed": 5}}
ODOM = [{"name": "odom", "builtin": "odom_slam"}]


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def _cmd(cfg: Path, out: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "slam_bench",
        "orchestrate",
        str(cfg),
        "--output",
        str(out),
        "--no-report",
    ]


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def _runs(out: Path) -> list[dict]:
    return json.loads((out / layout.RESULTS_JSON).read_text())["runs"]


def _playing(stats: Path) -> bool:
    try:
        return json.loads(stats.read_text()).get("state") == "playing"
    except (OSError, ValueError):
        return False


def _domain_ids(out: Path) -> set[int]:
    return {
        json.loads((out / r["dir"] / layout.RUN_JSON).read_text())["domain_id"] for r in _runs(out)
    }


def test_leases_skip_ids_held_elsewhere_and_start_at_the_base() -> None:
    first = DomainLease(DOMAIN_BASE, 2, owner="first")
    second = DomainLease(DOMAIN_BASE, 2, owner="second")
    try:
        assert first.acquire() == [DOMAIN_BASE, DOMAIN_BASE + 1]
        assert second.acquire() == [DOMAIN_BASE + 2, DOMAIN_BASE + 3]
        held = holders()
        assert held[DOMAIN_BASE] == f"{os.getpid()} first"
        assert held[DOMAIN_BASE + 3] == f"{os.getpid()} second"
        first.release()
        assert DOMAIN_BASE not in holders()
        with DomainLease(DOMAIN_BASE, 1) as again:
            assert again == [DOMAIN_BASE]  # freed ids are leased again, from the base
    finally:
        first.release()
        second.release()


@pytest.mark.e2e
def test_a_lease_held_by_another_process_is_skipped() -> None:
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from slam_bench.orchestration.domain_lease"
            " import DomainLease; DomainLease(int(sys.argv[1]), 1, owner='other').acquire();"
            " print('held', flush=True); time.sleep(60)",
            str(DOMAIN_BASE),
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=_env(),
        cwd=REPO,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with DomainLease(DOMAIN_BASE, 1) as ids:
            assert ids == [DOMAIN_BASE + 1]
        assert holders()[DOMAIN_BASE] == f"{holder.pid} other"
    finally:
        holder.kill()
        holder.wait()
    with DomainLease(DOMAIN_BASE, 1) as ids:  # the kernel dropped the dead holder's lock
        assert ids == [DOMAIN_BASE]


def test_a_full_range_is_one_clear_error() -> None:
    top = DomainLease(101, 1)
    top.acquire()
    try:
        with pytest.raises(ConfigError, match=r"no free ROS_DOMAIN_ID in 101\.\.101"):
            DomainLease(101, 1).acquire()
    finally:
        top.release()


def test_the_output_lock_names_its_holder(tmp_path: Path) -> None:
    with OutputLock(tmp_path):
        with pytest.raises(ConfigError) as err:
            OutputLock(tmp_path).acquire()
    assert f"(PID {os.getpid()})" in str(err.value) and str(tmp_path) in str(err.value)
    with OutputLock(tmp_path):  # released: the next one gets it
        pass


@pytest.mark.e2e
def test_two_benchmarks_with_the_same_config_at_once_match_one_alone(tmp_path: Path) -> None:
    alone_cfg = write_config(
        tmp_path / "alone",
        {"iterations": 1, "jobs": 1, "limits": LIMITS, "sequences": [SYNTH], "algorithms": ODOM},
    )
    alone = subprocess.run(
        _cmd(alone_cfg, tmp_path / "out-alone"),
        capture_output=True,
        text=True,
        env=_env(),
        cwd=REPO,
        timeout=400,
    )
    assert alone.returncode == 0, alone.stdout + alone.stderr
    (reference,) = _runs(tmp_path / "out-alone")
    assert reference["status"] == "ok", reference

    cfg = write_config(
        tmp_path / "pair",
        {"iterations": 2, "jobs": 2, "limits": LIMITS, "sequences": [SYNTH], "algorithms": ODOM},
    )
    outs = [tmp_path / "out-a", tmp_path / "out-b"]
    procs = [
        subprocess.Popen(
            _cmd(cfg, out),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=_env(),
            cwd=REPO,
        )
        for out in outs
    ]
    try:
        logs = [p.communicate(timeout=600)[0] for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    for p, log in zip(procs, logs):
        assert p.returncode == 0, log
    domains = [_domain_ids(out) for out in outs]
    assert not domains[0] & domains[1], domains  # never one domain for both benchmarks
    assert domains[0] | domains[1] == set(range(DOMAIN_BASE, DOMAIN_BASE + 4)), domains
    for out, log in zip(outs, logs):
        runs = _runs(out)
        assert [r["status"] for r in runs] == ["ok", "ok"], log
        for r in runs:  # the same metrics as alone: nothing heard from the other benchmark
            assert r["metrics"]["ate_rmse"] == pytest.approx(
                reference["metrics"]["ate_rmse"], abs=1e-3
            ), log
            assert r["resources"]["scans_processed"] == reference["resources"]["scans_processed"]


@pytest.mark.e2e
def test_a_second_orchestrate_on_the_same_folder_fails_at_once(tmp_path: Path) -> None:
    cfg = write_config(
        tmp_path,
        {
            "iterations": 1,
            "jobs": 1,
            "rate": 1,
            "limits": LIMITS,
            "sequences": [SYNTH],
            "algorithms": ODOM,
        },
    )
    out = tmp_path / "out"
    first = subprocess.Popen(
        _cmd(cfg, out),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=_env(),
        cwd=REPO,
    )
    try:
        stats = out / "synth" / "odom" / "run-1" / layout.LOGS_DIR / protocol.PLAYER_STATS
        deadline = time.monotonic() + 120
        while not _playing(stats):  # rate 1: it plays for several seconds from here
            assert time.monotonic() < deadline and first.poll() is None, "first never played"
            time.sleep(0.05)
        started = time.monotonic()
        second = subprocess.run(
            _cmd(cfg, out), capture_output=True, text=True, env=_env(), cwd=REPO, timeout=60
        )
        took = time.monotonic() - started
        assert second.returncode == 2, second.stdout + second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and f"PID {first.pid}" in lines[0] and str(out) in lines[0], lines
        assert "[start]" not in second.stdout
        assert took < 20, took  # at once: no waiting on the first one
        log = first.communicate(timeout=400)[0]
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert first.returncode == 0, log
    (run,) = _runs(out)
    assert run["status"] == "ok", log  # its folder was left alone
    assert (out / run["dir"] / layout.TRAJECTORY).is_file()
