"""The player's /tf and /tf_static (tf2_msgs is generated into the venv): a real player process
on a short synthetic sequence (domain 84), a subscriber here. odom -> base_link must be the
sequence's odometry, sample for sample, with its stamps; base_link -> the scans' frame must be
the sequence's laser pose, latched. Also the scans the player sends as pre-serialized CDR must
be what rclpy would serialize."""

from __future__ import annotations

import math

import numpy as np
import pytest
from player_probe import play_and_listen
from quaternion import yaw_of as _yaw

from slam_bench.core import wire

pytestmark = pytest.mark.e2e

DOMAIN = 84
DURATION_S = 2.0


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory):
    from slam_bench.datasets.synthetic import SyntheticOptions, generate

    return generate(tmp_path_factory.mktemp("synth"), SyntheticOptions(length=3.0))


@pytest.fixture(scope="module")
def received(synthetic):
    """Everything the player published on /tf, /tf_static and /scan during a 2 s playback."""
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    from slam_bench.nodes import qos

    return play_and_listen(
        [
            "--sequence",
            str(synthetic.bag),
            "--reader-options",
            '{"preset": "mit_stata"}',
            "--rate",
            "4",
            "--duration",
            str(DURATION_S),
            "--soft-wait",
            "1",
            "--startup-timeout",
            "30",
        ],
        DOMAIN,
        {
            "tf": ("/tf", TFMessage, qos.sensor_qos()),
            "tf_static": ("/tf_static", TFMessage, qos.latched_qos()),
            "scan": ("/scan", LaserScan, qos.sensor_qos()),
        },
        timeout_s=60,
    )


def test_odom_to_base_link_is_the_sequence_odometry(received, synthetic) -> None:
    from slam_bench.datasets.open import open_sequence

    seq = open_sequence(synthetic.bag, preset="mit_stata")
    start = min(next(iter(seq.odometry())).stamp, next(iter(seq.scans())).stamp)
    odom = [o for o in seq.odometry() if o.stamp <= start + DURATION_S]
    tfs = [t for m in received["tf"] for t in m.transforms]
    assert len(tfs) == len(odom) > 50
    for t, o in zip(tfs, odom):
        assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
        assert t.header.stamp.sec * 1_000_000_000 + t.header.stamp.nanosec == wire.stamp_to_ns(
            o.stamp
        )
        tr = t.transform
        assert (tr.translation.x, tr.translation.y, tr.translation.z) == pytest.approx(
            (o.x, o.y, 0.0), abs=1e-12
        )
        assert tr.rotation.x == tr.rotation.y == 0.0
        assert math.hypot(tr.rotation.z, tr.rotation.w) == pytest.approx(1.0)
        assert _yaw(tr.rotation) == pytest.approx(o.yaw, abs=1e-12)


def test_base_link_to_laser_is_the_static_laser_pose(received, synthetic) -> None:
    from slam_bench.datasets.open import open_sequence

    seq = open_sequence(synthetic.bag, preset="mit_stata")
    first_scan = next(iter(seq.scans()))
    static = [t for m in received["tf_static"] for t in m.transforms]
    assert len(static) == 1
    t = static[0]
    assert t.header.frame_id == "base_link"
    assert t.child_frame_id == first_scan.frame_id == received["scan"][0].header.frame_id
    assert t.header.stamp.sec * 1_000_000_000 + t.header.stamp.nanosec == wire.stamp_to_ns(
        first_scan.stamp
    )
    lp = seq.laser_pose
    assert (t.transform.translation.x, t.transform.translation.y) == pytest.approx(
        (lp.x, lp.y), abs=1e-12
    )
    assert _yaw(t.transform.rotation) == pytest.approx(lp.yaw, abs=1e-12)


def test_scans_are_the_sequence_scans(received, synthetic) -> None:
    from slam_bench.datasets.open import open_sequence

    scans = list(open_sequence(synthetic.bag, preset="mit_stata").scans())
    assert len(received["scan"]) > 50
    for msg, scan in zip(received["scan"], scans):
        assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == wire.stamp_to_ns(
            scan.stamp
        )
        assert msg.angle_min == pytest.approx(scan.angle_min, rel=1e-6)
        assert msg.angle_increment == pytest.approx(scan.angle_increment, rel=1e-6)
        assert msg.range_max == pytest.approx(scan.range_max, rel=1e-6)
        np.testing.assert_array_equal(np.asarray(msg.ranges, dtype=np.float32), scan.ranges)
