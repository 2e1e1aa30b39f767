"""What the orchestrator tests share: the faulty SLAM fixture, config files written from dicts,
and each test file's own ROS_DOMAIN_ID range (so files never share a domain)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from slam_bench.orchestration.config import DOMAIN_BASE_ENV

FAULTY = Path(__file__).resolve().parents[1] / "fixtures" / "faulty_slam.py"


def write_config(folder: Path, doc: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "bench.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def pin_domains(monkeypatch: pytest.MonkeyPatch, base: int) -> None:
    monkeypatch.setenv(DOMAIN_BASE_ENV, str(base))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
