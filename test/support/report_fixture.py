"""A realistic results folder written to the layout (results/layout.py) for the report tests.

2 sequences (one with a reference, relations and a floor plan, one without), 3 algorithms
including the odom_slam baseline, 3 iterations, one failed run. Values are drawn from a seeded
generator so the tests can recompute the expected means from results.json itself.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from slam_bench.results import layout

SEQ_REF = "synthetic_stata"
SEQ_NOREF = "intel_lab"
ALGORITHMS = ("odom_slam", "tiny_slam", "hector_slam")
ITERATIONS = 3
FAILED = (SEQ_NOREF, "hector_slam", 2)
# metres per cell of each algorithm's map: differ on purpose (same-scale rendering is tested)
RESOLUTION = {"odom_slam": 0.05, "tiny_slam": 0.1, "hector_slam": 0.05}
FINAL_ALGORITHM = "hector_slam"  # the one whose runs carry a final_trajectory section
DRIFT = {"odom_slam": 0.6, "tiny_slam": 0.12, "hector_slam": 0.08}


def write_results(root: Path, seed: int = 7) -> Path:
    """Write the whole folder under `root`; returns `root`."""
    rng = np.random.default_rng(seed)
    root.mkdir(parents=True, exist_ok=True)
    seq_dir = root / layout.SEQUENCES_DIR / SEQ_REF
    seq_dir.mkdir(parents=True, exist_ok=True)
    _write_map(seq_dir / "floorplan", _walls(20.0, 12.0, 0.05, 0.0, rng, noisy=False), 0.05)
    ref = _reference_path(np.linspace(0.0, 60.0, 301))
    _write_tum(seq_dir / "reference.tum", *ref)
    runs = []
    for seq in (SEQ_REF, SEQ_NOREF):
        for alg in ALGORITHMS:
            for it in range(1, ITERATIONS + 1):
                runs.append(_write_run(root, seq, alg, it, ref, rng))
    doc = {
        "schema": 1,
        "created": "2026-12-13T19:30:00+00:00",
        "config": {
            "sequences": [
                {"name": SEQ_REF, "synthetic": {"length_m": 12}},
                {"name": SEQ_NOREF, "path": "datasets/intel.clf"},
            ],
            "algorithms": [
                {"name": a, "parameters": {"resolution": RESOLUTION[a]}} for a in ALGORITHMS
            ],
            "iterations": ITERATIONS,
        },
        "config_hash": "3f1c0ffee" + "0" * 55,
        "machine": {"hostname": "bench-1", "cpu": "2 cores", "memory_gib": 24, "os": "Debian 12"},
        "software": {"slam_bench": "0.1.0", "python": "3.11.2", "numpy": "2.4.6"},
        "sequences": {
            SEQ_REF: {
                "sources": [
                    {"path": "sequences/synthetic_stata/synthetic.mcap", "sha256": "ab" * 32}
                ],
                "has_reference": True,
                "has_relations": True,
                "floorplan": f"sequences/{SEQ_REF}/floorplan.yaml",
                "reference": f"sequences/{SEQ_REF}/reference.tum",
            },
            SEQ_NOREF: {
                "sources": [{"path": "datasets/intel.clf", "sha256": "cd" * 32}],
                "has_reference": False,
                "has_relations": False,
                "floorplan": None,
                "reference": None,
            },
        },
        "runs": runs,
    }
    (root / layout.RESULTS_JSON).write_text(json.dumps(doc, indent=2))
    return root


def _reference_path(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A loop around the room (ellipse), 60 s."""
    a = 2 * np.pi * t / t[-1]
    x, y = 10.0 + 7.0 * np.cos(a), 6.0 + 4.0 * np.sin(a)
    yaw = np.arctan2(4.0 * np.cos(a), -7.0 * np.sin(a))
    return t, np.stack([x, y], axis=1), yaw


def _write_tum(path: Path, t: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
    lines = [
        f"{s:.6f} {p[0]:.6f} {p[1]:.6f} 0 0 0 {np.sin(w / 2):.6f} {np.cos(w / 2):.6f}"
        for s, p, w in zip(t, xy, yaw)
    ]
    path.write_text("\n".join(lines) + "\n")


def _walls(
    w: float, h: float, res: float, drift: float, rng: np.random.Generator, noisy: bool = True
) -> np.ndarray:
    """ROS-order grid (row 0 = lowest y): a room with one inner wall; -1 unknown outside."""
    n_x, n_y = int(w / res) + 20, int(h / res) + 20
    grid = np.full((n_y, n_x), -1, dtype=np.int8)
    pad = 10
    grid[pad : n_y - pad, pad : n_x - pad] = 0
    shifts = [0] + ([int(round(drift / res))] if noisy and drift > 0.2 else [])
    for s in shifts:
        grid[pad + s, pad : n_x - pad] = 100
        grid[n_y - pad - 1, pad + s : n_x - pad] = 100
        grid[pad : n_y - pad, pad + s] = 100
        grid[pad : n_y - pad, n_x - pad - 1 - s] = 100
        grid[pad : n_y // 2, n_x // 2 + s] = 100
    if noisy:
        speck = rng.random(grid.shape) < 0.002
        grid[speck & (grid == 0)] = 60
    return grid


def _write_map(stem: Path, grid: np.ndarray, res: float, suffix: str = ".pgm") -> None:
    """map_server trinary PGM (or PNG, as maps/ holds) + YAML (image rows top = highest y)."""
    img = np.full(grid.shape, 205, dtype=np.uint8)
    img[grid == 0] = 254
    img[grid > 0] = (255 - grid[grid > 0].astype(np.int32) * 255 // 100).astype(np.uint8)
    Image.fromarray(np.flipud(img)).save(stem.with_suffix(suffix))
    stem.with_suffix(".yaml").write_text(
        f"image: {stem.name}{suffix}\nmode: trinary\nresolution: {res}\n"
        f"origin: [-0.5, -0.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )


def _write_run(root: Path, seq: str, alg: str, it: int, ref, rng: np.random.Generator) -> dict:
    d = layout.run_dir(root, seq, alg, it)
    (d / layout.LOGS_DIR).mkdir(parents=True, exist_ok=True)
    failed = (seq, alg, it) == FAILED
    rel_dir = str(d.relative_to(root))
    (d / layout.LOGS_DIR / f"{alg}.stderr.log").write_text(
        "".join(f"[{alg}] scan {i} matched\n" for i in range(120))
        + ("Segmentation fault (core dumped)\n" if failed else "")
    )
    (d / layout.LOGS_DIR / "harness.stdout.log").write_text("player: 301 scans replayed\n")
    run_json = {
        "status": "failed" if failed else "ok",
        "reason": "SLAM process exited with code -11 (SIGSEGV) at scan 142" if failed else None,
        "exit_codes": {alg: -11 if failed else 0, "harness": 0},
    }
    (d / layout.RUN_JSON).write_text(json.dumps(run_json))
    if failed:
        return {
            "sequence": seq,
            "algorithm": alg,
            "iteration": it,
            "status": "failed",
            "reason": run_json["reason"],
            "dir": rel_dir,
            "metrics": {},
            "resources": {},
            "wall_time_s": 8.2,
        }
    drift = DRIFT[alg] * (1 + 0.15 * rng.standard_normal())
    t, xy, yaw = ref
    est_xy = (
        xy
        + drift * np.stack([np.sin(t / 9.0), np.cos(t / 13.0)], axis=1)
        + 0.02 * rng.standard_normal(xy.shape)
    )
    _write_tum(d / layout.TRAJECTORY, t, est_xy, yaw)
    res = RESOLUTION[alg]
    maps = d / layout.MAPS_DIR
    maps.mkdir(exist_ok=True)
    frames = []
    final = _walls(20.0, 12.0, res, drift, rng)
    for k in range(4):
        g = final.copy()
        g[:, int(g.shape[1] * (k + 1) / 4) :] = -1
        _write_map(maps / layout.map_update_name(k), g, res, ".png")
        frames.append(Image.open(maps / f"{layout.map_update_name(k)}.png").convert("L"))
    _write_map(d / "map", final, res)
    frames[0].save(
        d / layout.MAP_GIF, save_all=True, append_images=frames[1:], duration=400, loop=0
    )
    has_ref = seq == SEQ_REF
    errs = np.linalg.norm(est_xy - xy, axis=1)
    rmse = float(np.sqrt(np.mean(errs**2))) if has_ref else None
    occ = float(np.mean(final > 50) + 0.01 * rng.random())
    corners = int(12 + 40 * drift + rng.integers(0, 5))
    enclosed = int(2 + 10 * drift + rng.integers(0, 2))
    metrics: dict[str, Any] = {
        "ate_rmse": rmse,
        "ate": (
            {
                "rmse": rmse,
                "mean": float(errs.mean()),
                "median": float(np.median(errs)),
                "std": float(errs.std()),
                "max": float(errs.max()),
                "n_matched": len(t),
                "alignment": "se2",
            }
            if has_ref
            else None
        ),
        "rpe": (
            {
                "delta": 1.0,
                "delta_unit": "m",
                "n_pairs": 250,
                "translation": {"rmse": 0.05 * drift + 0.002 * rng.random()},
                "rotation_deg": {"rmse": 0.4 * drift + 0.01 * rng.random()},
            }
            if has_ref
            else None
        ),
        "relations": (
            {
                "translation_mean": 0.3 * drift + 0.01 * rng.random(),
                "translation_std": 0.05 * drift,
                "rotation_mean": 0.02 * drift + 0.001,
                "rotation_mean_deg": float(np.degrees(0.02 * drift + 0.001)),
                "rotation_std": 0.004,
                "n_used": 280,
                "n_outside": 3,
            }
            if has_ref
            else None
        ),
        "occupied_proportion": occ,
        "occupied_proportion_all_cells": 0.6 * occ,  # unknown cells count as free
        "corners": corners,
        "enclosed_areas": enclosed,
        "parameters": {
            "corners": {"log_sigma": 1.0, "harris_k": 0.04, "min_blob_px": 4},
            "enclosed_areas": {"unknown_steps": 16},
            "ate": {"association": "interpolate", "alignment": "se2"},
        },
        "notes": [],
    }
    if alg == FINAL_ALGORITHM and has_ref:  # a SLAM that publishes a final trajectory
        _write_tum(d / layout.FINAL_TRAJECTORY, t, (est_xy + xy) / 2, yaw)
        metrics["final_trajectory"] = {
            "ate_rmse": rmse / 2 if rmse is not None else None,
            "ate": {**metrics["ate"], "rmse": metrics["ate"]["rmse"] / 2},
            "rpe": {
                **metrics["rpe"],
                "translation": {"rmse": metrics["rpe"]["translation"]["rmse"] / 2},
            },
            "relations": {
                **metrics["relations"],
                "translation_mean": metrics["relations"]["translation_mean"] / 2,
            },
        }
    else:
        metrics["final_trajectory"] = None
    resources = {
        "wall_time_s": 20.0 + rng.random(),
        "cpu_seconds": 5.0 + 10 * res + rng.random(),
        "peak_rss_bytes": int((150 + 20 * rng.random()) * 2**20),
        "cpu_percent": [[0.0, 80.0], [1.0, 95.0]],
        "per_scan_latency_ms": {
            "median": 4.0 + 30 * res + rng.random(),
            "p95": 9.0 + 60 * res + rng.random(),
            "n": 301,
        },
        "scans_processed": 301,
        "sequence_duration_s": 60.0,
        "real_time_factor": 3.0 + rng.random(),
        "harness_cpu_seconds": 2.0,
    }
    (d / layout.METRICS_JSON).write_text(json.dumps(metrics, indent=2))
    (d / layout.RESOURCES_JSON).write_text(json.dumps(resources, indent=2))
    if has_ref:
        (d / layout.RMSE_TXT).write_text(f"{rmse:.6f}\n")
    (d / layout.OCCUPIED_TXT).write_text(f"{occ:.6f}\n")
    (d / layout.CORNERS_TXT).write_text(f"{corners}\n")
    (d / layout.ENCLOSED_TXT).write_text(f"{enclosed}\n")
    return {
        "sequence": seq,
        "algorithm": alg,
        "iteration": it,
        "status": "ok",
        "reason": None,
        "dir": rel_dir,
        "metrics": metrics,
        "resources": resources,
        "wall_time_s": resources["wall_time_s"],
    }
