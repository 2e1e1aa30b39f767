"""The large synthetic floor (`floor: large`): at least 200 x 150 m of corridor rings, halls and
long corridors, a tour of kilometres that revisits places, deterministic by seed (same bytes
from the config's options and from `slam-bench synth`), and the office floor left as it was."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from slam_bench.cli.main import main as cli_main
from slam_bench.datasets.synthetic import SyntheticOptions, generate
from slam_bench.datasets.synthetic.generator import _streams
from slam_bench.datasets.synthetic.large_floor import build_large_floor, outer_ring
from slam_bench.datasets.synthetic.large_tour import HALL_AREA, plan_large_tour
from slam_bench.datasets.synthetic.trajectory import build_path
from slam_bench.errors import ConfigError

SHORT = {"floor": "large", "length": 12.0, "seed": 1}


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_same_seed_same_bytes_from_config_and_cli(tmp_path: Path) -> None:
    """A short tour (the building is the whole 200 x 150 m one): the config's `synthetic:`
    options and the `synth` command give the very same files."""
    a = generate(tmp_path / "a", SyntheticOptions.from_dict(SHORT))
    assert (
        cli_main(
            ["synth", str(tmp_path / "b"), "--floor", "large", "--length", "12", "--seed", "1"]
        )
        == 0
    )
    for f in (a.bag, a.ground_truth_tum, a.floorplan_pgm, a.floorplan_yaml, a.info_json):
        assert _sha(f) == _sha(tmp_path / "b" / f.name), f.name
    info = json.loads(a.info_json.read_text())
    assert info["options"]["floor"] == "large"
    width, height = info["stats"]["floor_size_m"]
    assert width >= 200 and height >= 150
    assert info["stats"]["min_clearance_m"] > 0.4


def test_floor_has_rings_halls_and_long_corridors() -> None:
    plan = build_large_floor(_streams(1)["plan"])
    assert plan.width >= 200 and plan.height >= 150
    xs = sorted({round(float(p[0]), 6) for p in plan.nodes.values()})
    ys = sorted({round(float(p[1]), 6) for p in plan.nodes.values()})
    assert len(xs) - 1 >= 4 and len(ys) - 1 >= 4  # blocks ringed by corridors: >= 16 rings
    assert xs[-1] - xs[0] > 200 and ys[-1] - ys[0] > 150  # corridors the length of the floor
    halls = [r for r in plan.rooms if (r.x1 - r.x0) * (r.y1 - r.y0) >= HALL_AREA]
    assert len(halls) >= 3 and all(h.visitable for h in halls)
    assert sum(r.visitable for r in plan.rooms) > 200


def test_tour_of_two_km_laps_the_ring_and_revisits() -> None:
    """The tour alone (no clutter: it does not depend on it), at the benchmarks' 2.1 km."""
    seeds = _streams(1)
    plan = build_large_floor(seeds["plan"])
    tour = plan_large_tour(plan, 2100.0, seeds["tour"])
    path = build_path(tour.points, tour.in_room, 2100.0, 0.8, 0.52, 0.8, 1.0)
    assert path.length == pytest.approx(2100.0, abs=0.05)
    ring = {tuple(np.round(plan.nodes[n], 6)) for n in outer_ring()}
    corners = [tuple(np.round(p, 6)) for p in tour.points]
    assert ring <= set(corners)  # the whole outer ring is driven
    assert len(corners) - len(set(corners)) > 20  # junctions passed again and again
    assert any(
        (plan.rooms[i].x1 - plan.rooms[i].x0) * (plan.rooms[i].y1 - plan.rooms[i].y0) >= HALL_AREA
        for i in tour.rooms_visited
    )  # a hall is driven through
    xy = np.stack([path.x, path.y], -1)[::200]
    t = path.t[::200]
    i, j = np.triu_indices(len(t), k=1)
    assert np.any((t[j] - t[i] > 600) & (np.hypot(*(xy[i] - xy[j]).T) < 1.0))  # revisits


def test_floor_option_is_checked() -> None:
    with pytest.raises(ConfigError, match="synthetic.floor"):
        SyntheticOptions.from_dict({"floor": "huge"})
    with pytest.raises(ConfigError, match="synthetic.floor"):
        SyntheticOptions.from_dict({"floor": 2})
    # the office floor is the default and stays out of synthetic.json (its cache key)
    assert "floor" not in SyntheticOptions().to_dict()
    assert SyntheticOptions.from_dict({"floor": "large"}).to_dict()["floor"] == "large"
