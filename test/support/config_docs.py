"""A small benchmark config as a dict, written to YAML: shared by the tests of config loading
and of matrix expansion."""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

FAULTY = Path(__file__).resolve().parents[1] / "fixtures" / "faulty_slam.py"


def write(tmp_path: Path, doc: dict, name: str = "bench.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def base_doc(tmp_path: Path) -> dict:
    bag = tmp_path / "seq.bag"
    bag.write_bytes(b"not read by load_config")
    return {
        "iterations": 2,
        "jobs": 2,
        "sequences": [{"name": "rec", "path": "seq.bag", "topics": {"scan": "/base_scan"}}],
        "algorithms": [
            {"name": "odom", "builtin": "odom_slam"},
            {
                "name": "faulty",
                "command": [sys.executable, str(FAULTY), "ok"],
                "parameters": {"resolution": 0.05},
                "pose": {"type": "PoseStamped"},
            },
        ],
    }
