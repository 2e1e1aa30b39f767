"""What does the harness cost beside the SLAM it measures? CPU of the player and the recorder
(which is the evaluator too) per scan played, its ratio to the SLAM's CPU, and the per-scan
latency, for this checkout and (with --before TREE) another checkout of slam_bench side by side
(--repeat runs of each, in interleaved rounds, median).

    python benchmarks/bench_harness.py [--algorithms tiny_slam,odom_slam] [--length 100]
        [--before /tmp/slam_bench-before] [--repeat 1] [--rate 0] [--output DIR]

Each run is one orchestrate of the default benchmark's synthetic sequence (seed 1, 100 m,
1,040 beams) with one algorithm, jobs 1, rate 0 (lockstep; --rate R plays at R times real
time, where timed sends and map writing share the harness process), in a child process that imports
slam_bench from the checkout measured (a `git worktree add /tmp/slam_bench-before 9e7330d`
measures the code before issue 12). CPU figures are each process's own CPU time (wait4's
rusage: start-up, the per-scan work and the end, all of it) divided by the scans played;
they do not depend on the machine's load much, the latency figures do: the script prints
`uptime` with them. ROS_DOMAIN_IDs from SLAM_BENCH_DOMAIN_BASE (default 21).

Where --before is not given, the figures issue 12 quotes for the code before it (measured on
the default benchmark: player 1.0, recorder 0.6, evaluator 0.25 ms per scan) are printed
beside this checkout's, labelled as quoted. A checkout that still runs the evaluator as a
process of its own has it counted in the "recorder + evaluator" row (its own row beside); one
that runs the recorder inside the player's process in lockstep has all three in the player's
row; this one runs them in the "harness" process in every mode.

Numba caches its compiled kernels next to the sources, per checkout: the first run of a fresh
checkout compiles the SLAM's and the metrics' kernels (~40 s of CPU in the evaluator alone,
measured), which is not what a benchmark costs. --warmup (default 1) runs that many short
discarded runs per checkout and algorithm first.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from benchmarks.bench_common import ROOT as REPO
from benchmarks.bench_common import rotated_rounds

# "harness": the player and the recorder as one process (nodes/harness.py); the others: older
# checkouts, where they were processes of their own ("evaluator" where it was its own)
PROCESSES = ("harness", "player", "recorder", "evaluator")
RECORDER_ROW = "recorder + evaluator"
QUOTED_BEFORE_MS = {"player": 1.0, "recorder": 0.6, "evaluator": 0.25}  # issue 12
WARMUP_LENGTH_M = 5.0
LIMITS = {"startup_timeout_s": 120, "wall_timeout_s": 1800}  # generous: a loaded machine
TARGET_MS_PER_SCAN = 0.5
TARGET_FRACTION_OF_TINY = 0.25


def _sequence(tmp: Path, length: float) -> dict[str, Any]:
    """The default benchmark's synthetic sequence, generated once for every run."""
    from slam_bench.datasets.synthetic import SyntheticOptions, generate

    gen = generate(tmp / "sequence", SyntheticOptions.from_dict({"length": length, "seed": 1}))
    return {"name": "synth", "path": str(gen.bag), "reference": str(gen.ground_truth_tum)}


def _one_run(
    tree: Path, algorithm: str, seq: dict[str, Any], out: Path, rate: float = 0.0
) -> dict[str, Any]:
    """orchestrate one run with slam_bench imported from `tree` (a child process)."""
    code = (
        "import io, sys, json\n"
        f"sys.path.insert(0, {str(tree)!r})\n"
        "from slam_bench.orchestration.config import parse_config\n"
        "from slam_bench.orchestration.orchestrate import orchestrate\n"
        f"doc = {{'iterations': 1, 'jobs': 1, 'rate': {rate!r}, 'limits': {LIMITS!r},"
        f" 'sequences': [{seq!r}],"
        f" 'algorithms': [{{'name': {algorithm!r}, 'builtin': {algorithm!r}}}]}}\n"
        f"cfg = parse_config(doc, base_dir={str(out)!r}, label='bench_harness')\n"
        "log = io.StringIO()\n"
        f"rc = orchestrate(cfg, {str(out)!r}, out=log, report=False)\n"
        "sys.exit(rc and print(log.getvalue(), file=sys.stderr) or rc)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(tree))
    subprocess.run([sys.executable, "-c", code], env=env, check=True, stdout=subprocess.DEVNULL)
    runs = json.loads((out / "results.json").read_text())["runs"]
    (run,) = runs
    if run["status"] != "ok":
        raise SystemExit(f"{tree} {algorithm}: run {run['status']}: {run['reason']}")
    return run


def _figures(run: dict[str, Any]) -> dict[str, Any]:
    res = run["resources"]
    scans = res.get("scans_published") or res.get("scans_processed")
    by = res.get("harness_cpu_by_process") or {}
    ms = {p: 1e3 * by[p] / scans for p in PROCESSES if by.get(p) is not None}
    if "recorder" in ms or "evaluator" in ms:  # else (lockstep) the recorder is in the player
        ms[RECORDER_ROW] = ms.get("recorder", 0.0) + ms.get("evaluator", 0.0)
    during = res.get("harness_cpu_during_playback_by_process") or {}  # newer checkouts only
    play = [v for v in during.values() if v is not None]
    lat = res.get("per_scan_latency_ms") or {}
    return {
        "scans": scans,
        "ms_per_scan": ms,
        "harness_ms_per_scan": sum(v for k, v in ms.items() if k in PROCESSES),
        "playback_ms_per_scan": 1e3 * sum(play) / scans if play else None,
        "slam_ms_per_scan": 1e3 * res["cpu_seconds"] / scans,
        "latency_median_ms": lat.get("median"),
        "latency_p95_ms": lat.get("p95"),
        "wall_s": run["wall_time_s"],
        "ate_rmse": (run.get("metrics") or {}).get("ate_rmse"),
    }


def _median_of(figs: list[dict[str, Any]]) -> dict[str, Any]:
    """Element-wise median over repeats (each process's ms/scan too)."""
    out: dict[str, Any] = {}
    for key, val in figs[0].items():
        if isinstance(val, dict):
            out[key] = {k: statistics.median(f[key].get(k, 0.0) for f in figs) for k in val}
        elif isinstance(val, (int, float)):
            vals = [f[key] for f in figs if f[key] is not None]
            out[key] = statistics.median(vals) if vals else None
        else:
            out[key] = val
    return out


def _measure(
    trees: dict[str, Path], algorithm: str, seq: dict[str, Any], args: argparse.Namespace, tmp: Path
) -> dict[str, dict[str, Any]]:
    """Each checkout's figures (median over --repeat), the runs of the checkouts interleaved
    in rounds, the order rotated each round: the machine's speed drifts (bench_common.py)."""
    for label, tree in trees.items():
        for k in range(args.warmup):  # numba's caches of this checkout (see the docstring)
            _one_run(tree, algorithm, args.warmup_sequence, tmp / f"{label}-{algorithm}-warmup{k}")
    figs: dict[str, list[dict[str, Any]]] = {label: [] for label in trees}
    for k, label in rotated_rounds(list(trees), args.repeat):
        out = tmp / f"{label}-{algorithm}-{k}"
        figs[label].append(_figures(_one_run(trees[label], algorithm, seq, out, args.rate)))
    medians = {label: _median_of(f) for label, f in figs.items()}
    if "before" in figs:  # round k's runs of both checkouts ran next to each other
        medians["after"]["round_ratios"] = [
            a["harness_ms_per_scan"] / b["harness_ms_per_scan"]
            for a, b in zip(figs["after"], figs["before"], strict=True)
        ]
    return medians


def _fmt(v: float | None, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _print(algorithm: str, after: dict[str, Any], before: dict[str, Any] | None) -> None:
    print(f"\n{algorithm}: {after['scans']} scans")
    label = "before (issue 12, quoted)" if before is None else "before (measured)"
    print(f"  {'':34s}{label:>26s}{'after':>12s}{'after/before':>14s}")

    def row(name: str, b: float | None, a: float | None, digits: int = 3) -> None:
        ratio = f"{a / b:.2f}" if a is not None and b else "-"
        print(f"  {name:34s}{_fmt(b, digits):>26s}{_fmt(a, digits):>12s}{ratio:>14s}")

    quoted = {
        **QUOTED_BEFORE_MS,
        RECORDER_ROW: QUOTED_BEFORE_MS["recorder"] + QUOTED_BEFORE_MS["evaluator"],
    }
    in_player = RECORDER_ROW not in after["ms_per_scan"]
    for p in (*PROCESSES, RECORDER_ROW):
        b = quoted.get(p) if before is None else before["ms_per_scan"].get(p)
        name = "player (+ recorder, evaluator)" if p == "player" and in_player else p
        row(f"{name} CPU ms/scan", b, after["ms_per_scan"].get(p))
    b_total = sum(QUOTED_BEFORE_MS.values()) if before is None else before["harness_ms_per_scan"]
    row("harness CPU ms/scan", b_total, after["harness_ms_per_scan"])
    row(
        "  of which during playback",
        before and before["playback_ms_per_scan"],
        after["playback_ms_per_scan"],
    )
    row("SLAM CPU ms/scan", before and before["slam_ms_per_scan"], after["slam_ms_per_scan"])
    frac_b = before and before["harness_ms_per_scan"] / before["slam_ms_per_scan"]
    row("harness / SLAM CPU", frac_b, after["harness_ms_per_scan"] / after["slam_ms_per_scan"])
    row("latency median ms", before and before["latency_median_ms"], after["latency_median_ms"])
    row("latency p95 ms", before and before["latency_p95_ms"], after["latency_p95_ms"])
    row("run wall s", before and before["wall_s"], after["wall_s"], 1)
    row("ATE RMSE m", before and before["ate_rmse"], after["ate_rmse"], 4)
    ratios = after.get("round_ratios") or []
    if len(ratios) > 1:  # the spread says how far one figure can be trusted on this machine
        print(
            f"  harness after/before by round: {', '.join(f'{r:.2f}' for r in ratios)}"
            f" (min {min(ratios):.2f}, median {statistics.median(ratios):.2f},"
            f" max {max(ratios):.2f})"
        )
    if before is not None:
        scaled = TARGET_MS_PER_SCAN / sum(QUOTED_BEFORE_MS.values())
        print(
            f"  the 0.5 ms/scan target as a ratio to the before code: <= {scaled:.2f}"
            f" (0.5 of the {sum(QUOTED_BEFORE_MS.values()):.2f} ms/scan issue 12 quotes)"
        )


def _print_scaled(after: dict[str, Any], before: dict[str, Any]) -> None:
    """The 0.5 ms/scan target as a ratio to the before code, which issue 12 measured at 1.85
    ms/scan: this machine's speed drifts (the same before code has measured 2.8-3.0 since),
    so the ratio is what carries over. Judged on the ratio of the medians and on the median
    round, both printed."""
    limit = TARGET_MS_PER_SCAN / sum(QUOTED_BEFORE_MS.values())
    ratio = after["harness_ms_per_scan"] / before["harness_ms_per_scan"]
    rounds = after.get("round_ratios") or [ratio]
    mid = statistics.median(rounds)
    print(
        f"  target as a ratio to the before code (<= {limit:.2f}): ratio of the medians"
        f" {ratio:.2f}, median round {mid:.2f}:"
        f" {'met' if max(ratio, mid) <= limit else 'NOT met'}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithms", default="tiny_slam,odom_slam")
    parser.add_argument("--length", type=float, default=100.0, help="synthetic path, m")
    parser.add_argument("--before", type=Path, help="another slam_bench checkout to compare")
    parser.add_argument(
        "--repeat", type=int, default=1, help="runs per figure (median), in interleaved rounds"
    )
    parser.add_argument(
        "--rate", type=float, default=0.0, help="playback rate (0: lockstep, the default)"
    )
    parser.add_argument("--output", type=Path, help="keep the results here (default: temp)")
    parser.add_argument(
        "--warmup",
        type=int,
        default=1,
        help="short discarded runs per checkout and algorithm (numba caches)",
    )
    args = parser.parse_args()
    os.environ.setdefault("SLAM_BENCH_DOMAIN_BASE", "21")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    with tempfile.TemporaryDirectory(prefix="bench_harness.") as t:
        tmp = args.output or Path(t)
        tmp.mkdir(parents=True, exist_ok=True)
        seq = _sequence(tmp, args.length)
        args.warmup_sequence = _sequence(tmp / "warmup", WARMUP_LENGTH_M) if args.warmup else None
        for algorithm in args.algorithms.split(","):
            trees = {"after": REPO}
            if args.before:
                trees["before"] = args.before.resolve()
            measured = _measure(trees, algorithm, seq, args, tmp)
            after, before = measured["after"], measured.get("before")
            _print(algorithm, after, before)
            if algorithm == "tiny_slam":
                ms = after["harness_ms_per_scan"]
                frac = ms / after["slam_ms_per_scan"]
                print(
                    f"  targets: harness <= {TARGET_MS_PER_SCAN} ms/scan: "
                    f"{'met' if ms <= TARGET_MS_PER_SCAN else 'NOT met'}"
                    f"; <= {TARGET_FRACTION_OF_TINY} x tiny_slam: "
                    f"{'met' if frac <= TARGET_FRACTION_OF_TINY else 'NOT met'}"
                )
                if before is not None:  # the same target at today's speed of this machine
                    _print_scaled(after, before)
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
