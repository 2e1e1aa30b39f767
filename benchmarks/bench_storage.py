"""How many bytes does one run on a large floor write? The files of an odom_slam run on the large
synthetic floor (2.1 km, 118,171 scans, map every 2 s of sequence time: ~1,480 updates of a
~4,900 x 3,600 map, the odometry drift included) with lossless PNG maps thinned to the map
budget, against what the same run wrote with a PGM per map update (before PNG and the budget).

    python benchmarks/bench_storage.py [--output DIR] [--sequence-dir DIR] [--budget-mb 200]
                                       [--duration S]

"PGM per update" is computed, not written (it would be ~15 GB): the run's own files outside
maps/ (the final map.pgm, the GIF, trajectory, metrics, logs: written the same way then), plus,
for every update the recorder received (logs/recorder.maps.tsv lists each, thinned or not),
the PGM of its size (header + one byte per cell) and its YAML. Target: the run's files at most
5 % of that. ROS_DOMAIN_ID: SLAM_BENCH_DOMAIN_BASE (default 39).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import large_floor_run  # noqa: E402

from slam_bench.results import layout  # noqa: E402

TARGET = 0.05


def tree_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def pgm_per_update_bytes(run_dir: Path) -> tuple[int, int]:
    """(bytes, updates) maps/ would have held as one PGM + YAML per update."""
    yamls = sorted((run_dir / layout.MAPS_DIR).glob("map_*.yaml"))
    yaml_size = max(p.stat().st_size for p in yamls)  # "map_NNNN.pgm" is as long as ".png"
    total = n = 0
    with open(run_dir / layout.LOGS_DIR / layout.MAP_UPDATES_LOG, encoding="utf-8") as fh:
        for row in csv.DictReader(fh, delimiter="\t"):
            w, h = int(row["width"]), int(row["height"])
            total += len(f"P5\n{w} {h}\n255\n") + w * h + yaml_size
            n += 1
    return total, n


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, help="keep the run here (default: a temp dir)")
    parser.add_argument("--sequence-dir", type=Path, help="the generated large floor (cached)")
    parser.add_argument(
        "--budget-mb",
        type=float,
        default=None,
        help="storage.map_budget_mb (default: the config default, 200)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="play only the first S seconds of the sequence (default: all)",
    )
    args = parser.parse_args()
    os.environ.setdefault("SLAM_BENCH_DOMAIN_BASE", "39")
    with tempfile.TemporaryDirectory(prefix="bench_storage.") as tmp:
        out = args.output or Path(tmp) / "results"
        seq_dir = args.sequence_dir or Path(tmp) / "large-floor"
        run_dir = large_floor_run.run(
            out, seq_dir, duration=args.duration, budget_mb=args.budget_mb
        )
        report(run_dir)
    return 0


def report(run_dir: Path) -> None:
    rj = json.loads((run_dir / layout.RUN_JSON).read_text())
    storage = rj["recorder"]["map_storage"]
    run_total = tree_bytes(run_dir)
    maps_now = tree_bytes(run_dir / layout.MAPS_DIR)
    maps_pgm, updates = pgm_per_update_bytes(run_dir)
    before = run_total - maps_now + maps_pgm
    final = run_dir / layout.FINAL_MAP_PGM
    print(f"run folder: {run_dir}")
    print(
        f"map updates received {storage['received']} ({updates} in the maps log), kept "
        f"{storage['kept']} on a stride of {storage['stride']}, budget "
        f"{storage['budget_bytes'] / 1e6:g} MB"
    )
    print(
        f"final map {final.stat().st_size / 1e6:.1f} MB (PGM), recorder map writing "
        f"{rj['recorder']['map_write_s']:.1f} s"
    )
    print(f"maps/ now:            {maps_now / 1e6:10.1f} MB (PNG, thinned to the budget)")
    print(f"maps/ PGM per update: {maps_pgm / 1e6:10.1f} MB")
    print(f"run, all files, now:            {run_total / 1e6:10.1f} MB")
    print(f"run, all files, PGM per update: {before / 1e6:10.1f} MB")
    ratio = run_total / before
    print(
        f"ratio {ratio * 100:.2f} % (target <= {TARGET * 100:g} %): "
        f"{'met' if ratio <= TARGET else 'NOT met'}"
    )


if __name__ == "__main__":
    sys.exit(main())
