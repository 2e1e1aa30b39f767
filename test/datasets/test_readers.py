"""Sequence readers: every real dataset reads with the figures of its README, bags by content,
the damaged ccny bag through the record walk, and bad input fails as one InputError line."""

from __future__ import annotations

import gzip
import hashlib
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from slam_bench.core.types import LaserScan, OdomSample, Pose2D, Trajectory
from slam_bench.datasets.open import open_sequence
from slam_bench.datasets.relations import read_relations
from slam_bench.datasets.stata_bag import write_stata_bag
from slam_bench.datasets.tfchain import TfOdometry
from slam_bench.datasets.tum import read_tum, write_tum
from slam_bench.errors import ConfigError, InputError


def fov_deg(scan: LaserScan) -> float:
    return math.degrees(scan.angle_max - scan.angle_min)


def one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


# ---------------------------------------------------------------- a Stata-like bag of our own
N_SYN = 40
LASER = Pose2D(0.275, -0.01, 0.02)


def stata_events() -> list[LaserScan | OdomSample]:
    out: list[LaserScan | OdomSample] = []
    for i in range(N_SYN):
        t = 1_300_000_000.0 + 0.05 * i
        out.append(OdomSample(t, 0.05 * i, 0.01 * i * i, math.sin(0.1 * i)))
        ranges = (1.0 + np.arange(1040, dtype=np.float32) * 0.01 + i).astype(np.float32)
        ranges[::97] = np.inf
        out.append(LaserScan(t + 0.01, ranges, -2.2689, 0.004363, 0.023, 60.0, "base_laser_link"))
    return out


@pytest.fixture(scope="module")
def stata_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("stata") / "stata-like.bag"
    write_stata_bag(path, stata_events(), LASER)
    return path


def test_stata_layout_reads_with_preset_and_auto_detection(stata_bag: Path) -> None:
    expected = stata_events()
    want_scans = [e for e in expected if isinstance(e, LaserScan)]
    want_odom = [e for e in expected if isinstance(e, OdomSample)]
    for preset in ("mit_stata", None):  # the preset named, then found by auto-detection
        seq = open_sequence(stata_bag, preset=preset)
        assert seq.meta.format == "ros1bag"
        scans = list(seq.scans())
        odom = list(seq.odometry())
        assert len(scans) == N_SYN and len(odom) == N_SYN
        for got, want in zip(scans, want_scans):
            assert got.stamp == pytest.approx(want.stamp, abs=1e-6)
            np.testing.assert_array_equal(got.ranges, want.ranges)
            assert got.frame_id == "base_laser_link"
        for got_odom, want_sample in zip(odom, want_odom):
            assert (got_odom.stamp, got_odom.x, got_odom.y) == pytest.approx(
                (want_sample.stamp, want_sample.x, want_sample.y), abs=1e-6
            )
            assert math.isclose(got_odom.yaw, want_sample.yaw, abs_tol=1e-9)
        assert (seq.laser_pose.x, seq.laser_pose.y, seq.laser_pose.yaw) == pytest.approx(
            (LASER.x, LASER.y, LASER.yaw), abs=1e-9
        )
        kinds = [type(e) for e in seq.events()]
        assert kinds == [type(e) for e in expected]
    notes = " | ".join(open_sequence(stata_bag, preset="mit_stata").meta.notes)
    assert "odometry from tf odom_combined -> base_link" in notes
    assert "odometry from /base_odometry/odom" in " | ".join(open_sequence(stata_bag).meta.notes)


def test_ros1_tf_tfmessage_odometry(tmp_path: Path) -> None:
    path = tmp_path / "old-tf.bag"
    write_stata_bag(
        path, stata_events(), LASER, with_odom_topic=False, tf_msgtype="tf/msg/tfMessage"
    )
    seq = open_sequence(path)  # no Odometry topic and no frames given: no odometry
    assert list(seq.odometry()) == []
    seq = open_sequence(path, preset="mit_stata")
    want = [e for e in stata_events() if isinstance(e, OdomSample)]
    got = list(seq.odometry())
    assert [o.stamp for o in got] == pytest.approx([o.stamp for o in want], abs=1e-6)
    assert seq.laser_pose.x == pytest.approx(LASER.x)


def test_preset_falls_back_to_odom_topic_without_tf(tmp_path: Path) -> None:
    path = tmp_path / "no-tf.bag"
    write_stata_bag(path, stata_events(), with_tf=False)
    seq = open_sequence(path, preset="mit_stata")
    assert len(list(seq.odometry())) == N_SYN
    assert any("no tf odom_combined -> base_link" in n for n in seq.meta.notes)
    assert seq.laser_pose == Pose2D(0.0, 0.0, 0.0)


def test_bag_is_recognised_by_content_not_name(stata_bag: Path, tmp_path: Path) -> None:
    odd = tmp_path / "recording.dat"
    shutil.copy(stata_bag, odd)
    seq = open_sequence(odd)
    assert seq.meta.format == "ros1bag" and sum(1 for _ in seq.scans()) == N_SYN
    assert seq.meta.sources[0].sha256 == hashlib.sha256(odd.read_bytes()).hexdigest()


def test_missing_topic_names_file_topic_and_present_topics(stata_bag: Path) -> None:
    with pytest.raises(InputError) as exc:
        open_sequence(stata_bag, scan_topic="/front_scan")
    msg = one_line(exc)
    assert str(stata_bag) in msg and "/front_scan" in msg and "/base_scan" in msg
    with pytest.raises(InputError) as exc:
        open_sequence(stata_bag, odom_topic="/wheel_odom")
    assert "/wheel_odom" in one_line(exc) and "/base_odometry/odom" in str(exc.value)
    with pytest.raises(InputError) as exc:
        open_sequence(stata_bag, odom_frame="map", base_frame="base_link")
    assert "map -> base_link" in one_line(exc)
    with pytest.raises(ConfigError):
        open_sequence(stata_bag, preset="no_such_preset")


def test_truncated_and_garbage_bags_fail_with_one_line(
    stata_bag: Path, tmp_path: Path, datasets_dir: Path
) -> None:
    cut = tmp_path / "truncated.bag"
    data = stata_bag.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 40)
    noise = tmp_path / "noise.bin"
    noise.write_bytes(bytes(range(256)) * 40)
    ccny_cut = tmp_path / "ccny-cut.bag"
    ccny_cut.write_bytes((datasets_dir / "ccny-demo" / "demo.bag").read_bytes()[:300_000])
    for path in (cut, garbage, noise, ccny_cut):
        with pytest.raises(InputError) as exc:
            seq = open_sequence(path)
            list(seq.scans())
        assert str(path) in one_line(exc)


def test_tf_odometry_composes_a_multi_link_chain_on_odom_end_link_updates() -> None:
    from types import SimpleNamespace as NS

    def tf(parent: str, child: str, t: float, x: float, yaw: float) -> NS:
        return NS(
            header=NS(frame_id=parent, stamp=NS(sec=int(t), nanosec=int(round((t % 1) * 1e9)))),
            child_frame_id=child,
            transform=NS(
                translation=NS(x=x, y=0.0, z=0.0),
                rotation=NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
            ),
        )

    odo = TfOdometry("/odom", "base_link")
    static = NS(transforms=[tf("base_footprint", "base_link", 0.0, 0.1, 0.0)])
    assert list(odo.feed(static, True)) == []
    # odom -> base_footprint is the end link (the link into base_link is static)
    out = list(
        odo.feed(NS(transforms=[tf("/odom", "/base_footprint", 1.0, 1.0, math.pi / 2)]), False)
    )
    assert len(out) == 1
    assert (out[0].stamp, out[0].x, out[0].y, out[0].yaw) == pytest.approx(
        (1.0, 1.0, 0.1, math.pi / 2)
    )
    # an upstream link (map -> odom) updating emits nothing
    assert list(odo.feed(NS(transforms=[tf("map", "odom", 1.5, 3.0, 0.0)]), False)) == []
    # a body link re-sent on /tf (ROS 1 robot_state_publisher, future-dated) emits nothing,
    # but its latest transform is used from then on
    assert (
        list(odo.feed(NS(transforms=[tf("base_footprint", "base_link", 2.5, 0.2, 0.0)]), False))
        == []
    )
    out = list(odo.feed(NS(transforms=[tf("odom", "base_footprint", 2.0, 2.0, 0.0)]), False))
    assert [(o.stamp, o.x, o.y) for o in out] == [pytest.approx((2.0, 2.2, 0.0))]


# ---------------------------------------------------------------- the real datasets
def test_intel_folder_reads_log_reference_and_relations(datasets_dir: Path) -> None:
    seq = open_sequence(datasets_dir / "intel")
    scans = list(seq.scans())
    assert len(scans) == 910
    assert {len(s.ranges) for s in scans} == {180}
    assert fov_deg(scans[0]) == pytest.approx(180.0)
    assert scans[0].stamp == pytest.approx(976052890.244111, abs=1e-6)
    assert scans[-1].stamp - scans[0].stamp == pytest.approx(2650.859, abs=1e-3)
    assert len(list(seq.odometry())) == 910
    assert seq.reference is not None and len(seq.reference) == 910
    assert seq.relations is not None and len(seq.relations) == 2984
    sums = {
        name: digest
        for digest, name in (
            line.split() for line in (datasets_dir / "SHA256SUMS").read_text().splitlines()
        )
    }
    used = {Path(s.path).relative_to(datasets_dir).as_posix(): s.sha256 for s in seq.meta.sources}
    assert used == {k: v for k, v in sums.items() if k.startswith("intel/")}
    # 81.83 is no return (>= 50 m range_max); the largest real reading is 25.38 m
    r = np.concatenate([s.ranges[s.valid_mask()] for s in scans])
    assert r.max() == pytest.approx(25.38) and r.min() == pytest.approx(0.23)


@pytest.fixture(scope="module")
def intel_raw(datasets_dir: Path):
    seq = open_sequence(datasets_dir / "intel-raw-part")
    return seq, list(seq.events())


def test_intel_raw_part_keeps_log_order_with_265_backward_steps(intel_raw) -> None:
    seq, events = intel_raw
    scans = [e for e in events if isinstance(e, LaserScan)]
    odom = [e for e in events if isinstance(e, OdomSample)]
    assert len(scans) == 5505 and len(odom) == 5505
    assert [type(e) for e in events[:4]] == [OdomSample, LaserScan, OdomSample, LaserScan]
    stamps = np.array([s.stamp for s in scans])
    assert int(np.sum(np.diff(stamps) < 0)) == 265
    assert stamps[0] == pytest.approx(976052857.337530, abs=1e-6)
    assert stamps[-1] == pytest.approx(976053945.949840, abs=1e-6)
    assert [s.stamp for s in seq.scans()][:50] == list(stamps[:50])
    assert any("265 of 5504" in n for n in seq.meta.notes)
    xy = np.array([(o.x, o.y) for o in odom])
    assert np.sum(np.hypot(*np.diff(xy, axis=0).T)) == pytest.approx(204.5, abs=0.1)
    nret = sum(int(np.sum(~s.valid_mask())) for s in scans)
    assert nret == 48459  # the 81.83 no-return readings


def test_1030_intel_relations_land_on_intel_raw_part_scans(intel_raw, datasets_dir: Path) -> None:
    _seq, events = intel_raw
    stamps = np.sort([e.stamp for e in events if isinstance(e, LaserScan)])
    rels = read_relations(datasets_dir / "intel" / "intel.relations")

    def on_scan(t: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(stamps, t), 1, len(stamps) - 1)
        return np.minimum(np.abs(stamps[i] - t), np.abs(stamps[i - 1] - t)) <= 1e-4

    t1 = np.array([r.t1 for r in rels])
    t2 = np.array([r.t2 for r in rels])
    assert int(np.sum(on_scan(t1) & on_scan(t2))) == 1030


def test_ccny_demo_reads_through_the_record_walk(datasets_dir: Path) -> None:
    seq = open_sequence(datasets_dir / "ccny-demo")
    scans = list(seq.scans())
    assert len(scans) == 360
    assert {len(s.ranges) for s in scans} == {681}
    assert fov_deg(scans[0]) == pytest.approx(239.06, abs=0.01)
    assert scans[0].range_min == pytest.approx(0.02) and scans[0].range_max == pytest.approx(5.6)
    assert scans[0].frame_id == "laser"
    stamps = np.array([s.stamp for s in scans])
    assert np.all(np.diff(stamps) > 0) and stamps[-1] - stamps[0] == pytest.approx(35.8, abs=0.1)
    assert list(seq.odometry()) == []
    assert any("walking its records" in n and "2 INDEX_DATA" in n for n in seq.meta.notes)


def test_deutsches_museum_multi_echo_keeps_the_first_echo(datasets_dir: Path) -> None:
    from rosbags.rosbag1 import Reader
    from rosbags.typesys import Stores, get_typestore

    path = datasets_dir / "deutsches-museum-tiny" / "b0-2014-07-21-12-42-53-tiny.bag"
    seq = open_sequence(path)
    first = next(iter(seq.scans()))
    assert len(first.ranges) == 1079
    assert fov_deg(first) == pytest.approx(269.5, abs=1e-3)
    assert first.range_max == pytest.approx(60.0)
    assert any("first echo" in n for n in seq.meta.notes)
    store = get_typestore(Stores.ROS1_NOETIC)
    with Reader(path) as reader:  # the fast first-echo decoder against rosbags' own decoding
        conn = next(c for c in reader.connections if c.topic == "horizontal_laser_2d")
        raws = [raw for _c, _t, raw in reader.messages(connections=[conn])]
    got = list(seq.scans())
    assert len(got) == len(raws) == 222
    for scan, raw in zip(got[::20], raws[::20]):
        msg: Any = store.deserialize_ros1(raw, conn.msgtype)
        want = np.array(
            [b.echoes[0] if len(b.echoes) else np.nan for b in msg.ranges], dtype=np.float32
        )
        np.testing.assert_array_equal(scan.ranges, want)
        assert scan.stamp == pytest.approx(
            msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, abs=1e-9
        )
        assert (
            scan.angle_min == pytest.approx(msg.angle_min)
            and scan.frame_id == "horizontal_laser_link"
        )
    assert any(len(b.echoes) > 1 for b in msg.ranges)  # a real multi-echo scan


@pytest.mark.parametrize(
    "log, scans, beams, rmax",
    [
        ("aces", 440, 180, 50.0),
        ("freiburg-101", 292, 360, 80.99),
        ("seattle", 241, 361, 50.0),
        ("edmonton", 340, 180, 50.0),
    ],
)
def test_radish_logs(datasets_dir: Path, log: str, scans: int, beams: int, rmax: float) -> None:
    seq = open_sequence(datasets_dir / "radish-corrected" / f"{log}-corrected.log.gz")
    got = list(seq.scans())
    assert len(got) == scans and {len(s.ranges) for s in got} == {beams}
    assert fov_deg(got[0]) == pytest.approx(180.0)
    assert got[0].range_max == pytest.approx(rmax)
    assert any("NEFF" in n for n in seq.meta.notes)
    assert any("relative seconds" in n for n in seq.meta.notes)


def test_radish_folder_is_ambiguous(datasets_dir: Path) -> None:
    with pytest.raises(InputError) as exc:
        open_sequence(datasets_dir / "radish-corrected")
    assert "more than one laser log" in one_line(exc)


# ---------------------------------------------------------------- CARMEN details
def test_carmen_robotlaser1_flaser_without_odom_and_gzip(tmp_path: Path) -> None:
    rl = (
        "ROBOTLASER1 0 -1.5 3.0 0.5 8.0 0.01 0 7 1 2 3 8 9 4 5 0 1.2 3.4 0 1.0 3.4 0 0 0 0 0 0 "
        "10.5 host 10.5"
    )
    fl = "FLASER 4 1 2 81.83 3 1 2 0.5 1 2 0.5 11.0 host 11.0"
    text = f"# comment\nPARAM robot_use_laser on nohost 0\n{rl}\nNEFF 3\n{fl}\n"
    plain = tmp_path / "mini.log"
    plain.write_text(text)
    packed = tmp_path / "mini.anything"
    packed.write_bytes(gzip.compress(text.encode()))
    for path in (plain, packed):
        seq = open_sequence(path)
        a, b = list(seq.scans())
        assert (a.angle_min, a.angle_increment, a.range_max) == (-1.5, 0.5, 8.0)
        assert list(a.ranges) == [1, 2, 3, 8, 9, 4, 5] and not a.valid_mask()[3]
        assert fov_deg(b) == pytest.approx(180.0) and not b.valid_mask()[2]
        odom = list(seq.odometry())  # no ODOM lines: the scans' odometry poses
        assert [(o.stamp, o.x) for o in odom] == [(10.5, 1.0), (11.0, 1.0)]
        assert seq.laser_pose.x == pytest.approx(0.2)


def test_truncated_gzip_carmen_log_fails_with_one_line(datasets_dir: Path, tmp_path: Path) -> None:
    cut = tmp_path / "aces-cut.log.gz"
    cut.write_bytes(
        (datasets_dir / "radish-corrected" / "aces-corrected.log.gz").read_bytes()[:100_000]
    )
    with pytest.raises(InputError) as exc:
        list(open_sequence(cut).scans())
    assert str(cut) in one_line(exc)


def test_carmen_malformed_line_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.clf"
    bad.write_text("ODOM 0 0 0 0 0 0 1.0 h 1.0\nFLASER 180 1 2 3\n")
    with pytest.raises(InputError) as exc:
        open_sequence(bad)
    assert f"{bad}:2:" in one_line(exc)


# ---------------------------------------------------------------- TUM and relations
def test_tum_round_trip_is_exact(tmp_path: Path) -> None:
    traj = Trajectory(
        np.array([976052890.244111, 976052892.4424, 976052893.797315]),
        np.array([[0.1, -2.5], [1e-7, 3.25], [12.345678901, -0.0]]),
        np.array([0.3, -3.1, 1.5]),
    )
    path = tmp_path / "t.tum"
    write_tum(path, traj)
    back = read_tum(path)
    np.testing.assert_allclose(back.stamps, traj.stamps, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(back.xy, traj.xy)
    np.testing.assert_allclose(back.yaw, traj.yaw, atol=1e-12)


def test_malformed_tum_and_relations_name_file_and_line(tmp_path: Path) -> None:
    tum = tmp_path / "bad.tum"
    tum.write_text("# t x y z qx qy qz qw\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 x 1\n")
    with pytest.raises(InputError) as exc:
        read_tum(tum)
    assert f"{tum}:3:" in one_line(exc)
    rel = tmp_path / "bad.relations"
    rel.write_text("1 2 0.1 0.2 0 0 0 0.3\n1 2 0.1\n")
    with pytest.raises(InputError) as exc:
        read_relations(rel)
    assert f"{rel}:2:" in one_line(exc)
