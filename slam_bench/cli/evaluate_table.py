"""`slam-bench evaluate --trajectory A.tum B.tum ...`: several estimates against one reference
(and/or relations), one row each, printed as a table and written to DIR/trajectories.csv; each
estimate's metrics.json in DIR/<name>/, the map's (if --map) in DIR itself."""

from __future__ import annotations

import argparse
import csv
import io
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from slam_bench.protocol import MAP_METRIC_VALUES
from slam_bench.results.atomic import write_text

__all__ = ["COLUMNS", "TABLE_CSV", "run_several", "table_rows"]

TABLE_CSV = "trajectories.csv"


def _get(*keys: str) -> Callable[[dict], Any]:
    def get(m: dict) -> Any:
        v: Any = m
        for k in keys:
            v = v.get(k) if isinstance(v, dict) else None
        return v

    return get


COLUMNS: tuple[tuple[str, Callable[[dict], Any]], ...] = (
    ("ate_rmse", _get("ate_rmse")),
    ("ate_mean", _get("ate", "mean")),
    ("ate_median", _get("ate", "median")),
    ("ate_std", _get("ate", "std")),
    ("ate_max", _get("ate", "max")),
    ("ate_matched", _get("ate", "n_matched")),
    ("rpe_trans_rmse", _get("rpe", "translation", "rmse")),
    ("rpe_rot_rmse_deg", _get("rpe", "rotation_deg", "rmse")),
    ("rel_trans_mean", _get("relations", "translation_mean")),
    ("rel_rot_mean_deg", _get("relations", "rotation_mean_deg")),
    ("rel_used", _get("relations", "n_used")),
)


def table_rows(table: list[tuple[str, dict]]) -> tuple[list[str], list[list[Any]]]:
    """(header, rows): the columns some trajectory has a value in."""
    cols = [(name, get) for name, get in COLUMNS if any(get(m) is not None for _, m in table)]
    header = ["trajectory", *(name for name, _ in cols)]
    return header, [[name, *(get(m) for _, get in cols)] for name, m in table]


def run_several(args: argparse.Namespace, params: dict) -> int:
    from slam_bench.metrics.evaluate import NO_MAP_NOTE, evaluate_trajectories

    table, map_metrics = evaluate_trajectories(
        args.trajectory,
        args.out,
        reference=args.reference,
        relations=args.relations,
        map_path=args.map,
        params=params,
    )
    header, rows = table_rows(table)
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([header, *rows])
    write_text(Path(args.out) / TABLE_CSV, buf.getvalue())
    cells = [header, *([_text(v) for v in row] for row in rows)]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    for i, r in enumerate(cells):
        print(
            "  ".join(
                c.rjust(w) if i and j else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths))
            ).rstrip()
        )
    if map_metrics is not None:
        print("map: " + ", ".join(f"{k} {_text(map_metrics[k])}" for k in MAP_METRIC_VALUES))
    for name, m in table:
        for note in m["notes"]:
            if note == NO_MAP_NOTE:  # the map, if any, is evaluated once, apart
                continue
            print(f"note: {name}: {note}", file=sys.stderr)
    print(f"written to {args.out}")
    return 0


def _text(v: Any) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return f"{v:.4f}"
    return str(v)
