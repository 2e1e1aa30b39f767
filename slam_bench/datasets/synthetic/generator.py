"""`generate(out_dir, options)`: the embedded default sequence, deterministic by seed.

Each part draws from its own child of the seed (floor plan, clutter, tour, laser, odometry),
so e.g. changing `length` keeps the same building. Outputs are written atomically and
`synthetic.json` last; a folder whose synthetic.json records the same options, generator
version and file digests is reused as is (same options -> same bytes, so caching is safe).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slam_bench.core.geometry import compose
from slam_bench.datasets.hashing import sha256_file
from slam_bench.datasets.synthetic import map_image
from slam_bench.datasets.synthetic.bag_writer import ScanGeometry, write_bag
from slam_bench.datasets.synthetic.clutter import add_clutter
from slam_bench.datasets.synthetic.floorplan import FloorPlan, build_floorplan
from slam_bench.datasets.synthetic.large_floor import build_large_floor
from slam_bench.datasets.synthetic.large_tour import plan_large_tour
from slam_bench.datasets.synthetic.laser import add_sensor_effects, true_ranges
from slam_bench.datasets.synthetic.odometry import simulate as simulate_odometry
from slam_bench.datasets.synthetic.options import SyntheticOptions
from slam_bench.datasets.synthetic.tour import plan_tour
from slam_bench.datasets.synthetic.trajectory import GroundTruthPath, build_path
from slam_bench.datasets.tum import pose_line
from slam_bench.errors import InputError
from slam_bench.results.atomic import write_bytes, write_json, write_text

GENERATOR_VERSION = 1
BAG_NAME = "synthetic.bag"
TUM_NAME = "ground_truth.tum"
PGM_NAME = "floorplan.pgm"
YAML_NAME = "floorplan.yaml"
INFO_NAME = "synthetic.json"
LASER_TF_PERIOD_NS = 100_000_000  # base_link -> base_laser_link at 10 Hz
CHUNK = 512  # scans ray-cast at a time (bounded memory for long sequences)
MIN_CLEARANCE = 0.4
CLEARANCE_REACH = 3.0  # m: segments nearer than this are looked at first (_min_clearance)


@dataclass(frozen=True)
class SyntheticOutput:
    bag: Path
    ground_truth_tum: Path
    floorplan_yaml: Path
    floorplan_pgm: Path
    info_json: Path
    cached: bool = False


@dataclass
class World:
    """Everything derived from the options before any file is written."""

    plan: FloorPlan
    path: GroundTruthPath
    rooms_visited: list[int]


def build_world(options: SyntheticOptions) -> World:
    """Floor plan with clutter, and the timed ground-truth path (no sensors yet)."""
    seeds = _streams(options.seed)
    large = options.floor == "large"
    plan = (build_large_floor if large else build_floorplan)(seeds["plan"])
    add_clutter(plan, seeds["clutter"])
    tour = (plan_large_tour if large else plan_tour)(plan, options.length, seeds["tour"])
    room_speed = min(options.speed, max(0.5, 0.65 * options.speed))
    path = build_path(
        tour.points,
        tour.in_room,
        options.length,
        options.speed,
        room_speed,
        options.max_turn_rate,
        options.still_time,
        options.weave_amplitude,
        options.weave_wavelength,
        options.acceleration,
    )
    return World(plan, path, tour.rooms_visited)


def generate(
    out_dir: Path | str, options: SyntheticOptions | None = None, force: bool = False
) -> SyntheticOutput:
    """Write bag, ground truth and floor plan into out_dir (reused when already up to date)."""
    options = options or SyntheticOptions()
    out = Path(out_dir)
    paths = SyntheticOutput(
        out / BAG_NAME, out / TUM_NAME, out / YAML_NAME, out / PGM_NAME, out / INFO_NAME
    )
    if not force and _up_to_date(paths, options):
        return SyntheticOutput(
            paths.bag,
            paths.ground_truth_tum,
            paths.floorplan_yaml,
            paths.floorplan_pgm,
            paths.info_json,
            cached=True,
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out}: cannot create output folder ({exc.strerror or exc})") from None
    if paths.info_json.exists():
        paths.info_json.unlink()  # the folder is stale until the new marker is written

    world = build_world(options)
    stats = _write_all(paths, options, world)
    files = {
        p.name: sha256_file(p)
        for p in (paths.bag, paths.ground_truth_tum, paths.floorplan_pgm, paths.floorplan_yaml)
    }
    write_json(
        paths.info_json,
        {
            "generator_version": GENERATOR_VERSION,
            "options": options.to_dict(),
            "files": files,
            "stats": stats,
        },
    )
    return paths


def _streams(seed: int) -> dict[str, np.random.Generator]:
    names = ["plan", "clutter", "tour", "laser", "odometry"]
    children = np.random.SeedSequence(seed).spawn(len(names))
    return {n: np.random.Generator(np.random.PCG64(c)) for n, c in zip(names, children)}


def _up_to_date(paths: SyntheticOutput, options: SyntheticOptions) -> bool:
    try:
        info = json.loads(paths.info_json.read_text())
        if info.get("generator_version") != GENERATOR_VERSION:
            return False
        if info.get("options") != json.loads(json.dumps(options.to_dict())):
            return False
        return all(
            sha256_file(paths.info_json.parent / name) == digest
            for name, digest in info["files"].items()
        )
    except (OSError, ValueError, KeyError, TypeError, InputError):
        return False


def _write_all(paths: SyntheticOutput, o: SyntheticOptions, world: World) -> dict:
    seeds = _streams(o.seed)
    plan, path = world.plan, world.path
    start_ns = int(round(o.start_stamp * 1e9))
    scan_period = int(round(1e9 / o.rate))
    odom_period = int(round(1e9 / o.odom_rate))
    offset = odom_period // 4  # each scan comes after the odometry sample before it
    duration_ns = int(path.duration * 1e9)
    scan_rel = np.arange(offset, duration_ns + 1, scan_period, dtype=np.int64)
    odom_rel = np.arange(0, int(scan_rel[-1]) + 2 * odom_period, odom_period, dtype=np.int64)
    tf_rel = np.arange(0, int(odom_rel[-1]) + 1, LASER_TF_PERIOD_NS, dtype=np.int64)

    truth_scan = path.poses(scan_rel / 1e9)
    _check_clearance(truth_scan, plan)
    truth_odom = path.poses(odom_rel / 1e9)
    odom, vel = simulate_odometry(
        truth_odom,
        odom_period / 1e9,
        o.odom_scale_error,
        math.radians(o.odom_yaw_bias_deg_per_min) / 60.0,
        o.odom_trans_noise,
        o.odom_rot_noise,
        seeds["odometry"],
    )

    fov = math.radians(o.fov_deg)
    inc = fov / (o.beams - 1)
    geometry = ScanGeometry(-fov / 2, fov / 2, inc, 1.0 / o.rate, o.range_min, o.range_max)
    laser_poses = compose(truth_scan, np.array([o.laser_x, 0.0, 0.0]))
    segments = plan.segments()
    laser_rng = seeds["laser"]

    def scans():
        for lo in range(0, len(scan_rel), CHUNK):
            chunk = laser_poses[lo : lo + CHUNK]
            exact = true_ranges(
                chunk,
                _within(segments, chunk[:, :2], o.range_max),
                geometry.angle_min,
                inc,
                o.beams,
                o.range_min,
                o.range_max,
            )
            noisy = add_sensor_effects(
                exact, o.range_noise, o.dropout, o.spurious_max, o.range_min, o.range_max, laser_rng
            )
            for k in range(len(noisy)):
                yield start_ns + int(scan_rel[lo + k]), noisy[k]

    tmp = paths.bag.with_name(f".{paths.bag.name}.{os.getpid()}.tmp")
    if tmp.exists():
        tmp.unlink()
    try:
        write_bag(
            tmp, geometry, scans(), start_ns + odom_rel, odom, vel, o.laser_x, start_ns + tf_rel
        )
        os.replace(tmp, paths.bag)
    finally:
        if tmp.exists():
            tmp.unlink()

    write_text(paths.ground_truth_tum, _tum(start_ns + scan_rel, truth_scan))
    img, origin = map_image.render(plan)
    write_bytes(paths.floorplan_pgm, map_image.pgm_bytes(img))
    write_text(paths.floorplan_yaml, map_image.yaml_text(PGM_NAME, origin))

    odom_at_scan = np.stack([np.interp(scan_rel, odom_rel, odom[:, i]) for i in range(2)], -1)
    err = np.hypot(*(odom_at_scan - truth_scan[:, :2]).T)
    return {
        "scans": int(len(scan_rel)),
        "odometry_samples": int(len(odom_rel)),
        "duration_s": round(float(scan_rel[-1] - scan_rel[0]) / 1e9, 6),
        "path_length_m": round(path.length, 6),
        "floor_size_m": [round(plan.width, 6), round(plan.height, 6)],
        "rooms_visited": world.rooms_visited,
        "min_clearance_m": round(_min_clearance(truth_scan[:, :2], plan.segments()), 6),
        "odometry_error_final_m": round(float(err[-1]), 6),
        "odometry_error_rms_m": round(float(np.sqrt(np.mean(err**2))), 6),
    }


def _tum(stamps_ns: np.ndarray, poses: np.ndarray) -> str:
    lines = ["# ground truth: base_link in the floor plan (map) frame; t x y z qx qy qz qw\n"]
    for ns, (x, y, yaw) in zip(stamps_ns, poses):
        lines.append(pose_line(int(ns), x, y, yaw))
    return "".join(lines)


def _within(segs: np.ndarray, xy: np.ndarray, reach: float) -> np.ndarray:
    """The segments whose bounding box comes within `reach` (per axis) of the points' bounding
    box, in their original order: every segment a point can see within range `reach` is among
    them, so ray casting against these gives the very ranges all segments give (the large
    floor has ~10,000 segments, one chunk of scans sees a few hundred)."""
    lo, hi = xy.min(axis=0) - reach, xy.max(axis=0) + reach
    keep = (
        (np.minimum(segs[:, 0], segs[:, 2]) <= hi[0])
        & (np.maximum(segs[:, 0], segs[:, 2]) >= lo[0])
        & (np.minimum(segs[:, 1], segs[:, 3]) <= hi[1])
        & (np.maximum(segs[:, 1], segs[:, 3]) >= lo[1])
    )
    return segs[keep]


def _min_clearance(xy: np.ndarray, segs: np.ndarray) -> float:
    """Smallest distance from any of the points to any segment. Per block of points, the
    segments near them first (CLEARANCE_REACH): when one is that close, no farther segment can
    be closer, so only a block with none near is tested against all."""
    best = np.inf
    for lo in range(0, len(xy), 1024):
        block = xy[lo : lo + 1024]
        d = _clearance(block, _within(segs, block, CLEARANCE_REACH))
        best = min(best, d if d <= CLEARANCE_REACH else _clearance(block, segs))
    return best


def _clearance(xy: np.ndarray, segs: np.ndarray) -> float:
    if len(segs) == 0:
        return float("inf")
    a, b = segs[None, :, :2], segs[None, :, 2:]
    best = np.inf
    for lo in range(0, len(xy), 1024):
        p = xy[lo : lo + 1024, None, :]
        ab = b - a
        t = np.clip(
            np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-18), 0.0, 1.0
        )
        d = np.hypot(*(p - (a + t[..., None] * ab)).transpose(2, 0, 1))
        best = min(best, float(d.min()))
    return best


def _check_clearance(truth: np.ndarray, plan: FloorPlan) -> None:
    c = _min_clearance(truth[:, :2], plan.segments())
    if c <= MIN_CLEARANCE:  # a generator bug, not a user error
        raise RuntimeError(f"synthetic path comes within {c:.3f} m of a wall")
