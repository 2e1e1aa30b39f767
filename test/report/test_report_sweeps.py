"""The report's parameter sweeps (report/sweeps.py): a results folder whose config swept two
parameters of one algorithm and one of another gets, per swept parameter, the metrics against
the value (the means and intervals of the runs it pools) and, for the two, a heat map; a report
without a sweep has no such section."""

from __future__ import annotations

import json
from itertools import product
from pathlib import Path

import numpy as np
import pytest
import report_fixture as fx

from slam_bench.report.build import build_report
from slam_bench.report.loading import load_results
from slam_bench.report.plots import METRIC_PLOTS
from slam_bench.report.stats import summarize
from slam_bench.report.sweeps import families, heat_grid, parameter_points
from slam_bench.results import layout

SEQ = "syn"
A_VALUES, B_VALUES = [1, 2, 4], [0.1, 0.2]
RESOLUTIONS = [0.02, 0.05, 0.1]
ITERATIONS = 3
ATE = METRIC_PLOTS[0]
CORNERS = next(spec for spec in METRIC_PLOTS if spec.key == "corners")


def _entry(family: str, values: dict, kinds: dict) -> dict:
    name = "__".join([family, *(f"{k}-{v}" for k, v in values.items())])
    return {
        "name": name,
        "parameters": values,
        "sweep": {"family": family, "values": values, "kinds": kinds},
    }


def _write(root: Path) -> Path:
    rng = np.random.default_rng(5)
    algorithms = [
        _entry("tiny", {"a": a, "b": b}, {"a": "list", "b": "linear"})
        for a, b in product(A_VALUES, B_VALUES)
    ]
    algorithms += [_entry("odom", {"resolution": r}, {"resolution": "log"}) for r in RESOLUTIONS]
    algorithms.append({"name": "plain", "parameters": {}, "sweep": None})
    runs = []
    for alg in algorithms:
        values = alg["parameters"]
        for it in range(1, ITERATIONS + 1):
            run_dir = layout.run_dir(root, SEQ, alg["name"], it)
            run_dir.mkdir(parents=True)
            (run_dir / layout.RUN_JSON).write_text(json.dumps({"status": "ok"}))
            failed = alg["name"] == "tiny__a-4__b-0.2" and it == 3
            centre = 0.1 * values.get("a", 1) + values.get("b", 0) + values.get("resolution", 0)
            metrics = {
                "ate_rmse": float(centre + 0.01 * rng.standard_normal()),
                "corners": int(10 + 3 * values.get("a", 0) + rng.integers(0, 3)),
            }
            runs.append(
                {
                    "sequence": SEQ,
                    "algorithm": alg["name"],
                    "iteration": it,
                    "status": "failed" if failed else "ok",
                    "reason": "exited" if failed else None,
                    "dir": str(run_dir.relative_to(root)),
                    "metrics": {} if failed else metrics,
                    "resources": {},
                }
            )
    doc = {
        "schema": 1,
        "config": {"algorithms": algorithms, "iterations": ITERATIONS},
        "sequences": {SEQ: {"sources": [], "has_reference": True}},
        "runs": runs,
    }
    root.mkdir(parents=True, exist_ok=True)
    (root / layout.RESULTS_JSON).write_text(json.dumps(doc))
    return root


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _write(tmp_path_factory.mktemp("sweep") / "results")


def _metric(root: Path, names: list[str], key: str) -> list[float]:
    runs = json.loads((root / layout.RESULTS_JSON).read_text())["runs"]
    return [r["metrics"][key] for r in runs if r["algorithm"] in names and r["status"] == "ok"]


def test_the_families_of_the_config(swept: Path) -> None:
    found = {f.name: f for f in families(load_results(swept))}
    assert sorted(found) == ["odom", "tiny"]  # `plain` is not swept
    assert found["tiny"].params == ("a", "b") and len(found["tiny"].variants) == 6
    assert found["odom"].kinds == {"resolution": "log"}


def test_a_value_pools_the_runs_of_every_variant_that_has_it(swept: Path) -> None:
    results = load_results(swept)
    tiny = next(f for f in families(results) if f.name == "tiny")
    points = parameter_points(results, tiny, "a", SEQ, ATE)
    assert [value for value, _ in points] == A_VALUES
    for value, s in points:
        values = _metric(swept, [f"tiny__a-{value}__b-{b}" for b in B_VALUES], "ate_rmse")
        expected = summarize(values)
        assert (s.n, s.mean, s.ci_low, s.ci_high) == (
            expected.n,
            pytest.approx(expected.mean),
            pytest.approx(expected.ci_low),
            pytest.approx(expected.ci_high),
        )
    assert (
        points[-1][1].n == 5 and points[-1][1].n_total == 6
    )  # the failed run counted, not averaged


def test_the_heat_map_holds_each_pairs_mean(swept: Path) -> None:
    results = load_results(swept)
    tiny = next(f for f in families(results) if f.name == "tiny")
    xs, ys, grid = heat_grid(results, tiny, SEQ, CORNERS)
    assert (xs, ys) == (A_VALUES, B_VALUES)
    for (iy, ix), value in np.ndenumerate(grid):
        name = f"tiny__a-{xs[ix]}__b-{ys[iy]}"
        assert value == pytest.approx(np.mean(_metric(swept, [name], "corners")))


def test_the_report_shows_a_plot_per_swept_parameter_and_a_heat_map_for_two(swept: Path) -> None:
    index = build_report(swept)
    html = index.read_text()
    img = index.parent / "img" / "sweeps"
    assert '<a href="#sweeps">Parameter sweeps</a>' in html and '<section id="sweeps">' in html
    for png in ("tiny/a.png", "tiny/b.png", f"tiny/heat-{SEQ}.png", "odom/resolution.png"):
        assert (img / png).stat().st_size > 5000
        assert f'src="img/sweeps/{png}"' in html
    assert not (img / "odom" / f"heat-{SEQ}.png").exists()  # one parameter: no heat map
    assert "tiny: 6 variants of a, b" in html and "odom: 3 variants of resolution" in html
    # the section stands between the map metrics and the trajectories
    assert html.index('id="metrics"') < html.index('id="sweeps"') < html.index('id="trajectories"')


def test_a_report_without_a_sweep_has_no_sweep_section(tmp_path: Path) -> None:
    index = build_report(fx.write_results(tmp_path / "r"))
    html = index.read_text()
    assert "sweeps" not in html and "Parameter sweeps" not in html
    assert not (index.parent / "img" / "sweeps").exists()
