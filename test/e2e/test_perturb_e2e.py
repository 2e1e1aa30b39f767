"""A perturbed sequence through the real orchestrator with real ROS processes: the player's
perturbations reach the SLAM (odom_slam's trajectory is the odometry it was sent, one pose per
scan it was sent) and run.json records them; the clean twin is untouched."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from orchestrate_helpers import pin_domains, write_config

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout

DOMAIN_BASE = 4  # this file's ROS_DOMAIN_IDs: 4..5
PERTURB = {"odometry": {"scale": 0.1}, "scan_drop": {"fraction": 0.3}}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def _path_length(tum: Path) -> tuple[int, float]:
    a = np.loadtxt(tum, ndmin=2)
    a = a[np.argsort(a[:, 0], kind="stable")]
    return len(a), float(np.linalg.norm(np.diff(a[:, 1:3], axis=0), axis=1).sum())


@pytest.mark.e2e
def test_a_perturbed_run_differs_from_the_clean_one(tmp_path: Path) -> None:
    synthetic = {"length": 4, "seed": 3}
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": {
            "startup_timeout_s": 30,
            "stall_timeout_sim_s": 10,
            "wall_timeout_s": 120,
            "final_map_grace_s": 3,
        },
        "sequences": [
            {"name": "clean", "synthetic": synthetic},
            {"name": "perturbed", "synthetic": synthetic, "perturb": PERTURB},
        ],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    code = orchestrate(load_config(write_config(tmp_path, doc)), out, out=text, report=False)
    assert code == 0, text.getvalue()
    results = json.loads((out / layout.RESULTS_JSON).read_text())
    assert [r["status"] for r in results["runs"]] == ["ok", "ok"], text.getvalue()

    runs = {n: out / n / "odom" / "run-1" for n in ("clean", "perturbed")}
    info = {n: json.loads((d / layout.RUN_JSON).read_text()) for n, d in runs.items()}
    assert info["clean"]["spec"]["sequence"]["perturb"] == {}
    recorded = info["perturbed"]["spec"]["sequence"]["perturb"]
    assert recorded["odometry"]["scale"] == 0.1 and recorded["scan_drop"]["fraction"] == 0.3
    assert "--perturb" in info["perturbed"]["commands"]["harness"]
    assert "--perturb" not in info["clean"]["commands"]["harness"]
    assert info["clean"]["spec"]["config_hash"] != info["perturbed"]["spec"]["config_hash"]

    sent = {n: info[n]["player"]["scans_published"] for n in runs}
    assert 0.55 < sent["perturbed"] / sent["clean"] < 0.85, sent  # 30 % of scans dropped
    (n_clean, l_clean), (n_pert, l_pert) = (
        _path_length(d / layout.TRAJECTORY) for d in runs.values()
    )
    assert (n_clean, n_pert) == (sent["clean"], sent["perturbed"])
    # odom_slam's poses are the odometry it was sent: 10 % longer (at the kept scans' stamps)
    assert l_pert / l_clean == pytest.approx(1.1, rel=0.03)
