"""evaluate_files in process: what the evaluator node and `slam-bench evaluate` both call (the
command line end to end: test_evaluate_cli.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from evaluate_inputs import write_inputs
from evaluate_inputs import write_tum as _write_tum

from slam_bench.errors import ConfigError
from slam_bench.metrics import evaluate as evaluate_mod
from slam_bench.metrics.evaluate import evaluate_files
from slam_bench.results import layout


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, Path]:
    return write_inputs(tmp_path)


def test_failing_map_metrics_become_a_note(inputs, tmp_path, monkeypatch):
    import slam_bench.metrics.maps as maps

    def broken(grid, params=None):
        raise ValueError("no known cell to threshold")

    monkeypatch.setattr(maps, "compute_map_metrics", broken, raising=False)
    out = tmp_path / "out"
    (out).mkdir()
    (out / layout.CORNERS_TXT).write_text("17\n")  # stale, from an earlier evaluation
    m = evaluate_files(inputs["map"], out, trajectory=inputs["est"], reference=inputs["ref"])
    assert m["occupied_proportion"] is None and m["corners"] is None and m["enclosed_areas"] is None
    assert any("no known cell to threshold" in n for n in m["notes"])
    assert not (out / layout.CORNERS_TXT).exists()
    assert (out / layout.RMSE_TXT).is_file()
    assert json.loads((out / layout.METRICS_JSON).read_text()) == json.loads(json.dumps(m))


def test_too_few_matches_is_a_note_not_a_failure(inputs, tmp_path):
    far = _write_tum(tmp_path / "far.tum", [9000.0, 9000.1, 9000.2], [(0, 0)] * 3, [0, 0, 0])
    out = tmp_path / "out"
    m = evaluate_files(inputs["map"], out, trajectory=far, reference=inputs["ref"])
    assert m["ate_rmse"] is None and m["ate"] is None and m["rpe"] is None
    assert any(n.startswith("ate not computed") for n in m["notes"])
    assert not (out / layout.RMSE_TXT).exists()


def test_parameters_are_validated_and_recorded(inputs, tmp_path):
    with pytest.raises(ConfigError, match="unknown key"):
        evaluate_files(inputs["map"], tmp_path, params={"ate": {"alignmnet": "none"}})
    with pytest.raises(ConfigError, match="alignment"):
        evaluate_files(inputs["map"], tmp_path, params={"ate": {"alignment": "sim3"}})
    m = evaluate_files(
        inputs["map"],
        tmp_path / "o",
        trajectory=inputs["est"],
        reference=inputs["ref"],
        params={"rpe": {"delta": 5, "delta_unit": "frames"}},
    )
    assert m["rpe"]["delta_unit"] == "frames" and m["rpe"]["n_pairs"] == 75
    assert m["parameters"]["rpe"] == {
        **evaluate_mod.DEFAULT_PARAMS["rpe"],
        "delta": 5,
        "delta_unit": "frames",
    }


def test_final_trajectory_is_scored_apart_with_the_same_metrics(inputs, tmp_path):
    """A SLAM's final trajectory gets ATE, RPE and relations of its own under
    "final_trajectory"; the per-scan keys are those of the per-scan trajectory alone."""
    import numpy as np

    from slam_bench.datasets.tum import read_tum

    ref = read_tum(inputs["ref"])
    # the per-scan estimate is the reference with a zig-zag, the final one the reference
    zigzag = _write_tum(
        tmp_path / "zigzag.tum",
        ref.stamps,
        ref.xy + 0.05 * (-1.0) ** np.arange(len(ref))[:, None],
        ref.yaw,
    )
    out = tmp_path / "out"
    m = evaluate_files(
        inputs["map"],
        out,
        trajectory=zigzag,
        reference=inputs["ref"],
        relations=inputs["rels"],
        final_trajectory=inputs["ref"],
    )
    final = m["final_trajectory"]
    assert set(final) == {"ate_rmse", "ate", "rpe", "relations"}
    assert m["ate_rmse"] == pytest.approx(0.05 * np.sqrt(2), rel=1e-3)
    assert final["ate_rmse"] == pytest.approx(0.0, abs=1e-6)
    assert final["relations"]["translation_mean"] == pytest.approx(0.0, abs=1e-6)
    assert m["relations"]["translation_mean"] > 0.01
    assert final["rpe"]["translation"]["rmse"] < m["rpe"]["translation"]["rmse"]
    assert any(n.startswith("final trajectory: relations:") for n in m["notes"])
    assert (out / layout.RMSE_TXT).read_text() == f"{m['ate_rmse']!r}\n"  # per-scan only
    assert json.loads((out / layout.METRICS_JSON).read_text()) == json.loads(json.dumps(m))
    without = evaluate_files(
        inputs["map"], tmp_path / "o2", trajectory=zigzag, reference=inputs["ref"]
    )
    assert without["final_trajectory"] is None
    with pytest.raises(ConfigError, match="per-scan trajectory"):
        evaluate_files(inputs["map"], tmp_path / "o3", final_trajectory=inputs["ref"])
