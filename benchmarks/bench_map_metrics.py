"""Time the three map metrics on a realistic 4000x4000 office-like map.

Run: .venv/bin/python benchmarks/bench_map_metrics.py [--size 4000] [--repeat 5]
The map (deterministic): unknown outside a building, rooms off corridors, walls 3-4 cells thick
with blurred probabilities (as a scale-mode SLAM map has), door gaps, furniture, sensor specks,
unobserved patches behind furniture. Prints the best-of-repeat time of each metric and the sum.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps import count_corners, count_enclosed_areas, occupied_proportion
from slam_bench.metrics.maps.enclosed import binarisations
from slam_bench.metrics.maps.params import EnclosedParams


def office_map(size: int = 4000, seed: int = 7) -> OccupancyGrid:
    """Office floor: free interior, walls, doors, furniture, noise; unknown outside."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((size, size), dtype=np.float32)  # occupancy 0..1 inside the building
    m = size // 10
    x0, y0, x1, y1 = m, m, size - m, size - int(1.5 * m)
    known = np.zeros((size, size), dtype=np.uint8)
    cv2.rectangle(known, (x0, y0), (x1, y1), 1, -1)
    walls = np.zeros((size, size), dtype=np.uint8)
    cv2.rectangle(walls, (x0, y0), (x1, y1), 1, 4)
    room = size // 16
    corridor = size // 40
    for cy in range(y0, y1 - room, room + corridor):  # rows of rooms above corridors
        cv2.line(walls, (x0, cy + room), (x1, cy + room), 1, 3)
        cv2.line(walls, (x0, cy + room + corridor), (x1, cy + room + corridor), 1, 3)
        for cx in range(x0, x1, room):
            cv2.line(walls, (cx, cy), (cx, cy + room), 1, 3)
            door = int(rng.integers(cx + 10, cx + room - 40))
            if rng.random() < 0.8:  # most rooms have an open door onto the corridor
                cv2.line(walls, (door, cy + room), (door + 30, cy + room), 0, 5)
            for _ in range(int(rng.integers(1, 4))):  # furniture, with unseen space behind
                fx = int(rng.integers(cx + 8, cx + room - 40))
                fy = int(rng.integers(cy + 8, cy + room - 30))
                w, h = (int(v) for v in rng.integers(8, 30, size=2))
                cv2.rectangle(walls, (fx, fy), (fx + w, fy + h), 1, 2)
                cv2.rectangle(known, (fx + 3, fy + 3), (fx + w - 3, fy + h - 3), 0, -1)
    occ[walls > 0] = 1.0
    occ = cv2.GaussianBlur(occ, (0, 0), 0.8)  # wall edges between free and occupied
    occ[walls > 0] = np.maximum(occ[walls > 0], 0.9)
    inside = known > 0
    occ[inside] += rng.random(int(inside.sum()), dtype=np.float32) * 0.08  # free-space noise
    specks = rng.integers(0, size, size=(size * 2, 2))
    occ[specks[:, 0], specks[:, 1]] = 1.0  # isolated hits (dust, people's legs)
    data = np.rint(np.clip(occ, 0, 1) * 100).astype(np.int8)
    data[~inside] = -1
    holes = rng.integers(0, size, size=(size // 2, 2))  # never-observed cells in free space
    data[holes[:, 0], holes[:, 1]] = -1
    return OccupancyGrid(data=data, resolution=0.05)


def _best(fn, repeat: int) -> tuple[float, float, object]:
    """Best wall time, the CPU time of that run (all threads), and the result."""
    best, cpu, out = float("inf"), 0.0, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall = time.perf_counter() - t0
        if wall < best:
            best, cpu = wall, time.process_time() - c0
    return best, cpu, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    t0 = time.perf_counter()
    grid = office_map(args.size)
    print(f"map {args.size}x{args.size} built in {time.perf_counter() - t0:.2f} s;"
          f" {int((grid.data >= 0).sum())} known cells,"
          f" {len(set(np.unique(grid.data).tolist()))} distinct values")
    count_corners(grid)  # warm the cached references
    total = total_cpu = 0.0
    for name, fn in (("occupied_proportion", lambda: occupied_proportion(grid)),
                     ("corners", lambda: count_corners(grid)),
                     ("enclosed_areas", lambda: count_enclosed_areas(grid))):
        dt, cpu, value = _best(fn, args.repeat)
        total += dt
        total_cpu += cpu
        print(f"{name:20s} {dt * 1000:8.1f} ms wall {cpu * 1000:8.1f} ms cpu   value {value}")
    n_bin = len(binarisations(grid, EnclosedParams()))
    print(f"{'sum':20s} {total * 1000:8.1f} ms wall {total_cpu * 1000:8.1f} ms cpu"
          f"   ({n_bin} distinct binarisations in the 256-level unknown sweep)")


if __name__ == "__main__":
    main()
