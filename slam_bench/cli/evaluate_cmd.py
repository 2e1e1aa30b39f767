"""`slam-bench evaluate`: the metrics of a map, a trajectory or both without running anything,
e.g. to score a map made elsewhere or to recompute a run after changing a parameter. Several
trajectories against one reference give a table (cli/evaluate_table.py), as evo_res does."""

from __future__ import annotations

import argparse
import sys

from slam_bench.cli.numbers import finite
from slam_bench.errors import ConfigError
from slam_bench.metrics.trajectory.alignment import ALIGNMENTS
from slam_bench.metrics.trajectory.rpe import DELTA_UNITS
from slam_bench.protocol import FINAL_TRAJECTORY_SECTION, MAP_METRIC_VALUES


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--map", metavar="MAP", help="map_server YAML, or a bare PGM/PNG")
    parser.add_argument(
        "--trajectory",
        nargs="+",
        metavar="EST.tum",
        help="estimated trajectory (TUM); several: one table row each",
    )
    parser.add_argument(
        "--final-trajectory",
        metavar="FINAL.tum",
        help="a run's final trajectory (trajectory_final.tum: a graph SLAM's whole sequence "
        "after its final optimisation), scored apart as metrics.json final_trajectory; "
        "needs exactly one --trajectory",
    )
    parser.add_argument("--reference", metavar="REF.tum", help="reference trajectory (TUM)")
    parser.add_argument("--relations", metavar="FILE", help="Kümmerle relations file")
    parser.add_argument(
        "--alignment", choices=ALIGNMENTS, help="alignment before ATE (default se2)"
    )
    parser.add_argument(
        "--max-gap",
        type=float,
        metavar="S",
        help="longest estimate gap (s) to interpolate over, for every metric (default 0.5)",
    )
    parser.add_argument("--rpe-delta", type=float, metavar="D", help="RPE stretch (default 1)")
    parser.add_argument("--rpe-unit", choices=DELTA_UNITS, help="unit of --rpe-delta (default m)")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder for the result files")


def _params(args: argparse.Namespace) -> dict:
    """Only what the user set: the defaults live in slam_bench.metrics.evaluate."""
    finite(args.max_gap, "--max-gap", minimum=0.0)
    finite(args.rpe_delta, "--rpe-delta", minimum=0.0, strict=True)
    params: dict = {"ate": {}, "rpe": {}, "relations": {}}
    if args.alignment is not None:
        params["ate"]["alignment"] = args.alignment
    if args.max_gap is not None:
        for group in ("ate", "rpe", "relations"):
            params[group]["max_gap_s"] = args.max_gap
    if args.rpe_delta is not None:
        params["rpe"]["delta"] = args.rpe_delta
    if args.rpe_unit is not None:
        params["rpe"]["delta_unit"] = args.rpe_unit
    return params


def run(args: argparse.Namespace) -> int:
    from slam_bench.metrics.evaluate import evaluate_files

    if args.trajectory is not None and len(args.trajectory) > 1:
        if args.final_trajectory is not None:
            raise ConfigError(
                "evaluate: --final-trajectory goes with one --trajectory (the "
                "per-scan trajectory of the same run), not several"
            )
        from slam_bench.cli.evaluate_table import run_several

        return run_several(args, _params(args))
    m = evaluate_files(
        args.map,
        args.out,
        trajectory=args.trajectory[0] if args.trajectory else None,
        reference=args.reference,
        relations=args.relations,
        params=_params(args),
        final_trajectory=args.final_trajectory,
    )
    for key in ("ate_rmse", *MAP_METRIC_VALUES):
        print(f"{key}: {'n/a' if m[key] is None else m[key]}")
    if m["relations"] is not None:
        r = m["relations"]
        print(
            f"relations: {r['translation_mean']:.4f} ± {r['translation_std']:.4f} m, "
            f"{r['rotation_mean_deg']:.3f} ± {r['rotation_std_deg']:.3f} deg "
            f"({r['n_used']} used, {r['n_outside']} outside)"
        )
    final = m.get(FINAL_TRAJECTORY_SECTION)
    if isinstance(final, dict):
        rmse = final["ate_rmse"]
        print(f"final trajectory: ate_rmse: {'n/a' if rmse is None else rmse}")
        if final.get("relations") is not None:
            r = final["relations"]
            print(
                f"final trajectory: relations: {r['translation_mean']:.4f} ± "
                f"{r['translation_std']:.4f} m, {r['rotation_mean_deg']:.3f} ± "
                f"{r['rotation_std_deg']:.3f} deg ({r['n_used']} used)"
            )
    for note in m["notes"]:
        print(f"note: {note}", file=sys.stderr)
    print(f"written to {args.out}")
    return 0
