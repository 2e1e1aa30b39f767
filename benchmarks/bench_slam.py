"""Per-scan speed and accuracy of the built-in cores (tiny, hector, gmapping, viny, cartographer;
odometry),
without ROS: each core gets the scans and odometry exactly as the SLAM node would (same
message precision, same odometry pairing), so its poses equal a harness run's.

    .venv/bin/python benchmarks/bench_slam.py --sequence synthetic
    .venv/bin/python benchmarks/bench_slam.py --sequence synthetic-large-motion  # ~1 Hz log
    .venv/bin/python benchmarks/bench_slam.py --sequence ../shared/datasets/intel-raw-part \
        --relations ../shared/datasets/intel/intel.relations

Reports per-scan processing time (median, p95; wall clock, and CPU time of the thread, which
the other processes on a shared machine do not inflate), the real-time factor (sequence
duration / processing time) and, where a reference exists, ATE RMSE (SE(2)-aligned), and where
relations are given, the Kümmerle relation error (translation m, rotation rad, mean ± std).
For cores that update only now and then (gmapping's filter), the time of the scans that ran an
update is reported apart (update_median_ms, update_p95_ms, and the same in CPU time).

    .venv/bin/python benchmarks/bench_slam.py --algorithms odom,gmapping --keep-every 40

`--maps DIR` writes each core's final map (after a graph SLAM's final optimisation, as the
node publishes it at the end) to DIR/<algorithm>.yaml + .png in map_server's scale mode (what a
harness run records and scores) and DIR/<algorithm>_trinary.* (map_saver's thresholds), and
adds the map metrics of both (occupied proportion, corners, enclosed areas, docs/metrics.md §2)
to the row.

`--trajectories DIR` writes each core's poses as DIR/<algorithm>.tum, for a graph SLAM also
<algorithm>_final.tum and <algorithm>_local_to_global.txt (stamp x y yaw of the scans at which
a new local-to-global transform, i.e. an optimisation's result, was first used): what a
per-scan error plotted against time needs.

`--keep-every K` replays only every K-th scan with its odometry (a 40 Hz sequence becomes a
1 Hz one, with large motion between scans), `--seed N` sets the core's seed where it has one.

For the graph SLAM (cartographer) also: the p95 per-scan time of the scans during which a
background optimisation ran, the median / p95 time of one loop-closure search, every
optimisation as [nodes, submaps, constraints, iterations, ms] (cost against graph size), the
final optimisation's time and the wall-clock real-time factor of the whole run (background
work included). Its ATE / relation errors are of the poses as published, scan by scan; the
final_* figures are of every scan re-expressed after the final optimisation (offline).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from slam_bench.core.types import Pose2D, Sequence, Trajectory  # noqa: E402
from slam_bench.core.wire import as_received  # noqa: E402
from slam_bench.slam.odom_pairing import pair_in_log_order  # noqa: E402
from slam_bench.slam.registry import BUILTINS  # noqa: E402


def make_core(name: str, laser_pose: Pose2D, overrides: dict):
    """The core of a built-in by its short name (tiny, cartographer, ...; slam/registry.py)."""
    by_short = {b.short_name: b for b in BUILTINS.values()}
    if name not in by_short:
        raise SystemExit(f"unknown algorithm {name!r} (known: {', '.join(by_short)})")
    return by_short[name].make_core(laser_pose=laser_pose, **overrides)


def run(
    seq: Sequence,
    name: str,
    limit: int | None,
    overrides: dict,
    keep_every: int = 1,
    pace: float = 0.0,
) -> dict:
    """Feed one core the sequence as the node gets it (core/wire.py: the float32 fields of a
    LaserScan message, yaw through a quaternion) with the node's odometry pairing
    (slam/odom_pairing.py), streaming: one scan in memory at a time."""
    core = make_core(name, seq.laser_pose, overrides)
    stamps: list[float] = []
    poses: list[tuple[float, float, float]] = []
    times: list[float] = []  # wall and CPU time per scan
    cpu: list[float] = []
    update_times: list[float] = []  # of the scans that ran a filter update (gmapping)
    update_cpu: list[float] = []
    during_opt: list[bool] = []  # True where a background optimisation ran during the scan
    landed: list[tuple[float, float, float, float]] = []  # (stamp, local-to-global) changes
    graph = getattr(core, "graph", None)
    beams = 0
    w0 = time.perf_counter()
    first_stamp = None
    for k, (scan, odom) in enumerate(pair_in_log_order(as_received(seq.events()))):
        if k % keep_every:
            continue
        if limit and len(stamps) >= limit:
            break
        if pace > 0:  # no faster than `pace` x real time, as a player at that rate would
            first_stamp = scan.stamp if first_stamp is None else first_stamp
            wait = (scan.stamp - first_stamp) / pace - (time.perf_counter() - w0)
            if wait > 0:
                time.sleep(wait)
        busy = graph is not None and graph.optimizing.is_set()
        updates = getattr(core, "updates", None)
        c0 = time.thread_time()
        t0 = time.perf_counter()
        p = core.process(scan, odom)
        times.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        if updates is not None and core.updates > updates and len(stamps) > 0:
            update_times.append(times[-1])
            update_cpu.append(cpu[-1])
        during_opt.append(busy or (graph is not None and graph.optimizing.is_set()))
        stamps.append(scan.stamp)
        poses.append((p.x, p.y, p.yaw))
        if graph is not None:
            l2g = tuple(float(v) for v in graph.local_to_global)
            if not landed or landed[-1][1:] != l2g:
                landed.append((scan.stamp, *l2g))
        beams = len(scan.ranges)
    poses_a = np.array(poses)
    traj = Trajectory(np.array(stamps), poses_a[:, :2], poses_a[:, 2])
    t = np.array(times[1:]) * 1e3  # the first scan only initialises the map
    c = np.array(cpu[1:]) * 1e3  # CPU time: what the wall time would be on an idle core
    duration = float(np.max(stamps) - np.min(stamps))
    extra: dict = {}
    if update_times:
        u = np.array(update_times) * 1e3
        uc = np.array(update_cpu) * 1e3
        extra = {
            "updates": len(u),
            "update_median_ms": float(np.median(u)),
            "update_p95_ms": float(np.percentile(u, 95)),
            "update_cpu_median_ms": float(np.median(uc)),
            "update_cpu_p95_ms": float(np.percentile(uc, 95)),
        }
    if graph is not None:
        extra.update(graph_figures(core, graph, np.array(during_opt[1:]), t, duration, w0))
        # every scan after the final optimisation, as the node publishes it at the end
        final = np.array([(q.x, q.y, q.yaw) for q in core.final_trajectory()])
        extra["final_trajectory"] = Trajectory(np.array(stamps), final[:, :2], final[:, 2])
        extra["local_to_global"] = landed
    return {
        "algorithm": name,
        "scans": len(stamps),
        "beams": beams,
        "median_ms": float(np.median(t)),
        "p95_ms": float(np.percentile(t, 95)),
        "mean_ms": float(np.mean(t)),
        "real_time_factor": duration / float(np.sum(times)),
        "cpu_median_ms": float(np.median(c)),
        "cpu_p95_ms": float(np.percentile(c, 95)),
        "cpu_real_time_factor": duration / float(np.sum(cpu)),
        # scans whose matcher started from a sweep of the odometry-error window (large motion)
        "swept_scans": int(getattr(core, "swept", 0)),
        **extra,
        "trajectory": traj,
        "core": core,
    }


def graph_figures(
    core, graph, during_opt: np.ndarray, t_ms: np.ndarray, duration: float, w0: float
) -> dict:
    """A graph SLAM's extra figures: per-scan p95 while an optimisation ran, loop-closure
    search times, each optimisation's time against the graph size, and the wall time of the
    whole run including the queued work and the final optimisation (core.finish())."""
    backlog_t0 = time.perf_counter()
    graph.wait()
    backlog_s = time.perf_counter() - backlog_t0
    f0 = time.perf_counter()
    core.finish()
    final_s = time.perf_counter() - f0
    total_wall = time.perf_counter() - w0
    search = np.array(graph.builder.stats.seconds) * 1e3
    opts = graph.stats.optimizations
    out = {
        "scans_during_optimization": int(during_opt.sum()),
        "p95_ms_during_optimization": (
            float(np.percentile(t_ms[during_opt], 95)) if during_opt.any() else None
        ),
        "nodes": len(graph.nodes),
        "submaps": len(graph.submaps),
        "loop_closure_searches": len(search),
        "loop_closures_accepted": graph.builder.stats.accepted,
        "search_median_ms": float(np.median(search)) if len(search) else None,
        "search_p95_ms": float(np.percentile(search, 95)) if len(search) else None,
        "optimizations": [
            [o.nodes, o.submaps, o.constraints, o.iterations, round(o.seconds * 1e3, 1)]
            for o in opts[:-1]
        ],
        "final_optimization_s": final_s,
        "deferred_node_searches": graph.stats.deferred_node_searches,
        "backlog_after_last_scan_s": backlog_s,
        "wall_real_time_factor": duration / total_wall,
    }
    core.close()
    return out


def on_scan_stamps(relations: list, stamps: np.ndarray, tol: float = 1e-4) -> list:
    """Relations whose two endpoints are scan stamps (within tol): no interpolation across
    a scan the log does not have (intel-raw-part: 1030 of 2984)."""
    s = np.sort(stamps)

    def on(t: float) -> bool:
        i = int(np.searchsorted(s, t))
        return any(0 <= j < len(s) and abs(s[j] - t) <= tol for j in (i - 1, i))

    return [r for r in relations if on(r.t1) and on(r.t2)]


def accuracy(result: dict, seq: Sequence, relations) -> dict:
    out: dict = {}
    traj: Trajectory = result["trajectory"]
    if seq.reference is not None:
        from slam_bench.metrics.trajectory.ate import ate

        out["ate_rmse_m"] = ate(traj, seq.reference, alignment="se2").rmse
    if relations:
        from slam_bench.metrics.trajectory.relations import relation_errors

        relations = on_scan_stamps(relations, traj.stamps)
        r = relation_errors(traj.sorted_by_time(), relations)
        out["relations_used"] = r.n_used
        out["rel_trans_m"] = f"{r.translation_mean:.3f} ± {r.translation_std:.3f}"
        out["rel_rot_rad"] = f"{r.rotation_mean:.4f} ± {r.rotation_std:.4f}"
    return out


def write_trajectories(res: dict, folder: Path, name: str) -> None:
    from slam_bench.datasets.tum import write_tum

    folder.mkdir(parents=True, exist_ok=True)
    write_tum(folder / f"{name}.tum", res["trajectory"])
    if "final_trajectory" in res:
        write_tum(folder / f"{name}_final.tum", res["final_trajectory"])
        (folder / f"{name}_local_to_global.txt").write_text(
            "".join(
                f"{t:.6f} {x:.6f} {y:.6f} {yaw:.6f}\n" for t, x, y, yaw in res["local_to_global"]
            )
        )


def final_map(core, stem: Path) -> dict:
    """Write the core's map (stem.yaml + stem.png) and return its map metrics."""
    from slam_bench.metrics.maps import compute_map_metrics
    from slam_bench.metrics.maps.io import load_map, write_map

    grid = core.occupancy_grid()
    stem.parent.mkdir(parents=True, exist_ok=True)
    keys = ("occupied_proportion", "corners", "enclosed_areas")
    # scale: what the harness's recorder writes and its evaluator scores
    write_map(grid, stem.with_suffix(".yaml"), mode="scale", image_format="png")
    m = compute_map_metrics(load_map(stem.with_suffix(".yaml")))
    # trinary (map_saver's thresholds): a map's geometry without its probabilities between
    tri = stem.with_name(stem.name + "_trinary.yaml")
    write_map(grid, tri, mode="trinary", image_format="png")
    t = compute_map_metrics(load_map(tri))
    return {
        "map": str(stem.with_suffix(".png")),
        "map_size_px": [grid.width, grid.height],
        **{k: m[k] for k in keys},
        **{f"trinary_{k}": t[k] for k in keys},
    }


def open_sequence(arg: str, synth_dir: str, synth_options: dict | None = None) -> Sequence:
    """`synthetic` = the synthetic sequence (the default one unless options are given;
    generated once into synth_dir, cached by the generator), `synthetic-large-motion` = its
    LARGE_MOTION variant (plus any options given), else any path the readers accept."""
    from slam_bench.datasets.open import open_sequence as opener

    if arg in ("synthetic", "synthetic-large-motion"):
        from slam_bench.datasets.synthetic import SyntheticOptions, generate
        from slam_bench.datasets.synthetic.options import LARGE_MOTION

        given = dict(LARGE_MOTION) if arg == "synthetic-large-motion" else {}
        given.update(synth_options or {})
        out = generate(synth_dir, SyntheticOptions.from_dict(given))
        return opener(out.bag, reference=out.ground_truth_tum)
    return opener(arg)


def default_synth_dir(sequence: str, synth_options: dict | None) -> str:
    """The default sequence keeps its old folder; any other options get their own (a variant
    must never overwrite the default that other runs reuse)."""
    name = "slam_bench_synth_default"
    if sequence == "synthetic-large-motion":
        name = "slam_bench_synth_large_motion"
    if synth_options:
        digest = hashlib.sha256(json.dumps(synth_options, sort_keys=True).encode()).hexdigest()
        name += "_" + digest[:12]
    return str(Path(tempfile.gettempdir()) / name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sequence", default="synthetic")
    ap.add_argument("--algorithms", default="odom,tiny,hector,gmapping,viny,cartographer")
    ap.add_argument("--relations", default=None)
    ap.add_argument(
        "--synth-dir",
        default=None,
        help="folder of the generated synthetic sequence (default: one per set of "
        "options in the temporary folder)",
    )
    ap.add_argument(
        "--synthetic-options",
        default=None,
        help="generator options of the synthetic sequence as JSON (see `slam-bench synth --help`)",
    )
    ap.add_argument(
        "--synth",
        action="append",
        default=[],
        help="synthetic option KEY=VALUE, e.g. length=400 (added to --synthetic-options)",
    )
    ap.add_argument("--limit", type=int, default=None, help="first N scans only")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        help="core parameter override ALGO.KEY=VALUE (JSON value)",
    )
    ap.add_argument("--json", default=None, help="write the table as JSON here")
    ap.add_argument(
        "--trajectories",
        default=None,
        metavar="DIR",
        help="write each core's trajectories (TUM) here",
    )
    ap.add_argument(
        "--maps",
        default=None,
        metavar="DIR",
        help="write each core's final map here and add its map metrics",
    )
    ap.add_argument(
        "--keep-every",
        type=int,
        default=1,
        help="replay every K-th scan only, with its odometry (large motion)",
    )
    ap.add_argument("--seed", type=int, default=None, help="seed of the stochastic cores")
    ap.add_argument(
        "--pace",
        type=float,
        default=0.0,
        help="feed scans at most this many times faster than real time (0 = as "
        "fast as the core goes): a graph SLAM's background work then keeps "
        "up as it would behind a player at that rate",
    )
    args = ap.parse_args()
    synth_options = json.loads(args.synthetic_options) if args.synthetic_options else None
    if args.synth:
        synth_options = {
            **(synth_options or {}),
            **{k: json.loads(v) for k, v in (o.split("=", 1) for o in args.synth)},
        }
    synth_dir = args.synth_dir or default_synth_dir(args.sequence, synth_options)
    seq = open_sequence(args.sequence, synth_dir, synth_options)
    relations = None
    if args.relations:
        from slam_bench.datasets.relations import read_relations

        relations = read_relations(args.relations)
    rows = []
    for name in args.algorithms.split(","):
        overrides = (
            {} if args.seed is None or name not in ("tiny", "gmapping") else {"seed": args.seed}
        )
        for s in args.set:
            key, eq, value = s.partition("=")
            algo, dot, k = key.partition(".")
            if not (eq and dot and k):
                raise SystemExit(f"--set {s!r}: expected ALGO.KEY=VALUE (e.g. tiny.quality=50)")
            if algo == name:
                overrides[k] = json.loads(value)
        res = run(seq, name, args.limit, overrides, max(1, args.keep_every), args.pace)
        row = {
            k: v
            for k, v in res.items()
            if k not in ("trajectory", "core", "final_trajectory", "local_to_global")
        }
        row.update(accuracy(res, seq, relations))
        if "final_trajectory" in res:
            final = accuracy({"trajectory": res["final_trajectory"]}, seq, relations)
            row.update({f"final_{k}": v for k, v in final.items()})
        if args.trajectories:
            write_trajectories(res, Path(args.trajectories), name)
        if args.maps:
            row.update(final_map(res["core"], Path(args.maps) / name))
        rows.append(row)
        print(json.dumps(row), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
