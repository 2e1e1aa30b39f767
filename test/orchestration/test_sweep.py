"""Sweeps (`sweep:` of an algorithm entry, orchestration/sweep.py): the variants a grid or a
seeded random sweep expands to, their names and run hashes (a widened sweep keeps those of the
variants it had), the bound on the matrix counted before expanding, and every bad spec as one
line naming the file and the key."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import pytest
from config_docs import FAULTY

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import BenchmarkConfig, parse_config
from slam_bench.orchestration.config_values import NAME_MAX_LEN, NAME_RE
from slam_bench.orchestration.matrix import expand
from slam_bench.orchestration.prepare import PreparedSequence
from slam_bench.orchestration.run_spec import SequenceSpec
from slam_bench.orchestration.sweep import Axis, Sweep, variant_name
from slam_bench.service.paths import check_name

pytestmark = pytest.mark.usefixtures("no_domain_base_env")

LABEL = "bench.yaml"


def _config(*algorithms: Any, **top: Any) -> BenchmarkConfig:
    doc = {
        "iterations": 2,
        "sequences": [{"name": "s", "synthetic": {"length": 3}}],
        "algorithms": list(algorithms),
        **top,
    }
    return parse_config(doc, Path.cwd(), LABEL)


def _tiny(sweep: dict[str, Any], **keys: Any) -> dict[str, Any]:
    return {"name": "tiny", "builtin": "tiny_slam", "sweep": sweep, **keys}


def _external(sweep: dict[str, Any], **keys: Any) -> dict[str, Any]:
    return {"name": "ext", "command": [sys.executable, str(FAULTY), "ok"], "sweep": sweep, **keys}


def _hashes(cfg: BenchmarkConfig, tmp_path: Path) -> dict[str, str]:
    seq = SequenceSpec(name="s", path=str(tmp_path / "s.mcap"), input_sha256={"x": "a" * 64})
    entries = expand(cfg, {"s": PreparedSequence(name="s", spec=seq)}, tmp_path)
    return {e.spec.algorithm.name: e.spec.config_hash for e in entries}


def test_a_grid_is_the_product_in_the_sweeps_order() -> None:
    cfg = _config(_tiny({"sigma_xy": {"from": 0.1, "to": 0.3, "step": 0.1}, "quality": [10, 20]}))
    got = [(a.name, a.parameters) for a in cfg.algorithms]
    assert got == [
        ("tiny__sigma_xy-0.1__quality-10", {"sigma_xy": 0.1, "quality": 10}),
        ("tiny__sigma_xy-0.1__quality-20", {"sigma_xy": 0.1, "quality": 20}),
        ("tiny__sigma_xy-0.2__quality-10", {"sigma_xy": 0.2, "quality": 10}),
        ("tiny__sigma_xy-0.2__quality-20", {"sigma_xy": 0.2, "quality": 20}),
        (
            "tiny__sigma_xy-0.3__quality-10",
            {"sigma_xy": 0.3, "quality": 10},
        ),  # not 0.30000000000000004
        ("tiny__sigma_xy-0.3__quality-20", {"sigma_xy": 0.3, "quality": 20}),
    ]
    first = cfg.algorithms[0]
    assert first.builtin == "tiny_slam" and first.sweep == {
        "family": "tiny",
        "values": {"sigma_xy": 0.1, "quality": 10},
        "kinds": {"sigma_xy": "linear", "quality": "list"},
    }
    assert cfg.run_count() == 6 * 2


def test_ranges_with_a_count_linear_and_log() -> None:
    cfg = _config(
        _tiny(
            {
                "hole_width": {"from": 0.2, "to": 1.0, "count": 5},
                "max_iterations": {"from": 10, "to": 1000, "count": 5, "scale": "log"},
            }
        )
    )
    values = [a.parameters for a in cfg.algorithms]
    assert sorted({p["hole_width"] for p in values}) == [0.2, 0.4, 0.6, 0.8, 1.0]
    # an integer parameter of the built-in: the log points rounded (31.62 -> 32)
    assert sorted({p["max_iterations"] for p in values}) == [10, 32, 100, 316, 1000]
    assert all(isinstance(p["max_iterations"], int) for p in values)


def test_an_external_command_takes_the_values_as_its_parameters_file_writes_them(
    tmp_path: Path,
) -> None:
    cfg = _config(
        _external(
            {"beams": {"from": 1, "to": 5, "step": 2}, "gain": [1, 2.5], "mode": ["fast"]},
            parameters={"resolution": 0.05},
        )
    )
    got = [a.parameters for a in cfg.algorithms]
    assert got[0] == {"resolution": 0.05, "beams": 1, "gain": 1.0, "mode": "fast"}
    assert isinstance(got[0]["beams"], int) and isinstance(got[0]["gain"], float)
    assert [a.name for a in cfg.algorithms][:2] == [
        "ext__beams-1__gain-1.0__mode-fast",
        "ext__beams-1__gain-2.5__mode-fast",
    ]
    assert len(cfg.algorithms) == 3 * 2


def test_a_sweep_beside_other_entries_leaves_them_and_their_hashes_alone(tmp_path: Path) -> None:
    plain = _config("odom_slam", {"name": "tiny", "builtin": "tiny_slam"})
    swept = _config(
        "odom_slam",
        {"name": "tiny", "builtin": "tiny_slam"},
        {**_tiny({"quality": [20]}), "name": "tiny2"},
    )
    before, after = _hashes(plain, tmp_path), _hashes(swept, tmp_path)
    assert before.items() <= after.items()
    # the hash holds the parameters as stated: the default's value stated is another hash
    assert after["tiny2__quality-20"] != before["tiny"]
    assert plain.algorithms[1].sweep is None


def test_a_widened_sweep_keeps_the_names_and_hashes_of_its_variants(tmp_path: Path) -> None:
    narrow = _config(
        _tiny({"quality": [10, 20], "sigma_xy": {"from": 0.1, "to": 0.2, "step": 0.1}})
    )
    wide = _config(
        _tiny({"quality": [10, 20, 40], "sigma_xy": {"from": 0.1, "to": 0.3, "step": 0.1}})
    )
    old, new = _hashes(narrow, tmp_path), _hashes(wide, tmp_path)
    assert len(old) == 4 and len(new) == 9
    assert old.items() <= new.items()
    assert len(set(new.values())) == 9  # each variant its own hash


def test_random_draws_are_seeded_and_more_samples_begin_with_the_fewer() -> None:
    def draws(samples: int, seed: int = 3) -> list[dict[str, Any]]:
        sweep = {
            "sigma_xy": {"from": 0.01, "to": 1.0, "scale": "log"},
            "quality": {"from": 5, "to": 50},
            "bilinear": [True, False],
        }
        cfg = _config(_tiny(sweep, sweep_mode="random", samples=samples, seed=seed))
        return [a.parameters for a in cfg.algorithms]

    ten = draws(10)
    assert ten == draws(10)
    assert draws(20)[:10] == ten
    assert draws(10, seed=4) != ten
    for p in ten:
        assert 0.01 <= p["sigma_xy"] <= 1.0 and p["sigma_xy"] == float(f"{p['sigma_xy']:.4g}")
        assert isinstance(p["quality"], int) and 5 <= p["quality"] <= 50
        assert isinstance(p["bilinear"], bool)


def test_identical_random_draws_run_once() -> None:
    sweep = Sweep((Axis("a", values=(1, 2)),), mode="random", samples=50, seed=0)
    assert sweep.count() == 50
    assert sorted(x["a"] for x in sweep.assignments()) == [1, 2]


def test_names_are_folder_names_and_long_ones_are_cut_with_a_hash() -> None:
    short = variant_name("gmapping_slam", {"particles": 50, "lsigma": 0.1})
    assert short == "gmapping_slam__particles-50__lsigma-0.1"
    assert variant_name("e", {"x": -1e-05, "y": 1e20, "z": True}) == "e__x--1e-05__y-1e20__z-true"
    many = {f"parameter_{i}": 0.125 * i for i in range(8)}
    long = variant_name("gmapping_slam", many)
    assert len(long) <= NAME_MAX_LEN
    assert long.startswith("gmapping_slam__parameter_0-0.0__parameter_1-0.125__")
    assert long == variant_name("gmapping_slam", dict(many))  # deterministic
    assert long != variant_name("gmapping_slam", {**many, "parameter_7": 9.0})  # unique
    odd = variant_name("ext", {"frame": "base link/1"})  # a string no folder name may hold
    assert odd.startswith("ext__frame-base_link_1__") and odd != variant_name(
        "ext", {"frame": "base_link_1"}
    )
    for name in (short, long, odd, variant_name("x" * NAME_MAX_LEN, {"a": 1})):
        assert NAME_RE.fullmatch(name) and len(name) <= NAME_MAX_LEN
        assert check_name(name) == name  # the service serves its report pages


def test_the_bound_counts_the_variants_before_building_them() -> None:
    huge = {
        "max_iterations": {"from": 1, "to": 10**9, "step": 1},
        "sigma_xy": {"from": 0.01, "to": 1.0, "count": 10**6},
    }
    start = time.monotonic()
    with pytest.raises(ConfigError) as exc:
        _config("odom_slam", _tiny(huge))
    assert time.monotonic() - start < 5.0
    assert str(exc.value) == (
        "bench.yaml: the matrix has 2,000,000,000,000,002 runs (1 sequences x"
        " 1,000,000,000,000,001 algorithms x 2 iterations), more than max_runs 10,000"
    )
    with pytest.raises(ConfigError, match="the matrix has 2,000 runs"):
        _config(_tiny({"quality": list(range(1, 1001))}), max_runs=1999)
    assert len(_config(_tiny({"quality": list(range(1, 1001))}), max_runs=2000).algorithms) == 1000
    with pytest.raises(ConfigError, match="more than max_runs 10,000"):  # its own is bad
        _config(_tiny(huge), max_runs=0)
    with pytest.raises(ConfigError, match="the matrix has 200,000 runs"):
        _config(_tiny({"quality": [1]}, sweep_mode="random", samples=100_000))


def test_a_variant_named_as_another_entry_is_refused() -> None:
    with pytest.raises(ConfigError) as exc:
        _config({"name": "tiny__quality-1", "builtin": "tiny_slam"}, _tiny({"quality": [1]}))
    assert str(exc.value) == (
        "bench.yaml: duplicate name 'tiny__quality-1' in algorithms (sweep variants included)"
    )


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        (
            _tiny({"sigma_xy": []}),
            "algorithms[0] (tiny).sweep.sigma_xy is an empty list: give at least one value",
        ),
        (_tiny({}), "algorithms[0] (tiny).sweep is empty: name at least one parameter"),
        (_tiny([1]), "algorithms[0] (tiny).sweep must be a mapping, got a list"),  # type: ignore[arg-type]
        (
            _tiny({"sigma_xy": {"from": 0.1, "to": 0.3, "step": 0}}),
            "algorithms[0] (tiny).sweep.sigma_xy.step must be > 0, got 0",
        ),
        (
            _tiny({"sigma_xy": {"from": 0.1, "to": 0.3, "count": 0}}),
            "algorithms[0] (tiny).sweep.sigma_xy.count must be a positive integer, got 0",
        ),
        (
            _tiny({"sigma_xy": {"from": 0, "to": 0.3, "count": 3, "scale": "log"}}),
            "algorithms[0] (tiny).sweep.sigma_xy: scale log needs 'from' and 'to' > 0, got 0",
        ),
        (
            _tiny({"sigma_xy": {"from": 0.1, "to": 0.3, "count": 3, "scale": "lg"}}),
            "algorithms[0] (tiny).sweep.sigma_xy.scale must be one of linear, log, got 'lg'"
            " (did you mean 'log'?)",
        ),
        (
            _tiny({"sigma_xy": {"from": 0.3, "to": 0.1, "count": 3}}),
            "algorithms[0] (tiny).sweep.sigma_xy: 'to' 0.1 is below 'from' 0.3",
        ),
        (
            _tiny({"sigma_xy": {"from": 0.1, "to": 0.3}}),
            "algorithms[0] (tiny).sweep.sigma_xy needs 'step' or 'count' (or sweep_mode: random)",
        ),
        (
            _tiny({"sigma_xy": {"from": 0.1, "to": 0.3, "stp": 0.1}}),
            "unknown key 'stp' in algorithms[0] (tiny).sweep.sigma_xy (did you mean 'step'?)",
        ),
        (
            _tiny({"sigma_xy": {"from": 0.1, "to": float("nan"), "count": 2}}),
            "algorithms[0] (tiny).sweep.sigma_xy.to must be a finite number, got nan",
        ),
        (
            _tiny({"sigma_xy": [0.1]}, sweep_mode="grd"),
            "algorithms[0] (tiny).sweep_mode must be one of grid, random, got 'grd'"
            " (did you mean 'grid'?)",
        ),
        (
            _tiny({"sigma_yx": [0.1]}),
            "algorithms[0] (tiny).sweep.sigma_yx: tiny_slam has no parameter 'sigma_yx'"
            " (did you mean 'sigma_xy'?)",
        ),
        (
            _tiny({"quality": [1.5]}),
            "algorithms[0] (tiny).sweep.quality[0] must be an integer like the parameter's"
            " default 20, got 1.5",
        ),
        (_tiny({"quality": [1, 1]}), "algorithms[0] (tiny).sweep.quality lists 1 twice"),
        (
            _tiny({"bilinear": {"from": 0, "to": 1, "step": 1}}),
            "algorithms[0] (tiny).sweep.bilinear: a range needs a numeric parameter; give a list"
            " of values",
        ),
        (
            _tiny({"laser_pose": [[0, 0, 0]]}),
            "algorithms[0] (tiny).sweep.laser_pose: tiny_slam's laser_pose is not a number,"
            " string or boolean",
        ),
        (
            _tiny({"quality": [1]}, parameters={"quality": 3}),
            "algorithms[0] (tiny).sweep.quality is also set in 'parameters': a value is fixed or"
            " swept",
        ),
        (
            _tiny({"quality": [1]}, samples=3),
            "algorithms[0] (tiny).samples is only read with sweep_mode: random",
        ),
        (
            _tiny({"quality": [1]}, sweep_mode="random"),
            "algorithms[0] (tiny) needs 'samples' with sweep_mode: random",
        ),
        (
            _tiny({"quality": [1]}, sweep_mode="random", samples=0),
            "algorithms[0] (tiny).samples must be a positive integer, got 0",
        ),
        (
            {"name": "tiny", "builtin": "tiny_slam", "seed": 1},
            "algorithms[0] (tiny).seed is only read with 'sweep'",
        ),
        (
            _external({"x": [[1, 2]]}),
            "algorithms[0] (ext).sweep.x[0] must be a number, string or boolean, got a list [1, 2]",
        ),
    ],
)
def test_a_bad_sweep_is_one_line_naming_the_file_and_key(entry: dict, message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        _config(entry)
    assert str(exc.value) == f"{LABEL}: {message}"
