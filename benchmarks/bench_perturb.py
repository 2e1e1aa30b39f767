"""Each perturbation's CPU per scan, as a share of the player's own CPU per scan (issue 29).

    python benchmarks/bench_perturb.py [--length 30] [--sequence BAG] [--rounds 3]

The player's figure is bench_player_loop.py's (a real Playback in lockstep, DDS left out, events
read ahead), in a child process; each perturbation's is the CPU time of
datasets.perturb.stream.perturb_events over the same sequence's decoded events (held in memory,
so the reading is not counted twice) divided by its scans. Target: every ratio <= 5 %.
CPU time, not wall time: the machine may be shared. ROS_DOMAIN_ID: SLAM_BENCH_DOMAIN_BASE
(default 21); nothing is sent.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from benchmarks.bench_common import rotated_rounds

# One representative level per perturbation (docs/perturbations.md), and all of them at once.
CASES: dict[str, dict[str, dict[str, float]]] = {
    "range_noise": {"range_noise": {"sigma": 0.02, "relative": 0.01}},
    "beam_dropout": {"beam_dropout": {"fraction": 0.1}},
    "sector_dropout": {"sector_dropout": {"sectors": 2, "width_deg": 20}},
    "fov_crop": {"fov_crop": {"fov_deg": 180}},
    "max_range": {"max_range": {"range_m": 5}},
    "spurious_returns": {"spurious_returns": {"fraction": 0.05}},
    "mount_error": {"mount_error": {"dx": 0.05, "dyaw_deg": 1}},
    "odometry": {"odometry": {"sigma_per_metre": 0.02, "sigma_per_radian": 0.01, "scale": 0.02}},
    "scan_drop": {"scan_drop": {"fraction": 0.1}},
    "scan_jitter": {"scan_jitter": {"sigma_s": 0.005}},
    "scan_latency": {"scan_latency": {"seconds": 0.02}},
}
CASES["all together"] = {k: v for case in CASES.values() for k, v in case.items()}


def _player_ms(sequence: str, env: dict[str, str]) -> float:
    """The player's CPU ms per scan (bench_player_loop.py's read-ahead replay, a child)."""
    out = subprocess.run(
        [sys.executable, str(Path(__file__).with_name("bench_player_loop.py"))]
        + ["--sequence", sequence, "--one", "read ahead"],
        env=env,
        check=True,
        text=True,
        capture_output=True,
    ).stdout
    return float(out.split()[-1])


def _perturb_ms(events: list[Any], n_scans: int, raw: dict[str, dict[str, float]]) -> float:
    """CPU ms per scan of perturbing the events (iterating the clean list subtracted)."""
    from slam_bench.datasets.perturb import spec, stream

    sp = spec.parse(raw)
    c0 = time.process_time()
    for _ in events:
        pass
    c1 = time.process_time()
    for _ in stream.perturb_events(events, sp, 1, 1):
        pass
    c2 = time.process_time()
    return 1e3 * max(0.0, (c2 - c1) - (c1 - c0)) / n_scans


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--length", type=float, default=30.0, help="synthetic path, m")
    p.add_argument("--sequence", default=None, help="a bag instead of the synthetic one")
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=os.environ.get("SLAM_BENCH_DOMAIN_BASE", "21"),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    from slam_bench.core.types import LaserScan
    from slam_bench.datasets.open import open_sequence

    with tempfile.TemporaryDirectory(prefix="bench_perturb.") as tmp:
        sequence = args.sequence
        if sequence is None:
            from slam_bench.datasets.synthetic import SyntheticOptions, generate

            gen = generate(
                Path(tmp) / "sequence",
                SyntheticOptions.from_dict({"length": args.length, "seed": 1}),
            )
            sequence = str(gen.bag)
        events = list(open_sequence(sequence, hash_sources=False).events())
        n_scans = sum(isinstance(e, LaserScan) for e in events)
        player = [_player_ms(sequence, env) for _ in range(args.rounds)]
        figures: dict[str, list[float]] = {name: [] for name in CASES}
        for _k, name in rotated_rounds(list(CASES), args.rounds):
            figures[name].append(_perturb_ms(events, n_scans, CASES[name]))
    base = statistics.median(player)
    beams = len(next(e for e in events if isinstance(e, LaserScan)).ranges)
    print(
        f"{n_scans} scans of {beams} beams; player {base:.4f} ms CPU/scan "
        f"(rounds: {', '.join(f'{v:.4f}' for v in player)})"
    )
    print(f"{'perturbation':18s} {'ms CPU/scan':>12s} {'of player':>10s}")
    worst = 0.0
    for name in CASES:
        ms = statistics.median(figures[name])
        share = ms / base
        worst = max(worst, share) if name != "all together" else worst
        print(f"{name:18s} {ms:12.4f} {100 * share:9.2f} %")
    print(f"worst single perturbation: {100 * worst:.2f} % (target <= 5 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
