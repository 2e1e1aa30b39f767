"""datasets/fast_ros1.py: the wire-layout decoders give what rosbags' deserializer gives (through
bagmsg's converters), refuse what rosbags refuses, and a bag is opened once per Sequence."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from rosbags import rosbag1
from rosbags.serde import SerdeError

from slam_bench.core.types import LaserScan, OdomSample
from slam_bench.datasets import bag_source, bagmsg
from slam_bench.datasets.fast_ros1 import (
    FAST_DECODERS,
    decode_ros1_laser_scan,
    decode_ros1_odometry,
    decode_ros1_tf_message,
)
from slam_bench.datasets.msgbuild import Msgs
from slam_bench.datasets.open import open_sequence
from slam_bench.datasets.stata_bag import ros1_typestore
from slam_bench.datasets.synthetic import SyntheticOptions, generate

SCAN = "sensor_msgs/msg/LaserScan"
MAX_NS = 2_000_000_000 * 10**9  # ROS 1 time: 32-bit seconds
ODOM = "nav_msgs/msg/Odometry"
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")


@pytest.fixture(scope="module")
def store():
    return ros1_typestore()


def _scan_bytes(
    store, rng: np.random.Generator, beams: int, frame: str, intensities: int = 0
) -> bytes:
    scan = LaserScan(
        stamp=1.0,
        ranges=rng.uniform(0.1, 30.0, beams).astype(np.float32),
        angle_min=-2.1,
        angle_increment=0.004,
        range_min=0.02,
        range_max=30.0,
        frame_id=frame,
    )
    msg = Msgs(store, ros1=True).scan(scan, frame, int(rng.integers(0, MAX_NS)), 0.025)
    msg.intensities = rng.uniform(0, 1, intensities).astype(np.float32)
    return bytes(store.serialize_ros1(msg, SCAN))


def _odom_bytes(store, rng: np.random.Generator, parent: str, child: str) -> bytes:
    x, y, yaw = rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-3.1, 3.1)
    msg = Msgs(store, ros1=True).odometry(
        int(rng.integers(0, MAX_NS)), x, y, yaw, parent, child, v=0.3, w=-0.1
    )
    msg.pose.covariance = rng.normal(size=36)
    return bytes(store.serialize_ros1(msg, ODOM))


def test_md5sums_are_the_standard_definitions(store) -> None:
    for (msgtype, md5), _decoder in FAST_DECODERS.items():
        assert store.generate_msgdef(msgtype, ros_version=1)[1] == md5, msgtype


@pytest.mark.parametrize(
    "beams,frame,intensities",
    [(1040, "base_laser_link", 0), (1, "/laser", 1), (0, "", 0), (721, "läser", 721)],
)
def test_laser_scan_as_rosbags_decodes_it(store, beams: int, frame: str, intensities: int) -> None:
    raw = _scan_bytes(store, np.random.default_rng(beams), beams, frame, intensities)
    for stamp, max_range in ((None, None), (12.5, 8.0)):
        fast = bagmsg.to_scan(decode_ros1_laser_scan(raw), SCAN, stamp, max_range)
        slow = bagmsg.to_scan(store.deserialize_ros1(raw, SCAN), SCAN, stamp, max_range)
        assert fast.ranges.dtype == np.float32
        np.testing.assert_array_equal(fast.ranges, slow.ranges)
        for field in (
            "stamp",
            "angle_min",
            "angle_increment",
            "range_min",
            "range_max",
            "frame_id",
        ):
            assert getattr(fast, field) == getattr(slow, field), field


def test_odometry_as_rosbags_decodes_it(store) -> None:
    rng = np.random.default_rng(7)
    for parent, child in (("odom", "base_link"), ("", ""), ("/odom_combined", "bäse")):
        raw = _odom_bytes(store, rng, parent, child)
        fast, slow = decode_ros1_odometry(raw), store.deserialize_ros1(raw, ODOM)
        assert bagmsg.to_odom(fast) == bagmsg.to_odom(slow)
        assert (fast.header.frame_id, fast.child_frame_id) == (
            slow.header.frame_id,
            slow.child_frame_id,
        )


def _tf_bytes(store, rng: np.random.Generator, msgtype: str, count: int) -> bytes:
    msgs = Msgs(store, ros1=True)
    frames = ["map", "odom", "/base_link", "läser", ""]
    transforms = [
        msgs.transform(
            int(rng.integers(0, MAX_NS)),
            frames[i % 5],
            frames[(i + 1) % 5],
            *(float(v) for v in rng.uniform(-50, 50, 2)),  # type: ignore[call-arg]
            float(rng.uniform(-3.1, 3.1)),
        )
        for i in range(count)
    ]
    for t in transforms:  # a translation's z and a rotation off the plane must come through too
        t.transform.translation.z = rng.uniform(-1, 1)
        t.transform.rotation.x = rng.uniform(-0.1, 0.1)
    return bytes(store.serialize_ros1(msgs.tf(transforms, msgtype), msgtype))


def _tf_fields(msg) -> list[tuple]:
    return [
        (
            t.header.stamp.sec,
            t.header.stamp.nanosec,
            t.header.frame_id,
            t.child_frame_id,
            t.transform.translation.x,
            t.transform.translation.y,
            t.transform.translation.z,
            t.transform.rotation.x,
            t.transform.rotation.y,
            t.transform.rotation.z,
            t.transform.rotation.w,
        )
        for t in msg.transforms
    ]


@pytest.mark.parametrize("msgtype", TF_TYPES)
@pytest.mark.parametrize("count", [0, 1, 7])
def test_tf_message_as_rosbags_decodes_it(store, msgtype: str, count: int) -> None:
    raw = _tf_bytes(store, np.random.default_rng(count), msgtype, count)
    fast, slow = decode_ros1_tf_message(raw), store.deserialize_ros1(raw, msgtype)
    assert len(fast.transforms) == count
    assert _tf_fields(fast) == _tf_fields(slow)


@pytest.mark.parametrize(
    "decoder,make",
    [
        (decode_ros1_tf_message, lambda s, r: _tf_bytes(s, r, TF_TYPES[0], 3)),
        (decode_ros1_laser_scan, lambda s, r: _scan_bytes(s, r, 50, "laser", 50)),
        (decode_ros1_odometry, lambda s, r: _odom_bytes(s, r, "odom", "base")),
    ],
)
def test_damaged_payloads_are_refused_like_rosbags(store, decoder, make) -> None:
    raw = make(store, np.random.default_rng(3))
    msgtype = {decode_ros1_laser_scan: SCAN, decode_ros1_odometry: ODOM}.get(decoder, TF_TYPES[0])
    for bad in (raw[:-1], raw + b"\x00", raw[:10], raw[:20], b""):
        with pytest.raises(SerdeError):  # rosbags refuses it ...
            store.deserialize_ros1(bad, msgtype)
        with pytest.raises((struct.error, ValueError)):  # ... and so does the fast path
            decoder(bad)
    bad_utf8 = bytearray(raw)
    bad_utf8[16 + 4 * (decoder is decode_ros1_tf_message)] = 0xFF  # the header's frame_id
    with pytest.raises(UnicodeDecodeError):
        decoder(bytes(bad_utf8))


@pytest.fixture(scope="module")
def synthetic_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fast_ros1")
    return generate(out, SyntheticOptions.from_dict({"length": 4, "seed": 3})).bag


def _events(bag: Path) -> list[LaserScan | OdomSample]:
    return list(open_sequence(bag).events())


def test_a_replay_reads_the_same_events_as_through_rosbags(
    synthetic_bag: Path, monkeypatch
) -> None:
    fast = _events(synthetic_bag)
    monkeypatch.setattr(bag_source, "FAST_DECODERS", {})
    slow = _events(synthetic_bag)
    assert len(fast) == len(slow) > 100
    assert {type(e) for e in fast} == {LaserScan, OdomSample}
    for a, b in zip(fast, slow):
        assert type(a) is type(b)
        if isinstance(a, LaserScan):
            assert isinstance(b, LaserScan)
            np.testing.assert_array_equal(a.ranges, b.ranges)
            assert (
                a.stamp,
                a.angle_min,
                a.angle_increment,
                a.range_min,
                a.range_max,
                a.frame_id,
            ) == (b.stamp, b.angle_min, b.angle_increment, b.range_min, b.range_max, b.frame_id)
        else:
            assert a == b


def test_a_sequence_opens_its_bag_once(synthetic_bag: Path, monkeypatch) -> None:
    """rosbags reads the whole index at each open: the probes and the replay share one."""
    opens = []
    real_open = rosbag1.Reader.open

    def counting_open(self):
        opens.append(self.path)
        return real_open(self)

    monkeypatch.setattr(rosbag1.Reader, "open", counting_open)
    seq = open_sequence(synthetic_bag)
    assert sum(1 for _ in seq.events()) > 100
    assert sum(1 for _ in seq.scans()) > 50
    assert len(opens) == 1


def test_a_standard_bag_replays_without_building_the_typestore(
    synthetic_bag: Path, monkeypatch
) -> None:
    """Every topic of a synthetic bag (scans, odometry, /tf) has a fast decoder: the ROS 1
    typestore, ~85 ms of CPU to build, is never built for it."""

    def refuse(*_args, **_kwargs):
        raise AssertionError("the typestore was built")

    monkeypatch.setattr(bag_source, "build_typestore", refuse)
    seq = open_sequence(synthetic_bag)
    assert sum(1 for _ in seq.events()) > 100
