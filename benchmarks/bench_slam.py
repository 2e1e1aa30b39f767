"""Per-scan speed and accuracy of the built-in cores (tiny, hector, odometry baseline),
without ROS: the cores are fed in log order exactly as the node would feed them.

    .venv/bin/python benchmarks/bench_slam.py --sequence synthetic
    .venv/bin/python benchmarks/bench_slam.py --sequence ../shared/datasets/intel-raw-part \
        --relations ../shared/datasets/intel/intel.relations

Reports per-scan processing time (median, p95; wall clock, and CPU time of the thread, which
the other processes on a shared machine do not inflate), the real-time factor (sequence
duration / processing time) and, where a reference exists, ATE RMSE (SE(2)-aligned), and where
relations are given, the Kümmerle relation error (translation m, rotation rad, mean ± std).
"""
from __future__ import annotations

import argparse
import bisect
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from slam_bench.core.geometry import as_array, compose  # noqa: E402
from slam_bench.core.types import LaserScan, OdomSample, Pose2D, Sequence, Trajectory  # noqa: E402
from slam_bench.slam.mapper import LogOddsMapper  # noqa: E402


class OdomBaseline:
    """Dead reckoning + LogOddsMapper: the floor every SLAM must beat."""

    def __init__(self, laser_pose: Pose2D, resolution: float = 0.05) -> None:
        self.laser_pose = as_array(laser_pose)
        self.mapper = LogOddsMapper(resolution=resolution)

    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        pose = odom if odom is not None else Pose2D(0.0, 0.0, 0.0)
        lp = compose(as_array(pose), self.laser_pose)
        self.mapper.integrate(Pose2D(*map(float, lp)), scan)
        return pose

    def occupancy_grid(self):
        return self.mapper.to_occupancy_grid()


def make_core(name: str, laser_pose: Pose2D, overrides: dict):
    lp = [laser_pose.x, laser_pose.y, laser_pose.yaw]
    if name == "tiny":
        from slam_bench.slam.tiny_slam import TinySlam
        return TinySlam(laser_pose=lp, **overrides)
    if name == "hector":
        from slam_bench.slam.hector_slam import HectorSlam
        return HectorSlam(laser_pose=lp, **overrides)
    if name == "odom":
        return OdomBaseline(laser_pose)
    raise SystemExit(f"unknown algorithm {name!r}")


class OdomAt:
    """Odometry at a scan stamp, the way the node gets it: interpolated between the samples
    around the stamp when stamps are monotonic, else the latest sample in log order."""

    def __init__(self) -> None:
        self.stamps: list[float] = []
        self.poses: list[np.ndarray] = []

    def add(self, o: OdomSample) -> None:
        self.stamps.append(o.stamp)
        self.poses.append(np.array([o.x, o.y, o.yaw]))

    def at(self, t: float) -> Pose2D | None:
        if not self.stamps:
            return None
        monotonic = len(self.stamps) < 2 or self.stamps[-1] >= self.stamps[-2]
        if not monotonic or t >= self.stamps[-1]:
            p = self.poses[-1]
            return Pose2D(float(p[0]), float(p[1]), float(p[2]))
        i = bisect.bisect_left(self.stamps, t)
        if i == 0:
            p = self.poses[0]
            return Pose2D(float(p[0]), float(p[1]), float(p[2]))
        t0, t1 = self.stamps[i - 1], self.stamps[i]
        a, b = self.poses[i - 1], self.poses[i]
        f = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
        dyaw = math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))
        return Pose2D(float(a[0] + f * (b[0] - a[0])), float(a[1] + f * (b[1] - a[1])),
                      float(a[2] + f * dyaw))


def run(seq: Sequence, name: str, limit: int | None, overrides: dict) -> dict:
    """Feed one core; odometry samples up to the scan's stamp (and the same-stamp sample
    after it) are known when the scan is processed."""
    core = make_core(name, seq.laser_pose, overrides)
    odom = OdomAt()
    stamps, poses, times, cpu = [], [], [], []  # wall and CPU time per scan
    events = list(seq.events())
    scan_idx = [i for i, e in enumerate(events) if isinstance(e, LaserScan)]
    if limit:
        scan_idx = scan_idx[:limit]
    j = 0
    for i in scan_idx:
        while j < i:  # everything logged before the scan
            if isinstance(events[j], OdomSample):
                odom.add(events[j])
            j += 1
        j = i + 1  # the node waits for odometry at or after the scan stamp
        while (j < len(events) and isinstance(events[j], OdomSample)
               and (not odom.stamps or odom.stamps[-1] < events[i].stamp)):
            odom.add(events[j])
            j += 1
        scan = events[i]
        o = odom.at(scan.stamp)
        c0 = time.thread_time()
        t0 = time.perf_counter()
        p = core.process(scan, o)
        times.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        stamps.append(scan.stamp)
        poses.append((p.x, p.y, p.yaw))
    poses_a = np.array(poses)
    traj = Trajectory(np.array(stamps), poses_a[:, :2], poses_a[:, 2])
    t = np.array(times[1:]) * 1e3  # the first scan only initialises the map
    c = np.array(cpu[1:]) * 1e3  # CPU time: what the wall time would be on an idle core
    duration = float(np.max(stamps) - np.min(stamps))
    return {
        "algorithm": name,
        "scans": len(stamps),
        "beams": int(len(events[scan_idx[0]].ranges)),
        "median_ms": float(np.median(t)),
        "p95_ms": float(np.percentile(t, 95)),
        "mean_ms": float(np.mean(t)),
        "real_time_factor": duration / float(np.sum(times)),
        "cpu_median_ms": float(np.median(c)),
        "cpu_p95_ms": float(np.percentile(c, 95)),
        "cpu_real_time_factor": duration / float(np.sum(cpu)),
        "trajectory": traj,
        "core": core,
    }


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


def open_sequence(arg: str, synth_dir: str) -> Sequence:
    """`synthetic` = the default synthetic sequence (generated once into synth_dir, cached
    by the generator), else any path the readers accept."""
    from slam_bench.datasets.open import open_sequence as opener
    if arg == "synthetic":
        from slam_bench.datasets.synthetic import generate
        out = generate(synth_dir)
        return opener(out.bag, reference=out.ground_truth_tum)
    return opener(arg)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sequence", default="synthetic")
    ap.add_argument("--algorithms", default="odom,tiny,hector")
    ap.add_argument("--relations", default=None)
    ap.add_argument("--synth-dir", default=str(Path(tempfile.gettempdir()) / "slam_bench_synth_default"))
    ap.add_argument("--limit", type=int, default=None, help="first N scans only")
    ap.add_argument("--set", action="append", default=[],
                    help="core parameter override ALGO.KEY=VALUE (JSON value)")
    ap.add_argument("--json", default=None, help="write the table as JSON here")
    args = ap.parse_args()
    seq = open_sequence(args.sequence, args.synth_dir)
    relations = None
    if args.relations:
        from slam_bench.datasets.relations import read_relations
        relations = read_relations(args.relations)
    rows = []
    for name in args.algorithms.split(","):
        overrides = {}
        for s in args.set:
            key, value = s.split("=", 1)
            algo, k = key.split(".", 1)
            if algo == name:
                overrides[k] = json.loads(value)
        res = run(seq, name, args.limit, overrides)
        row = {k: v for k, v in res.items() if k not in ("trajectory", "core")}
        row.update(accuracy(res, seq, relations))
        rows.append(row)
        print(json.dumps(row), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
