"""`slam-bench synth OUT_DIR`: generate the synthetic Stata-like sequence (bag + ground truth +
floor plan). Flags map one-to-one onto SyntheticOptions keys, so the CLI and the orchestrator
config (`synthetic: {...}`) describe a dataset the same way."""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import fields

from slam_bench.datasets.synthetic.options import FLOORS, SyntheticOptions

_HELP = {
    "seed": "random seed: the building, the tour and all noise",
    "floor": "the building: office (40 x 25 m) or large (about 205 x 155 m, for tours of km)",
    "length": "path length in metres",
    "rate": "laser scans per second",
    "beams": "beams per scan",
    "fov_deg": "laser field of view in degrees",
    "range_noise": "Gaussian range noise sigma in metres (0: exact ranges)",
    "dropout": "fraction of beams with no return (inf)",
    "spurious_max": "fraction of beams reading exactly range_max",
    "laser_x": "laser forward offset in base_link, metres",
    "odom_rate": "odometry (tf and /base_odometry/odom) rate, Hz",
    "odom_scale_error": "relative distance error of the odometry",
    "odom_yaw_bias_deg_per_min": "odometry heading drift while moving, deg/min",
    "odom_trans_noise": "odometry translation noise, m per sqrt(m) travelled",
    "odom_rot_noise": "odometry heading noise, rad per sqrt(rad) turned",
    "speed": "cruise speed in corridors, m/s",
    "max_turn_rate": "turn rate limit, rad/s (speed drops on curves to keep within it)",
    "weave_amplitude": "sideways sine of the path, metres (0: straight corridors)",
    "weave_wavelength": "wavelength of the weave along the path, metres",
    "acceleration": "acceleration and deceleration, m/s^2",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("out_dir", metavar="OUT_DIR", help="folder for the generated files")
    defaults = SyntheticOptions()
    for f in fields(SyntheticOptions):
        default = getattr(defaults, f.name)
        if isinstance(default, str):
            parser.add_argument(
                "--" + f.name,
                dest=f.name,
                default=None,
                choices=FLOORS,
                help=f"{_HELP[f.name]} (default {default})",
            )
            continue
        is_int = isinstance(default, int)
        parser.add_argument(
            "--" + f.name.replace("_", "-"),
            dest=f.name,
            default=None,
            type=int if is_int else float,
            metavar="N" if is_int else "X",
            help=f"{_HELP.get(f.name, f.name.replace('_', ' '))} (default {default})",
        )
    parser.add_argument(
        "--force",
        action="store_true",
        help="regenerate even if OUT_DIR already holds these exact options",
    )


def run(args: argparse.Namespace) -> int:
    given = {
        f.name: getattr(args, f.name)
        for f in fields(SyntheticOptions)
        if getattr(args, f.name) is not None
    }
    options = SyntheticOptions.from_dict(given)
    from slam_bench.datasets.synthetic import generate  # numba/rosbags only when generating

    start = time.perf_counter()
    out = generate(args.out_dir, options, force=args.force)
    elapsed = time.perf_counter() - start
    stats = json.loads(out.info_json.read_text()).get("stats", {})
    state = "up to date (reused)" if out.cached else f"generated in {elapsed:.1f} s"
    print(f"synthetic sequence {state}: {out.bag.parent}")
    for label, path in (
        ("bag", out.bag),
        ("ground truth", out.ground_truth_tum),
        ("floor plan", out.floorplan_yaml),
    ):
        print(f"  {label:13s} {path}")
    if stats:
        print(
            f"  {stats['scans']} scans, {stats['duration_s']:.1f} s, "
            f"{stats['path_length_m']:.1f} m, odometry error rms "
            f"{stats['odometry_error_rms_m']:.2f} m, final "
            f"{stats['odometry_error_final_m']:.2f} m"
        )
    return 0
