"""`slam-bench evaluate` end to end (subprocess) and evaluate_files in process."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slam_bench.errors import ConfigError
from slam_bench.metrics import evaluate as evaluate_mod
from slam_bench.metrics.evaluate import evaluate_files
from slam_bench.results import layout

REPO = Path(__file__).resolve().parents[1]
MAP_TXT = (layout.OCCUPIED_TXT, layout.CORNERS_TXT, layout.ENCLOSED_TXT)


def _write_map(folder: Path, image: np.ndarray, name: str = "map") -> Path:
    """A map_server PGM + YAML pair (P5, top row = highest y)."""
    h, w = image.shape
    (folder / f"{name}.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + image.astype(np.uint8).tobytes())
    (folder / f"{name}.yaml").write_text(
        f"image: {name}.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.5, -1.5, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return folder / f"{name}.yaml"


def _two_rooms() -> np.ndarray:
    """60 x 60: unknown outside, two free rooms with 1-cell walls and a doorway."""
    img = np.full((60, 60), 205, np.uint8)
    img[10:50, 10:50] = 0
    img[11:49, 11:49] = 254
    img[11:49, 30] = 0
    img[28:32, 30] = 254
    return img


def _write_tum(path: Path, stamps, xy, yaw) -> Path:
    lines = [
        f"{t:.6f} {float(x)!r} {float(y)!r} 0 0 0 {float(np.sin(a / 2))!r} {float(np.cos(a / 2))!r}"
        for t, (x, y), a in zip(stamps, xy, yaw)
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, Path]:
    """A map, a reference (a square loop), an estimate shifted by (0.3, 0.4) and relations."""
    n = 80
    s = np.linspace(0, 4, n, endpoint=False)
    side = np.floor(s).astype(int)
    u = s - side
    corners = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    xy = corners[side] + u[:, None] * (corners[side + 1] - corners[side])
    yaw = np.array([0, np.pi / 2, np.pi, -np.pi / 2])[side]
    stamps = 1000.0 + 0.1 * np.arange(n)
    ref = _write_tum(tmp_path / "ref.tum", stamps, xy, yaw)
    est = _write_tum(tmp_path / "est.tum", stamps, xy + [0.3, 0.4], yaw)
    rel_lines = []
    for i, j in [(0, 10), (5, 40), (30, 79)]:
        c, sn = np.cos(yaw[i]), np.sin(yaw[i])
        d = xy[j] - xy[i]
        rel = (c * d[0] + sn * d[1], -sn * d[0] + c * d[1], yaw[j] - yaw[i])
        rel_lines.append(f"{stamps[i]:.6f} {stamps[j]:.6f} {float(rel[0])!r} {float(rel[1])!r} 0 0 0 {float(rel[2])!r}")
    rel_lines.append(f"{stamps[0]:.6f} 5000.0 0 0 0 0 0 0")  # an endpoint after the estimate
    rels = tmp_path / "relations.txt"
    rels.write_text("\n".join(rel_lines) + "\n")
    return {"map": _write_map(tmp_path, _two_rooms()), "ref": ref, "est": est, "rels": rels}


def _cli(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "slam_bench", "evaluate", *map(str, args)],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )


def _number(path: Path) -> float:
    return float(path.read_text().strip())


def test_cli_writes_every_metric(inputs, tmp_path):
    out = tmp_path / "out"
    proc = _cli("--map", inputs["map"], "--trajectory", inputs["est"], "--reference", inputs["ref"],
                "--relations", inputs["rels"], "--alignment", "none", "--out", out)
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
    assert _cli("--map", inputs["map"], "--trajectory", inputs["est"], "--reference", inputs["ref"],
                "--out", out2).returncode == 0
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
    args = {"map": inputs["map"], "est": inputs["est"], "ref": inputs["ref"], "rels": inputs["rels"]}
    args[which] = missing
    out = tmp_path / "out"
    proc = _cli("--map", args["map"], "--trajectory", args["est"], "--reference", args["ref"],
                "--relations", args["rels"], "--out", out)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(missing) in lines[0], proc.stderr
    assert not (out / layout.METRICS_JSON).exists()  # nothing written from partial input


def test_cli_corrupt_files_are_exit_2_naming_them(inputs, tmp_path):
    bad_tum = tmp_path / "bad.tum"
    bad_tum.write_text("1000.0 0 0 0 0 0 0 1\n1000.1 0 zero 0 0 0 0 1\n")
    proc = _cli("--map", inputs["map"], "--trajectory", bad_tum, "--reference", inputs["ref"],
                "--out", tmp_path / "o1")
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
    proc = _cli("--map", unknown, "--trajectory", inputs["est"], "--reference", inputs["ref"],
                "--alignment", "none", "--out", out)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / layout.METRICS_JSON).read_text())
    assert _number(out / layout.RMSE_TXT) == pytest.approx(0.5)
    assert m["notes"], "an all-unknown map must be explained in the notes"
    for key, name in zip(("occupied_proportion", "corners", "enclosed_areas"), MAP_TXT):
        if m[key] is None:
            assert not (out / name).exists()
        else:
            assert _number(out / name) == pytest.approx(m[key])


# --- in process ---------------------------------------------------------------------------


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
        inputs["map"], tmp_path / "o", trajectory=inputs["est"], reference=inputs["ref"],
        params={"rpe": {"delta": 5, "delta_unit": "frames"}},
    )
    assert m["rpe"]["delta_unit"] == "frames" and m["rpe"]["n_pairs"] == 75
    assert m["parameters"]["rpe"] == {**evaluate_mod.DEFAULT_PARAMS["rpe"], "delta": 5, "delta_unit": "frames"}
