"""The synthetic Stata-like sequence: deterministic, collision-free, revisiting, sensor as
configured, ranges consistent with the floor plan, odometry that drifts but not wildly."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from slam_bench.cli.main import main as cli_main
from slam_bench.datasets.synthetic import SyntheticOptions, build_world, generate
from slam_bench.errors import ConfigError

SHORT = {"seed": 1, "length": 15.0}


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _read_tum(path: Path) -> np.ndarray:
    rows = [line.split() for line in path.read_text().splitlines() if not line.startswith("#")]
    return np.array(rows, dtype=np.float64)


def _read_bag(path: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    with AnyReader([path]) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, reader.deserialize(raw, conn.msgtype)))
        out["_types"] = [(c.topic, c.msgtype) for c in reader.connections]
    return out


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory):
    return generate(tmp_path_factory.mktemp("short"), SyntheticOptions.from_dict(SHORT))


@pytest.fixture(scope="module")
def short_bag(short) -> dict[str, list]:
    return _read_bag(short.bag)


def test_same_seed_same_bytes_other_seed_other_bytes(short, tmp_path: Path) -> None:
    again = generate(tmp_path / "again", SyntheticOptions.from_dict(SHORT))
    for a, b in (
        (short.bag, again.bag),
        (short.ground_truth_tum, again.ground_truth_tum),
        (short.floorplan_pgm, again.floorplan_pgm),
        (short.floorplan_yaml, again.floorplan_yaml),
        (short.info_json, again.info_json),
    ):
        assert _sha(a) == _sha(b), a.name
    other = generate(tmp_path / "other", SyntheticOptions.from_dict({**SHORT, "seed": 2}))
    assert _sha(other.bag) != _sha(short.bag)
    assert _sha(other.floorplan_pgm) != _sha(short.floorplan_pgm)


def test_output_is_cached_by_options(short) -> None:
    assert generate(short.bag.parent, SyntheticOptions.from_dict(SHORT)).cached
    # Same options spelt differently (int vs float) are the same dataset.
    assert generate(short.bag.parent, SyntheticOptions(seed=1, length=15)).cached


def test_length_changes_tour_not_building() -> None:
    a = build_world(SyntheticOptions(seed=3, length=15))
    b = build_world(SyntheticOptions(seed=3, length=40))
    np.testing.assert_array_equal(a.plan.segments(), b.plan.segments())
    assert abs(a.path.length - 15) < 0.05 and abs(b.path.length - 40) < 0.05


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6, 7, 8])
def test_path_keeps_clear_of_walls_and_clutter(seed: int) -> None:
    world = build_world(SyntheticOptions(seed=seed, length=100))
    segs = world.plan.segments()
    xy = np.stack([world.path.x, world.path.y], axis=-1)[::5]
    a, b = segs[None, :, :2], segs[None, :, 2:]
    p = xy[:, None, :]
    t = np.clip(np.sum((p - a) * (b - a), 2) / np.sum((b - a) ** 2, 2), 0, 1)
    dist = np.linalg.norm(p - (a + t[..., None] * (b - a)), axis=2)
    assert dist.min() > 0.4
    inside = (
        (xy[:, 0] > 0)
        & (xy[:, 0] < world.plan.width)
        & (xy[:, 1] > 0)
        & (xy[:, 1] < world.plan.height)
    )
    assert inside.all()
    assert len(world.plan.obstacles) >= 10


def test_ground_truth_in_free_space_of_floor_plan(short) -> None:
    yaml = dict(line.split(": ", 1) for line in short.floorplan_yaml.read_text().splitlines())
    assert yaml["mode"] == "trinary" and yaml["negate"] == "0" and float(yaml["resolution"]) == 0.05
    assert yaml["occupied_thresh"] == "0.65" and yaml["free_thresh"] == "0.196"
    ox, oy, _ = (float(v) for v in yaml["origin"].strip("[]").split(","))
    img = cv2.imread(str(short.floorplan_pgm), cv2.IMREAD_UNCHANGED)
    assert img is not None
    assert set(np.unique(img)) == {0, 205, 254}
    gt = _read_tum(short.ground_truth_tum)
    rows = img.shape[0]
    occupied = np.argwhere(img == 0)  # (row, col)
    occ_xy = np.stack(
        [ox + (occupied[:, 1] + 0.5) * 0.05, oy + (rows - occupied[:, 0] - 0.5) * 0.05], -1
    )
    for x, y in gt[::20, 1:3]:
        col, row = int((x - ox) / 0.05), rows - 1 - int((y - oy) / 0.05)
        assert img[row, col] == 254
        assert np.min(np.hypot(occ_xy[:, 0] - x, occ_xy[:, 1] - y)) > 0.4 - 0.05


def test_path_revisits_places(short) -> None:
    gt = _read_tum(short.ground_truth_tum)
    t, xy = gt[:, 0] - gt[0, 0], gt[:, 1:3]
    i, j = np.triu_indices(len(t), k=1)
    far_in_time = (t[j] - t[i]) > 20.0
    close = np.hypot(*(xy[i] - xy[j]).T) < 1.0
    assert np.any(far_in_time & close)


def test_speed_and_turn_rate_stay_in_profile(short) -> None:
    gt = _read_tum(short.ground_truth_tum)
    dt = np.diff(gt[:, 0])
    speed = np.hypot(*np.diff(gt[:, 1:3], axis=0).T) / dt
    yaw = 2 * np.arctan2(gt[:, 6], gt[:, 7])
    turn = np.abs((np.diff(yaw) + np.pi) % (2 * np.pi) - np.pi) / dt
    assert speed.max() <= 0.8 + 1e-3 and np.percentile(speed, 50) >= 0.45
    assert turn.max() <= 0.8 + 1e-2


def test_bag_layout_and_sensor_as_configured(short_bag) -> None:
    types = dict(short_bag["_types"])
    assert types == {
        "/base_scan": "sensor_msgs/msg/LaserScan",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/base_odometry/odom": "nav_msgs/msg/Odometry",
    }
    scans = [m for _, m in short_bag["/base_scan"]]
    assert all(m.header.frame_id == "base_laser_link" and len(m.ranges) == 1040 for m in scans)
    s = scans[0]
    assert math.isclose(s.angle_min, -math.radians(135), abs_tol=1e-6)
    assert math.isclose(s.angle_max, math.radians(135), abs_tol=1e-6)
    assert math.isclose(s.angle_increment, math.radians(270) / 1039, rel_tol=1e-6)
    assert math.isclose(s.range_min, 0.023, rel_tol=1e-6) and s.range_max == 30.0
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in scans])
    assert stamps[0] >= 1304000000.0
    np.testing.assert_allclose(np.diff(stamps), 1 / 40, atol=1e-6)
    record = np.array([t for t, _ in short_bag["/base_scan"]])
    assert np.all(np.diff(record) > 0)
    frames = {
        (tr.header.frame_id, tr.child_frame_id) for _, m in short_bag["/tf"] for tr in m.transforms
    }
    assert frames == {("odom_combined", "base_link"), ("base_link", "base_laser_link")}
    odom = short_bag["/base_odometry/odom"]
    first = odom[0][1]
    assert first.header.frame_id == "odom_combined" and first.child_frame_id == "base_link"
    assert odom[0][0] < short_bag["/base_scan"][0][0]  # odometry precedes the first scan


def test_other_sensor_settings(tmp_path: Path) -> None:
    opts = SyntheticOptions.from_dict(
        {
            "seed": 5,
            "length": 3,
            "beams": 181,
            "fov_deg": 180,
            "rate": 10,
            "laser_x": 0.1,
            "still_time": 0.5,
        }
    )
    bag = _read_bag(generate(tmp_path, opts).bag)
    scans = [m for _, m in bag["/base_scan"]]
    assert {len(m.ranges) for m in scans} == {181}
    assert math.isclose(scans[0].angle_increment, math.pi / 180, rel_tol=1e-6)
    stamps = np.array([t for t, _ in bag["/base_scan"]])
    np.testing.assert_allclose(np.diff(stamps), 1e8, atol=1)
    laser_tf = [
        tr for _, m in bag["/tf"] for tr in m.transforms if tr.child_frame_id == "base_laser_link"
    ]
    assert laser_tf and all(abs(tr.transform.translation.x - 0.1) < 1e-12 for tr in laser_tf)


def _march(
    img: np.ndarray, origin: tuple[float, float], x: float, y: float, a: float, rmax: float
) -> float:
    """Range to the first occupied pixel of the floor plan image (independent of the kernel)."""
    rows = img.shape[0]
    r = np.arange(0.0, rmax, 0.01)
    cols = ((x + r * np.cos(a) - origin[0]) / 0.05).astype(int)
    rws = rows - 1 - ((y + r * np.sin(a) - origin[1]) / 0.05).astype(int)
    ok = (cols >= 0) & (cols < img.shape[1]) & (rws >= 0) & (rws < rows)
    pixels = img[np.clip(rws, 0, rows - 1), np.clip(cols, 0, img.shape[1] - 1)]
    hit = np.flatnonzero(ok & (pixels == 0))
    return float(r[hit[0]]) if len(hit) else math.inf


def test_noise_free_ranges_match_floor_plan(tmp_path: Path) -> None:
    opts = SyntheticOptions.from_dict(
        {"seed": 2, "length": 4, "range_noise": 0, "dropout": 0, "spurious_max": 0, "beams": 271}
    )
    out = generate(tmp_path, opts)
    bag = _read_bag(out.bag)
    gt = _read_tum(out.ground_truth_tum)
    img = cv2.imread(str(out.floorplan_pgm), cv2.IMREAD_UNCHANGED)
    assert img is not None
    origin = (-1.0, -1.0)
    diffs = []
    for k in range(0, len(gt), 25):
        _, scan = bag["/base_scan"][k]
        x, y = gt[k, 1], gt[k, 2]
        yaw = 2 * math.atan2(gt[k, 6], gt[k, 7])
        lx, ly = x + 0.275 * math.cos(yaw), y + 0.275 * math.sin(yaw)
        for i in range(0, 271, 9):
            a = yaw + scan.angle_min + i * scan.angle_increment
            expect = _march(img, origin, lx, ly, a, 30.0)
            got = float(scan.ranges[i])
            if math.isfinite(expect) and math.isfinite(got):
                diffs.append(got - expect)
            else:
                assert math.isinf(expect) == math.isinf(got) or abs(min(expect, got) - 30) < 0.5
    diffs = np.abs(np.array(diffs))
    assert len(diffs) > 200
    assert np.median(diffs) < 0.05 and np.percentile(diffs, 95) < 0.12


def test_sensor_noise_statistics(short, short_bag) -> None:
    from slam_bench.datasets.synthetic.laser import true_ranges

    world = build_world(SyntheticOptions.from_dict(SHORT))
    gt = _read_tum(short.ground_truth_tum)
    yaw = 2 * np.arctan2(gt[:, 6], gt[:, 7])
    laser = np.stack([gt[:, 1] + 0.275 * np.cos(yaw), gt[:, 2] + 0.275 * np.sin(yaw), yaw], -1)
    scans = short_bag["/base_scan"]
    s0 = scans[0][1]
    exact = true_ranges(
        laser, world.plan.segments(), s0.angle_min, s0.angle_increment, 1040, 0.023, 30.0
    )
    got = np.stack([m.ranges for _, m in scans]).astype(np.float64)
    both = np.isfinite(exact) & np.isfinite(got) & (got < 30.0)
    err = got[both] - exact[both]
    assert 0.010 < err.std() < 0.020 and abs(err.mean()) < 0.002  # TUM poses are rounded to 1 µm
    dropped = np.isfinite(exact) & np.isinf(got)
    assert 0.007 < dropped.sum() / np.isfinite(exact).sum() < 0.013
    assert 0 < np.sum(got == 30.0) < 0.003 * got.size


def test_odometry_drifts_but_stays_bounded(short, short_bag) -> None:
    gt = _read_tum(short.ground_truth_tum)
    odom = np.array(
        [
            (
                m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                m.pose.pose.position.x,
                m.pose.pose.position.y,
            )
            for _, m in short_bag["/base_odometry/odom"]
        ]
    )
    assert np.hypot(odom[0, 1] - gt[0, 1], odom[0, 2] - gt[0, 2]) < 1e-3  # starts at the truth
    ox = np.interp(gt[:, 0], odom[:, 0], odom[:, 1])
    oy = np.interp(gt[:, 0], odom[:, 0], odom[:, 2])
    err = np.hypot(ox - gt[:, 1], oy - gt[:, 2])
    assert 0.03 < err[-1] < 1.0
    assert err.max() < 1.0


def test_default_options_drift_visibly() -> None:
    """Over the default 100 m the dead-reckoning error reaches decimetres, not tens of metres."""
    from slam_bench.datasets.synthetic.odometry import simulate

    opts = SyntheticOptions()
    world = build_world(opts)
    t = np.arange(0.0, world.path.duration, 1 / opts.odom_rate)
    truth = world.path.poses(t)
    odom, _ = simulate(
        truth,
        1 / opts.odom_rate,
        opts.odom_scale_error,
        math.radians(opts.odom_yaw_bias_deg_per_min) / 60,
        opts.odom_trans_noise,
        opts.odom_rot_noise,
        np.random.default_rng(0),
    )
    err = np.hypot(*(odom[:, :2] - truth[:, :2]).T)
    assert 0.2 < np.sqrt(np.mean(err**2)) < 3.0


def test_unknown_or_bad_option_is_config_error() -> None:
    with pytest.raises(ConfigError, match="lenght"):
        SyntheticOptions.from_dict({"lenght": 10})
    with pytest.raises(ConfigError, match="seed"):
        SyntheticOptions.from_dict({"seed": "one"})
    with pytest.raises(ConfigError, match="beams"):
        SyntheticOptions.from_dict({"beams": 10.5})
    with pytest.raises(ConfigError, match="dropout"):
        SyntheticOptions.from_dict({"dropout": 1.5})
    assert SyntheticOptions.from_dict({"length": 20}).length == 20.0


def test_cli_reports_bad_option_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert cli_main(["synth", str(tmp_path), "--length", "-3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "synthetic.length" in err[0]
