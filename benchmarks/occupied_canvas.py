"""The two occupied proportions (docs/metrics.md §2.1) of every algorithm of a results folder,
beside the canvas of its final maps (cells, and the share of them known), and the ranking of
the algorithms by each: how much of the all-cells number is the canvas.

    .venv/bin/python benchmarks/occupied_canvas.py RESULTS_DIR
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slam_bench.metrics.maps import load_map  # noqa: E402
from slam_bench.results import layout  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path)
    args = parser.parse_args()
    runs = json.loads((args.results / layout.RESULTS_JSON).read_text())["runs"]
    cells: dict[tuple[str, str], list[tuple[float, float, int, int]]] = {}
    for r in runs:
        m = r.get("metrics") or {}
        if r["status"] != layout.STATUS_OK or m.get("occupied_proportion_all_cells") is None:
            continue
        run = layout.run_dir(args.results, r["sequence"], r["algorithm"], r["iteration"])
        grid = load_map(run / layout.FINAL_MAP_YAML)
        known = int((grid.data >= 0).sum())
        cells.setdefault((r["sequence"], r["algorithm"]), []).append(
            (m["occupied_proportion"], m["occupied_proportion_all_cells"], grid.data.size, known)
        )
    for seq in sorted({s for s, _ in cells}):
        rows = [(alg, np.mean(v, axis=0), len(v)) for (s, alg), v in cells.items() if s == seq]
        print(f"{seq}")
        print(
            f"  {'algorithm':18} {'runs':>4} {'known cells':>11} {'all cells':>9}"
            f" {'canvas cells':>12} {'known':>6}"
        )
        for alg, (known_p, all_p, size, known), n in rows:
            print(
                f"  {alg:18} {n:>4} {known_p:11.4f} {all_p:9.4f} {size:12.0f} {known / size:6.1%}"
            )
        for title, col in (("known cells", 0), ("all cells", 1)):
            order = [alg for alg, v, _ in sorted(rows, key=lambda row: row[1][col])]
            print(f"  ranked by {title}: {', '.join(order)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
