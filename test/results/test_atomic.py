"""results/atomic.py: a non-durable write (state files rewritten several times a second) is as
whole and as readable as a durable one, and skips only the fsync."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from slam_bench.results import atomic


@pytest.mark.parametrize("durable, fsyncs", [(True, 1), (False, 0)])
def test_write_json_durable_or_not(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, durable: bool, fsyncs: int
) -> None:
    calls: list[int] = []
    real_fsync = os.fsync

    def counting_fsync(fd: int) -> None:
        calls.append(fd)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", counting_fsync)
    path = tmp_path / "logs" / "state.json"
    if not durable:  # a file rewritten while a run goes: into the folder made at its start
        with pytest.raises(FileNotFoundError):
            atomic.write_json(path, {"poses": 2}, durable=False)
        assert not path.parent.exists()  # a folder deleted under a run is not recreated
        path.parent.mkdir()
    atomic.write_json(path, {"poses": 3}, durable=durable)
    atomic.write_json(path, {"poses": 4, "x": float("nan")}, durable=durable)  # replaced whole
    assert json.loads(path.read_text()) == {"poses": 4, "x": None, atomic.NON_FINITE_KEY: ["x"]}
    assert len(calls) == 2 * fsyncs
    assert [p.name for p in path.parent.iterdir()] == ["state.json"]  # no temp file left
    assert path.stat().st_mode & 0o777 == 0o666 & ~atomic.current_umask()
