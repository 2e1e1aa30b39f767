"""ATE on 100,000 poses: read both TUM files, associate, align (SE(2)), RMSE; ours beside main's
code before the speed-up and beside evo 1.38.1 on the same files, each in a fresh process.

    .venv/bin/python benchmarks/bench_ate.py [--poses 100000] [--repeat 5]
        [--before /tmp/metrics-base]   # another checkout, e.g. main (git worktree add ...)

The trajectories (deterministic): a reference at 20 Hz along a wandering path; an estimate of
as many poses, 13 ms off the reference stamps (so association interpolates), with drift and
noise, in another frame (so alignment matters). evo is GPL and runs only here, in its own
process (benchmarks/setup-bench-env.sh puts it in .venv-bench; .venv has it for the tests).
evo associates by nearest stamp (max_diff 0.02 s) and aligns in SE(3), so its RMSE differs a
little from ours (interpolation, SE(2)); the figures compare the work, the values are shown.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from benchmarks.bench_common import ROOT, load_average, peer_python, row, run_snippet
from slam_bench.core.types import Trajectory
from slam_bench.datasets.tum import write_tum

BEFORE_QUOTED = {"wall": 0.52, "cpu": float("nan")}  # issue 12, main at 9e7330d

OURS = """
import sys
from slam_bench.datasets.tum import read_tum
from slam_bench.metrics.trajectory import ate
def run():
    return ate(read_tum(EST), read_tum(REF)).rmse
wall, cpu, value = best_of(run, REPEAT)
print(json.dumps({"wall": wall, "cpu": cpu, "value": round(value, 6)}))
"""

EVO = """
import copy
from evo.core import metrics, sync
from evo.tools import file_interface
def run():
    ref = file_interface.read_tum_trajectory_file(REF)
    est = file_interface.read_tum_trajectory_file(EST)
    ref, est = sync.associate_trajectories(ref, est, max_diff=0.02)
    est.align(ref, correct_scale=False)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    return ape.get_statistic(metrics.StatisticsType.rmse)
wall, cpu, value = best_of(run, REPEAT)
print(json.dumps({"wall": wall, "cpu": cpu, "value": round(value, 6)}))
"""


def make_files(folder: Path, n: int) -> tuple[Path, Path]:
    rng = np.random.default_rng(12)
    t = 1_700_000_000.0 + np.arange(n) / 20.0
    heading = np.cumsum(rng.normal(0.0, 0.02, n))
    step = 0.05 + 0.02 * np.sin(np.arange(n) / 500.0)
    xy = np.column_stack([np.cumsum(step * np.cos(heading)), np.cumsum(step * np.sin(heading))])
    ref = Trajectory(t, xy, heading)
    drift = np.cumsum(rng.normal(0.0, 0.002, (n, 2)), axis=0)
    c, s = np.cos(0.7), np.sin(0.7)
    exy = (xy + drift + rng.normal(0.0, 0.01, (n, 2))) @ np.array([[c, s], [-s, c]]) + [3.0, -2.0]
    est = Trajectory(t + 0.013, exy, heading + 0.7 + rng.normal(0.0, 0.005, n))
    ref_path, est_path = folder / "reference.tum", folder / "estimate.tum"
    write_tum(ref_path, ref)
    write_tum(est_path, est)
    return ref_path, est_path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--before", type=Path, help="another checkout (e.g. main) to time as well")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_ate_") as tmp:
        ref, est = make_files(Path(tmp), args.poses)
        head = f"REF = {str(ref)!r}\nEST = {str(est)!r}\nREPEAT = {args.repeat}\n"
        print(
            f"ATE on {args.poses} poses, read + associate + align + RMSE, best of"
            f" {args.repeat} ({load_average()})"
        )
        ours = run_snippet(sys.executable, head + OURS, code_dir=ROOT)
        print(row("ours", ours))
        if args.before is not None:
            before = run_snippet(sys.executable, head + OURS, code_dir=args.before.resolve())
            print(row(f"before ({args.before})", before, ours))
        else:
            print(row("before (issue 12's quoted figure)", BEFORE_QUOTED, ours))
        evo_py = peer_python("evo")
        evo = (
            run_snippet(evo_py, head + EVO)
            if evo_py
            else {"error": "evo not installed (benchmarks/setup-bench-env.sh)"}
        )
        print(row("evo 1.38.1", evo, ours))
        print("  target: ours <= 150 ms wall")


if __name__ == "__main__":
    main()
