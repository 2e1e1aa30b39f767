"""`slam-bench evaluate` end to end, as a subprocess (evaluate_files in process is
test_evaluate.py)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from evaluate_inputs import write_inputs
from evaluate_inputs import write_map as _write_map

from slam_bench.results import layout

REPO = Path(__file__).resolve().parents[2]
MAP_TXT = (layout.OCCUPIED_TXT, layout.CORNERS_TXT, layout.ENCLOSED_TXT)

pytestmark = pytest.mark.e2e


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, Path]:
    return write_inputs(tmp_path)


def _cli(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "slam_bench", "evaluate", *map(str, args)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _number(path: Path) -> float:
    return float(path.read_text().strip())


def test_cli_writes_every_metric(inputs, tmp_path):
    out = tmp_path / "out"
    proc = _cli(
        "--map",
        inputs["map"],
        "--trajectory",
        inputs["est"],
        "--reference",
        inputs["ref"],
        "--relations",
        inputs["rels"],
        "--alignment",
        "none",
        "--out",
        out,
    )
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / layout.METRICS_JSON).read_text())
    assert m["ate_rmse"] == pytest.approx(0.5) and _number(out / layout.RMSE_TXT) == m["ate_rmse"]
    assert m["ate"]["alignment"] == "none" and m["ate"]["n_matched"] == 80
    assert m["rpe"]["translation"]["max"] < 1e-9  # a shifted copy has no relative error
    assert m["relations"]["n_used"] == 3 and m["relations"]["n_outside"] == 1
    assert m["relations"]["translation_mean"] < 1e-9
    for key, name in zip(("occupied_proportion", "corners", "enclosed_areas"), MAP_TXT):
        assert m[key] is not None, m["notes"]
        assert _number(out / name) == pytest.approx(m[key])
    assert 0.0 < m["occupied_proportion"] < 1.0
    assert isinstance(m["corners"], int) and isinstance(m["enclosed_areas"], int)
    assert {"ate", "rpe", "relations"} <= set(m["parameters"])
    assert m["parameters"]["ate"]["alignment"] == "none"
    assert any("1 of 4 relations" in n for n in m["notes"])
    # se2 alignment takes the shift out
    out2 = tmp_path / "out2"
    assert (
        _cli(
            "--map",
            inputs["map"],
            "--trajectory",
            inputs["est"],
            "--reference",
            inputs["ref"],
            "--out",
            out2,
        ).returncode
        == 0
    )
    assert _number(out2 / layout.RMSE_TXT) < 1e-9


def test_cli_map_only_writes_no_rmse(inputs, tmp_path):
    out = tmp_path / "out"
    pgm = inputs["map"].with_suffix(".pgm")  # a bare PGM is accepted too
    proc = _cli("--map", pgm, "--out", out)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / layout.METRICS_JSON).read_text())
    assert m["ate_rmse"] is None and m["ate"] is None and m["relations"] is None
    assert not (out / layout.RMSE_TXT).exists()
    assert all((out / name).is_file() for name in MAP_TXT)


@pytest.mark.parametrize("which", ["map", "est", "ref", "rels"])
def test_cli_missing_file_is_exit_2_naming_it(inputs, tmp_path, which):
    missing = tmp_path / f"nowhere-{which}.txt"
    args = {
        "map": inputs["map"],
        "est": inputs["est"],
        "ref": inputs["ref"],
        "rels": inputs["rels"],
    }
    args[which] = missing
    out = tmp_path / "out"
    proc = _cli(
        "--map",
        args["map"],
        "--trajectory",
        args["est"],
        "--reference",
        args["ref"],
        "--relations",
        args["rels"],
        "--out",
        out,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(missing) in lines[0], proc.stderr
    assert not (out / layout.METRICS_JSON).exists()  # nothing written from partial input


def test_cli_corrupt_files_are_exit_2_naming_them(inputs, tmp_path):
    bad_tum = tmp_path / "bad.tum"
    bad_tum.write_text("1000.0 0 0 0 0 0 0 1\n1000.1 0 zero 0 0 0 0 1\n")
    proc = _cli(
        "--map",
        inputs["map"],
        "--trajectory",
        bad_tum,
        "--reference",
        inputs["ref"],
        "--out",
        tmp_path / "o1",
    )
    assert proc.returncode == 2 and f"{bad_tum}:2" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    bad_pgm = tmp_path / "bad.pgm"
    bad_pgm.write_bytes(b"P5\n60 60\n255\n" + bytes(100))  # truncated raster
    proc = _cli("--map", bad_pgm, "--out", tmp_path / "o2")
    assert proc.returncode == 2 and str(bad_pgm) in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_cli_reference_without_trajectory_is_exit_2(inputs, tmp_path):
    proc = _cli("--map", inputs["map"], "--reference", inputs["ref"], "--out", tmp_path / "o")
    assert proc.returncode == 2 and "trajectory" in proc.stderr


def test_cli_all_unknown_map_still_writes_the_trajectory_metrics(inputs, tmp_path):
    unknown = _write_map(tmp_path, np.full((40, 40), 205, np.uint8), name="unknown")
    out = tmp_path / "out"
    proc = _cli(
        "--map",
        unknown,
        "--trajectory",
        inputs["est"],
        "--reference",
        inputs["ref"],
        "--alignment",
        "none",
        "--out",
        out,
    )
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / layout.METRICS_JSON).read_text())
    assert _number(out / layout.RMSE_TXT) == pytest.approx(0.5)
    assert m["notes"], "an all-unknown map must be explained in the notes"
    for key, name in zip(("occupied_proportion", "corners", "enclosed_areas"), MAP_TXT):
        if m[key] is None:
            assert not (out / name).exists()
        else:
            assert _number(out / name) == pytest.approx(m[key])


def test_cli_scores_a_final_trajectory_apart(inputs, tmp_path):
    """--final-trajectory: the run's trajectory_final.tum gets its own metrics.json section,
    the per-scan figures stay the headline (here the final one is the reference itself)."""
    out = tmp_path / "out"
    proc = _cli(
        "--trajectory",
        inputs["est"],
        "--final-trajectory",
        inputs["ref"],
        "--reference",
        inputs["ref"],
        "--relations",
        inputs["rels"],
        "--alignment",
        "none",
        "--out",
        out,
    )
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / layout.METRICS_JSON).read_text())
    assert m["ate_rmse"] == pytest.approx(0.5)
    final = m["final_trajectory"]
    assert final["ate_rmse"] == pytest.approx(0.0, abs=1e-9)
    assert final["relations"]["n_used"] == 3
    assert "final trajectory: ate_rmse: 0" in proc.stdout
    several = _cli(
        "--trajectory",
        inputs["est"],
        inputs["ref"],
        "--final-trajectory",
        inputs["ref"],
        "--reference",
        inputs["ref"],
        "--out",
        tmp_path / "o2",
    )
    assert several.returncode == 2 and "--final-trajectory" in several.stderr
    assert len(several.stderr.strip().splitlines()) == 1
