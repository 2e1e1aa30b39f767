"""The Dask executor on a loopback LocalCluster: the same matrix gives the same statuses and
(within run-to-run variation) the same metrics as the local executor; a stop reaches the runs
on the workers; a worker that cannot see the output folder sends the run folder back (or, with
dask_results: shared, fails the run saying so)."""

from __future__ import annotations

import io
import json
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

import psutil
import pytest
import yaml
from orchestrate_helpers import FAULTY, pin_domains

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN_BASE = 62  # this file's ROS_DOMAIN_IDs: 62..63
# Generous: the first runs of a fresh checkout compile the numba kernels on a loaded machine.
LIMITS = {
    "startup_timeout_s": 60,
    "stall_timeout_sim_s": 12,
    "wall_timeout_s": 180,
    "final_map_grace_s": 2,
}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True, dashboard_address=None
    ) as c:
        yield c


def config(tmp_path: Path, **top) -> Path:
    import sys

    doc = {
        "iterations": 2,
        "jobs": 2,
        "limits": LIMITS,
        "sequences": [{"name": "synth", "synthetic": {"length": 6, "seed": 7}}],
        "algorithms": [
            {"name": "odom", "builtin": "odom_slam"},
            {"name": "crash", "command": [sys.executable, str(FAULTY), "crash", "--after", "10"]},
        ],
        **top,
    }
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def runs_of(out: Path) -> dict[tuple[str, int], dict]:
    doc = json.loads((out / layout.RESULTS_JSON).read_text())
    return {(r["algorithm"], r["iteration"]): r for r in doc["runs"]}


def test_cluster_listens_on_loopback_only(cluster) -> None:
    pids = [psutil.Process().pid] + [p.pid for p in psutil.Process().children(recursive=True)]
    listening = [
        getattr(c.laddr, "ip", None)
        for c in psutil.net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN and c.pid in pids
    ]
    assert listening and set(listening) <= {"127.0.0.1"}


def test_dask_matches_local(tmp_path: Path, cluster) -> None:
    cfg = load_config(config(tmp_path))
    local_out, dask_out = tmp_path / "local", tmp_path / "dask"
    log = io.StringIO()
    assert orchestrate(cfg, local_out, out=log, report=False) == 0, log.getvalue()
    dcfg = cfg.with_overrides(executor="dask", scheduler=cluster.scheduler_address)
    assert orchestrate(dcfg, dask_out, out=log, report=False) == 0, log.getvalue()
    local, remote = runs_of(local_out), runs_of(dask_out)
    assert set(local) == set(remote) and len(local) == 4
    for key, lr in local.items():
        rr = remote[key]
        assert lr["status"] == rr["status"], (key, lr["reason"], rr["reason"])
        assert rr["dir"] == f"synth/{key[0]}/run-{key[1]}"
        assert (dask_out / rr["dir"] / layout.RUN_JSON).is_file()  # written by the worker
    for k in (1, 2):
        lm, rm = local["odom", k]["metrics"], remote["odom", k]["metrics"]
        assert lm["ate_rmse"] == pytest.approx(rm["ate_rmse"], rel=0.2, abs=0.02)
        assert lm["occupied_proportion"] == pytest.approx(rm["occupied_proportion"], rel=0.2)
        assert "code 3" in remote["crash", k]["reason"]
    domains = {
        json.loads((dask_out / r["dir"] / layout.RUN_JSON).read_text())["domain_id"]
        for r in remote.values()
    }
    assert domains <= {DOMAIN_BASE, DOMAIN_BASE + 1}


def test_stop_reaches_runs_on_workers(tmp_path: Path, cluster) -> None:
    """Rate 1 makes each run last ~10 s; the stop comes 3 s after the first run has started."""
    cfg = load_config(config(tmp_path, rate=1, iterations=2)).with_overrides(
        executor="dask", scheduler=cluster.scheduler_address
    )
    stop = threading.Event()
    log = io.StringIO()
    stopped_at: list[float] = []

    def stop_once_a_run_started() -> None:
        deadline = time.monotonic() + 120
        while "[start]" not in log.getvalue() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(3.0)
        stopped_at.append(time.monotonic())
        stop.set()

    trigger = threading.Thread(target=stop_once_a_run_started, daemon=True)
    trigger.start()
    try:
        orchestrate(cfg, tmp_path / "out", stop_event=stop, out=log, report=False)
    finally:
        stop.set()
        trigger.join(timeout=130)
    runs = runs_of(tmp_path / "out")
    stopped = [r for r in runs.values() if r["reason"] and "stopped" in r["reason"]]
    assert stopped, log.getvalue()
    assert stopped_at and time.monotonic() - stopped_at[0] < 60, log.getvalue()
    assert not any(key[1] == 2 and key[0] == "crash" for key in runs)  # never launched
    workers = psutil.Process().children(recursive=True)
    slam = [p for p in workers if any("slam_bench.nodes" in a for a in _cmdline(p))]
    assert slam == []


def _cmdline(p: psutil.Process) -> list[str]:
    try:
        return p.cmdline()
    except psutil.Error:
        return []


def _unmounted_spec(tmp_path: Path):
    """A run whose output folder this machine (the worker) does not have."""
    from slam_bench.orchestration.matrix import expand
    from slam_bench.orchestration.prepare import prepare_sequence

    cfg = load_config(config(tmp_path))
    prepared = {s.name: prepare_sequence(s, tmp_path / "out") for s in cfg.sequences}
    spec = expand(cfg, prepared, tmp_path / "elsewhere" / "out")[0].spec
    return replace(
        spec,
        output_dir=str(tmp_path / "not-mounted" / "synth" / "odom" / "run-1"),
        domain_id=DOMAIN_BASE,
    )


def test_worker_without_the_output_folder_fails_the_run_when_shared_is_required(
    tmp_path: Path, cluster
) -> None:
    from distributed import Client

    from slam_bench.orchestration.executor_dask import Delivery, remote_execute

    spec = _unmounted_spec(tmp_path)
    with Client(cluster) as client:
        answer = client.submit(remote_execute, spec, None, Delivery("shared"), pure=False).result(
            timeout=60
        )
    assert answer.archive is None
    assert answer.result.status == "failed"
    assert "not reachable from Dask worker" in answer.result.reason


def test_worker_without_the_output_folder_sends_the_run_back(tmp_path: Path, cluster) -> None:
    """auto: the marker is not visible there, so the worker runs in a folder of its own and
    returns the run folder packed; unpacked where the run belongs, it is a whole run."""
    from distributed import Client

    from slam_bench.orchestration.executor_dask import Delivery, remote_execute
    from slam_bench.orchestration.run_transfer import unpack_run

    spec = _unmounted_spec(tmp_path)
    before = set(Path(tempfile.gettempdir()).glob("slam_bench-worker-run-*"))
    with Client(cluster) as client:
        answer = client.submit(
            remote_execute, spec, None, Delivery("auto", ".dask-share-none", "token"), pure=False
        ).result(timeout=180)
    assert answer.result.status == "ok", answer.result.reason
    assert answer.result.dir == spec.output_dir and answer.archive
    assert not Path(spec.output_dir).exists()  # nothing was written there by the worker
    unpack_run(answer.archive, Path(spec.output_dir))
    run = Path(spec.output_dir)
    for name in (
        layout.RUN_JSON,
        layout.TRAJECTORY,
        layout.FINAL_MAP_YAML,
        layout.FINAL_MAP_PGM,
        layout.METRICS_JSON,
        layout.RESOURCES_JSON,
        layout.MAP_GIF,
    ):
        assert (run / name).is_file(), name
    assert json.loads((run / layout.METRICS_JSON).read_text())["ate_rmse"] < 0.5
    assert set(Path(tempfile.gettempdir()).glob("slam_bench-worker-run-*")) == before


def test_copy_mode_through_orchestrate_matches_in_place(tmp_path: Path, cluster) -> None:
    """dask_results: copy gathers every run folder into the output folder with the same
    statuses as the shared-folder runs of test_dask_matches_local's matrix (one iteration)."""
    cfg = load_config(config(tmp_path, iterations=1, dask_results="copy")).with_overrides(
        executor="dask", scheduler=cluster.scheduler_address
    )
    log = io.StringIO()
    assert orchestrate(cfg, tmp_path / "out", out=log, report=False) == 0, log.getvalue()
    runs = runs_of(tmp_path / "out")
    assert runs["odom", 1]["status"] == "ok" and runs["crash", 1]["status"] == "failed"
    for (alg, k), r in runs.items():
        assert r["dir"] == f"synth/{alg}/run-{k}"  # relative to the output folder
        assert (tmp_path / "out" / r["dir"] / layout.RUN_JSON).is_file()
    assert not list((tmp_path / "out").glob(".dask-share-*"))


def test_worker_that_sees_the_output_folder_writes_in_place(tmp_path: Path, cluster) -> None:
    from distributed import Client

    from slam_bench.orchestration.executor_dask import Delivery, remote_execute
    from slam_bench.orchestration.run_transfer import write_share_marker

    spec = _unmounted_spec(tmp_path)
    root = tmp_path / "not-mounted"
    root.mkdir()
    marker, token = write_share_marker(root)
    with Client(cluster) as client:
        answer = client.submit(
            remote_execute, spec, None, Delivery("auto", marker, token), pure=False
        ).result(timeout=180)
    assert answer.result.status == "ok", answer.result.reason
    assert answer.archive is None
    assert (Path(spec.output_dir) / layout.RUN_JSON).is_file()
