"""The map budget end to end: a benchmark whose `storage.map_budget_mb` is smaller than the maps
of a short run thins maps/ evenly (first and last kept), and says so in run.json and in the
run's report page; the GIF and the final map are still there. Real ROS processes (odom_slam),
domain 38."""

from __future__ import annotations

import html
import io
import json
from pathlib import Path

import pytest
import yaml
from orchestrate_helpers import pin_domains, write_config

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN_BASE = 38  # this file's ROS_DOMAIN_ID
BUDGET_MB = 0.05  # ~8 of the 3-9 kB maps (55 in all) of this 12 m run: thinning must happen


def test_small_budget_thins_maps_and_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)
    doc = {
        "iterations": 1,
        "jobs": 1,
        "limits": {
            "startup_timeout_s": 30,
            "stall_timeout_sim_s": 10,
            "wall_timeout_s": 120,
            "final_map_grace_s": 3,
        },
        "storage": {"map_budget_mb": BUDGET_MB},
        "sequences": [{"name": "short", "synthetic": {"length": 12, "seed": 2}}],
        "algorithms": [
            {"name": "odom", "builtin": "odom_slam", "parameters": {"map_publish_period_s": 0.5}}
        ],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    code = orchestrate(load_config(write_config(tmp_path, doc)), out, out=text)
    assert code == 0, text.getvalue()
    run_dir = layout.run_dir(out, "short", "odom", 1)
    storage = json.loads((run_dir / layout.RUN_JSON).read_text())["recorder"]["map_storage"]
    assert storage["budget_bytes"] == int(BUDGET_MB * 1e6)
    assert storage["thinned"] and storage["stride"] >= 2 and not storage["over_budget"]
    assert 2 <= storage["kept"] < storage["received"]

    yamls = sorted((run_dir / layout.MAPS_DIR).glob("map_*.yaml"))
    indices = [yaml.safe_load(p.read_text())["index"] for p in yamls]
    assert len(indices) == storage["kept"]
    assert indices[0] == 0 and indices[-1] == storage["received"] - 1  # first and last kept
    assert all(i % storage["stride"] == 0 for i in indices[:-1])  # an even stride
    assert all(p.with_suffix(".png").is_file() for p in yamls)
    assert not list((run_dir / layout.MAPS_DIR).glob("*.pgm"))
    size = sum(p.stat().st_size for p in (run_dir / layout.MAPS_DIR).iterdir())
    assert size == storage["bytes"] <= storage["budget_bytes"]
    assert (run_dir / layout.FINAL_MAP_PGM).is_file() and (run_dir / layout.MAP_GIF).is_file()

    page = (out / layout.REPORT_DIR / "runs" / "short" / "odom" / "run-1.html").read_text()
    note = (
        f"{storage['kept']} of {storage['received']} map updates kept in maps/, thinned "
        f"evenly to one update in {storage['stride']}"
    )
    assert note in html.unescape(page)
