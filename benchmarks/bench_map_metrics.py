"""Time the three map metrics on a realistic 4000x4000 office-like map, beside main's code before
the speed-up and beside cartographer-tuner 0.1.2, each in a fresh process, on the same files.

Run: .venv/bin/python benchmarks/bench_map_metrics.py [--size 4000] [--repeat 5]
         [--before /tmp/metrics-base]   # another checkout, e.g. main (git worktree add ...)
         [--large 20000]                # also a 20,000 x 20,000 map: time and peak RSS
The map (deterministic): unknown outside a building, rooms off corridors, walls 3-4 cells thick
with blurred probabilities (as a scale-mode SLAM map has), door gaps, furniture, sensor specks,
unobserved patches behind furniture. Written as map.yaml + map.pgm (scale mode, as the recorder
writes a run's final map). Prints, for ours, before and the peer:
- warm: load_map + the three metrics, best of --repeat in one process after one warm-up run,
  the best of --rounds such processes per party, run in interleaved rounds (bench_common.py:
  the machine's speed drifts);
- cold: a whole `slam-bench evaluate --map` process (imports, numba's cached kernels), best of 3;
- with --large: load + metrics on the large map in a fresh process, wall time and peak RSS
  (best of --rounds interleaved);
then the per-metric times of ours in this process. cartographer-tuner (requirements-bench.txt,
installed into .venv-bench by benchmarks/setup-bench-env.sh) computes its own versions of the
three metrics (its own parameters), so its values differ; the figures compare the work.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from benchmarks.bench_common import (
    ROOT,
    best_of,
    interleaved,
    load_average,
    peer_python,
    row,
    run_snippet,
)
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps import (
    count_corners,
    count_enclosed_areas,
    occupied_proportion,
    write_map,
)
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


BEFORE_LABEL = ["main at 9e7330d"]  # the --before folder, once given

QUOTED = {  # issue 12's figures for main at 9e7330d, used when --before is not given
    "warm": {"wall": 0.475, "cpu": float("nan")},
    "cold": {"wall": 1.24, "cpu": float("nan")},
    "large": {"wall": 16.5, "cpu": float("nan"), "rss_mb": 3400.0},
}

OURS = """
from slam_bench.metrics.maps import compute_map_metrics, load_map
def run():
    m = compute_map_metrics(load_map(MAP))
    return [m["occupied_proportion"], m["corners"], m["enclosed_areas"]]
run()  # warm-up: numba's kernels, OpenCV's buffers
wall, cpu, value = best_of(run, REPEAT)
print(json.dumps({"wall": wall, "cpu": cpu, "value": value, "rss_mb": peak_rss_mb()}))
"""

CARTO = """
from cartographer_tuner.metrics.calculators.pgm.corner_count_calculator import (
    CornerCountCalculator)
from cartographer_tuner.metrics.calculators.pgm.enclosed_areas_calculator import (
    EnclosedAreasCalculator)
from cartographer_tuner.metrics.calculators.pgm.occupied_proportion_calculator import (
    OccupiedProportionCalculator)
def run():
    out = []
    for cls in (OccupiedProportionCalculator, CornerCountCalculator, EnclosedAreasCalculator):
        for metric in cls(PGM, MAP).calculate().values():
            out.append(round(float(getattr(metric, "value", metric)), 6))
    return out
run()
wall, cpu, value = best_of(run, REPEAT)
print(json.dumps({"wall": wall, "cpu": cpu, "value": value, "rss_mb": peak_rss_mb()}))
"""

LARGE = """
from slam_bench.metrics.maps import compute_map_metrics, load_map
wall, cpu, value = best_of(lambda: compute_map_metrics(load_map(MAP)), 1)
value = [value["occupied_proportion"], value["corners"], value["enclosed_areas"]]
print(json.dumps({"wall": wall, "cpu": cpu, "value": value, "rss_mb": peak_rss_mb()}))
"""


def kernel_build() -> str:
    """Which build of the map kernels this checkout runs: a stale AOT module (the kernels edited
    since setup-env.sh built it) silently means the JIT, whose cold start is seconds slower."""
    from slam_bench.metrics.maps.kernels import KERNELS_ENV, aot_current

    if os.environ.get(KERNELS_ENV) == "jit":
        return f"JIT map kernels ({KERNELS_ENV}=jit)"
    if aot_current():
        return "AOT map kernels (current)"
    return (
        "JIT map kernels: the AOT build is absent or stale (python -m"
        " slam_bench.metrics.maps.build_kernels --if-stale), cold figures include numba"
    )


def cold_process(code_dir: Path, map_yaml: Path, out: Path, repeat: int = 3) -> dict:
    """Best wall time of a whole `python -m slam_bench evaluate --map` process (and its CPU)."""
    best: dict = {"error": "not run"}
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "slam_bench",
                "evaluate",
                "--map",
                str(map_yaml),
                "--out",
                str(out),
            ],
            cwd=code_dir,
            env={"PYTHONPATH": str(code_dir), "PATH": "/usr/bin:/bin"},
            capture_output=True,
            text=True,
            check=False,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            return {"error": (proc.stderr.strip().splitlines() or ["failed"])[-1]}
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        if "wall" not in best or wall < best["wall"]:
            best = {"wall": wall, "cpu": cpu}
    return best


def compare(
    title: str,
    ours: dict,
    before: dict | None,
    quoted: dict,
    peer: dict | None = None,
    peer_name: str = "",
) -> None:
    print(title)
    print(row("ours", ours))
    if before is not None:
        print(row(f"before ({BEFORE_LABEL[0]})", before, ours))
    else:
        print(row("before (issue 12's quoted figure)", quoted, ours))
    if peer is not None:
        print(row(peer_name, peer, ours))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--before", type=Path, help="another checkout (e.g. main) to time as well")
    ap.add_argument("--large", type=int, metavar="N", help="also an N x N map (e.g. 20000)")
    ap.add_argument(
        "--rounds",
        type=int,
        default=2,
        help="interleaved rounds of the warm and large processes (best of)",
    )
    args = ap.parse_args()
    before_dir = args.before.resolve() if args.before is not None else None
    if before_dir is not None:
        BEFORE_LABEL[0] = str(args.before)
    print(f"machine: {load_average()}")
    print(f"ours: {kernel_build()}")
    t0 = time.perf_counter()
    grid = office_map(args.size)
    print(
        f"map {args.size}x{args.size} built in {time.perf_counter() - t0:.2f} s;"
        f" {int((grid.data >= 0).sum())} known cells,"
        f" {len(set(np.unique(grid.data).tolist()))} distinct values"
    )
    with tempfile.TemporaryDirectory(prefix="bench_map_") as tmp:
        map_yaml = Path(tmp) / "map.yaml"
        write_map(grid, map_yaml, mode="scale")
        head = (
            f"MAP = {str(map_yaml)!r}\nPGM = {str(map_yaml.with_suffix('.pgm'))!r}\n"
            f"REPEAT = {args.repeat}\n"
        )
        carto_py = peer_python("cartographer_tuner")
        parties = {"ours": lambda: run_snippet(sys.executable, head + OURS, code_dir=ROOT)}
        if before_dir:
            parties["before"] = lambda: run_snippet(
                sys.executable, head + OURS, code_dir=before_dir
            )
        if carto_py:
            parties["carto"] = lambda: run_snippet(carto_py, head + CARTO)
        best = interleaved(parties, args.rounds)
        carto = best.get(
            "carto", {"error": "cartographer-tuner not installed (benchmarks/setup-bench-env.sh)"}
        )
        compare(
            f"warm: load_map + 3 metrics, best of {args.repeat} in a process, best of"
            f" {args.rounds} interleaved processes (target <= 250 ms wall)",
            best["ours"],
            best.get("before"),
            QUOTED["warm"],
            carto,
            "cartographer-tuner 0.1.2",
        )
        out = Path(tmp) / "out"
        compare(
            "cold: a `slam-bench evaluate --map` process, best of 3 (target <= 600 ms)",
            cold_process(ROOT, map_yaml, out),
            cold_process(before_dir, map_yaml, out) if before_dir else None,
            QUOTED["cold"],
        )
        del grid
        if args.large:
            large(args.large, Path(tmp), before_dir, args.rounds)
    per_metric(args.size, args.repeat)


def large(size: int, tmp: Path, before_dir: Path | None, rounds: int) -> None:
    """Build the big map in a child (it needs several GB while it is drawn), then time."""
    map_yaml = tmp / f"large{size}.yaml"
    build = (
        f"import sys; sys.path.insert(0, {str(ROOT)!r})\n"
        "from benchmarks.bench_map_metrics import office_map\n"
        "from slam_bench.metrics.maps import write_map\n"
        f"write_map(office_map({size}), {str(map_yaml)!r}, mode='scale')\n"
        "print('{}')\n"
    )
    made = run_snippet(sys.executable, build)
    if "error" in made:
        print(f"large map not built: {made['error']}")
        return
    head = f"MAP = {str(map_yaml)!r}\n"
    parties = {"ours": lambda: run_snippet(sys.executable, head + LARGE, code_dir=ROOT)}
    if before_dir:
        parties["before"] = lambda: run_snippet(sys.executable, head + LARGE, code_dir=before_dir)
    best = interleaved(parties, rounds)
    compare(
        f"large: load_map + 3 metrics on {size}x{size}, fresh process, best of {rounds}"
        " interleaved (target <= 6 s, <= 1.5 GB peak RSS)",
        best["ours"],
        best.get("before"),
        QUOTED["large"],
    )


def per_metric(size: int, repeat: int) -> None:
    grid = office_map(size)
    count_corners(grid)  # warm the cached references
    total = total_cpu = 0.0
    print("ours, per metric, in this process:")
    for name, fn in (
        ("occupied_proportion", lambda: occupied_proportion(grid)),
        ("corners", lambda: count_corners(grid)),
        ("enclosed_areas", lambda: count_enclosed_areas(grid)),
    ):
        dt, cpu, value = best_of(fn, repeat)
        total += dt
        total_cpu += cpu
        print(f"  {name:20s} {dt * 1000:8.1f} ms wall {cpu * 1000:8.1f} ms cpu   value {value}")
    n_bin = len(binarisations(grid, EnclosedParams()))
    print(
        f"  {'sum':20s} {total * 1000:8.1f} ms wall {total_cpu * 1000:8.1f} ms cpu"
        f"   ({n_bin} distinct binarisations in the 256-level unknown sweep)"
    )


if __name__ == "__main__":
    main()
