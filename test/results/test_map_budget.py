"""The byte budget of a run's intermediate maps: even thinning online, first and last kept."""

from __future__ import annotations

from pathlib import Path

import pytest

from slam_bench.results.map_budget import MapBudget


def _add(budget: MapBudget, folder: Path, index: int, size: int) -> list[int]:
    files = [folder / f"map_{index:04d}.png", folder / f"map_{index:04d}.yaml"]
    files[0].write_bytes(b"x" * (size - 10))
    files[1].write_bytes(b"y" * 10)
    return budget.add(index, files)


def _on_disk(folder: Path) -> list[int]:
    return sorted(int(p.stem[4:]) for p in folder.glob("map_*.png"))


def test_no_budget_keeps_every_map(tmp_path: Path) -> None:
    budget = MapBudget(0)
    for i in range(20):
        assert _add(budget, tmp_path, i, 100) == []
    assert _on_disk(tmp_path) == list(range(20))
    assert budget.summary() == {
        "budget_bytes": None,
        "received": 20,
        "kept": 20,
        "stride": 1,
        "bytes": 2000,
        "thinned": False,
        "over_budget": False,
    }


def test_thinning_keeps_an_even_stride_the_first_and_the_last(tmp_path: Path) -> None:
    budget = MapBudget(1000)  # ten maps of 100 bytes
    for i in range(10):
        assert _add(budget, tmp_path, i, 100) == []
    assert _add(budget, tmp_path, 10, 100) == [1, 3, 5, 7, 9]  # over: stride 2
    assert _on_disk(tmp_path) == [0, 2, 4, 6, 8, 10]
    assert _add(budget, tmp_path, 11, 100) == []  # the latest is always kept...
    assert _add(budget, tmp_path, 12, 100) == [11]  # ...until the next, if off the stride
    for i in range(13, 40):
        _add(budget, tmp_path, i, 100)
        kept = _on_disk(tmp_path)
        assert kept[0] == 0 and kept[-1] == i and budget.bytes <= 1000
        assert budget.bytes == 100 * len(kept)
        inner = kept[:-1]
        assert all(k % budget.stride == 0 for k in inner)
        assert inner == list(range(0, i, budget.stride))  # evenly spaced, none missing
    summary = budget.summary()
    assert summary["received"] == 40 and summary["kept"] == len(_on_disk(tmp_path))
    assert summary["thinned"] and not summary["over_budget"] and summary["stride"] == 8
    assert len(list(tmp_path.glob("*.yaml"))) == len(_on_disk(tmp_path))  # YAMLs go too


def test_growing_maps_thin_more_and_first_and_last_stay_over_budget(tmp_path: Path) -> None:
    budget = MapBudget(5000)
    for i in range(30):
        _add(budget, tmp_path, i, 100 * (i + 1))  # maps grow as the SLAM explores
        kept = _on_disk(tmp_path)
        assert kept[0] == 0 and kept[-1] == i
    _add(budget, tmp_path, 30, 6000)  # one update alone is larger than the budget
    assert _on_disk(tmp_path) == [0, 30]
    assert budget.summary()["over_budget"] and budget.summary()["kept"] == 2


def test_negative_budget_is_refused() -> None:
    with pytest.raises(ValueError, match="budget"):
        MapBudget(-1)
