"""ROS 1 / ROS 2 bags -> Sequence: which topic is the laser, where odometry comes from, and
where the laser sits on the robot.

Choices, in order (explicit arguments beat the preset, the preset beats auto-detection):
- Laser: the given scan topic (LaserScan or MultiEchoLaserScan), else the first such topic.
- Odometry: a given odom topic (nav_msgs/Odometry); else, when odom and base frames are
  given (or by the preset), the tf chain odom -> base from /tf (+ /tf_static), falling back
  to the preset's odom topic if the bag has no such chain; else the first Odometry topic;
  else none (noted).
- Laser pose in the base frame: the tf chain base -> laser frame (laser frame as given, else
  the scans' frame_id), from /tf_static or /tf; zero if the bag has no such chain (noted).
- Reference: a nav_msgs/Path on /reference (what `slam-bench convert` writes), last message.
- Stamps are header stamps; if the first scan's header stamp is zero, bag times are used.
Every pass (scans(), odometry(), events()) re-reads the bag: nothing is held in memory.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from slam_bench.core.types import (
    LaserScan,
    OdomSample,
    Pose2D,
    Sequence,
    SequenceMeta,
    SourceFile,
    Trajectory,
)
from slam_bench.datasets import bagmsg
from slam_bench.datasets.bag_source import BagSource, TopicInfo, open_source
from slam_bench.datasets.presets import Preset
from slam_bench.datasets.tfchain import TfOdometry, TfTree, norm_frame, stamp_seconds
from slam_bench.errors import InputError

REFERENCE_TOPIC = "/reference"
# What reading a decoded message raises when the bag's own definition of its type lacks the
# fields the type has (a damaged or foreign definition: the bag's definition wins on decoding).
MESSAGE_DAMAGE = (AttributeError, TypeError, ValueError, IndexError, KeyError)


def _lacks_fields(src: BagSource, topic: str, exc: BaseException) -> InputError:
    detail = " ".join(str(exc).split())
    return InputError(
        f"{src.path}: a message on {topic} does not have the fields of its type"
        f" ({type(exc).__name__}: {detail})"
    )


@dataclass(frozen=True)
class BagOptions:
    scan_topic: str | None = None
    odom_topic: str | None = None
    odom_frame: str | None = None
    base_frame: str | None = None
    laser_frame: str | None = None
    max_range: float | None = None
    preset: Preset | None = None


def _find_topic(src: BagSource, name: str) -> TopicInfo | None:
    """Exact name, else the same name with/without the leading '/' (ROS 1 vs 2 habits)."""
    if name in src.topics:
        return src.topics[name]
    alt = name[1:] if name.startswith("/") else "/" + name
    return src.topics.get(alt)


def _require_topic(src: BagSource, name: str, types: tuple[str, ...], what: str) -> TopicInfo:
    info = _find_topic(src, name)
    if info is None:
        raise InputError(
            f"{src.path}: no {what} topic {name!r} in the bag (topics: {src.describe_topics()})"
        )
    if info.msgtype not in types:
        raise InputError(f"{src.path}: topic {name!r} is {info.msgtype}, not {' or '.join(types)}")
    return info


def _first_of(src: BagSource, types: tuple[str, ...]) -> TopicInfo | None:
    return next((t for t in src.topics.values() if t.msgtype in types), None)


def _tf_topics(src: BagSource) -> dict[str, bool]:
    """tf topic name -> is static."""
    return {
        t.name: t.name.rstrip("/").endswith("tf_static")
        for t in src.topics.values()
        if t.msgtype in bagmsg.TF_TYPES
    }


def _probe_tf(src: BagSource, source: str, target: str) -> tuple[float, float, float] | None:
    """Pose of target in source from the tf topics; stops reading as soon as it is known."""
    tf = _tf_topics(src)
    if not tf:
        return None
    tree = TfTree()
    source, target = norm_frame(source), norm_frame(target)
    for topic, _t, msg in src.messages(tf):
        for _ in tree.add_message(msg, tf[topic]):
            pass
        pose = tree.lookup(source, target)
        if pose is not None:
            return pose
    return None


class BagSequence:
    """Decisions for one bag plus the streams that apply them."""

    def __init__(self, src: BagSource, opts: BagOptions) -> None:
        self.src, self.opts = src, opts
        self.notes: list[str] = list(src.notes)
        preset = opts.preset
        self.scan = self._scan_topic(preset)
        first = next(iter(src.messages([self.scan.name])), None)
        if first is None:
            raise InputError(f"{src.path}: scan topic {self.scan.name!r} holds no messages")
        first_msg = first[2]
        self.bag_time = stamp_seconds(first_msg.header.stamp) == 0.0
        if self.bag_time:
            self.notes.append("scan header stamps are zero: bag receive times used as stamps")
        if self.scan.msgtype == bagmsg.MULTI_ECHO:
            self.notes.append(
                "MultiEchoLaserScan: first echo of each beam kept (NaN where a beam has none)"
            )
        if opts.max_range is not None:
            self.notes.append(f"range_max set to {opts.max_range:g} m by the caller")
        self.tf_odom: tuple[str, str] | None = None
        self.odom_topic: TopicInfo | None = None
        self._choose_odometry(preset)
        self.base_frame = norm_frame(
            opts.base_frame
            or (preset.base_frame if preset else None)
            or self._odom_child()
            or "base_link"
        )
        scan_frame = norm_frame(first_msg.header.frame_id)
        self.laser_frame = norm_frame(
            opts.laser_frame or (preset.laser_frame if preset else None) or scan_frame or "laser"
        )
        self.laser_pose = self._laser_pose()

    def _laser_pose(self) -> Pose2D:
        base, laser = self.base_frame, self.laser_frame
        if base == laser:
            self.notes.append(f"scans are in the base frame {base}: laser pose zero")
            return Pose2D(0.0, 0.0, 0.0)
        pose = _probe_tf(self.src, base, laser)
        if pose is None:
            self.notes.append(f"no tf {base} -> {laser} in the bag: laser pose taken as zero")
            return Pose2D(0.0, 0.0, 0.0)
        self.notes.append(f"laser pose from tf {base} -> {laser}")
        return Pose2D(*pose)

    def _scan_topic(self, preset: Preset | None) -> TopicInfo:
        name = self.opts.scan_topic or (preset.scan_topic if preset else None)
        if name:
            return _require_topic(self.src, name, bagmsg.LASER_TYPES, "scan")
        info = _first_of(self.src, bagmsg.LASER_TYPES)
        if info is None:
            raise InputError(
                f"{self.src.path}: no LaserScan or MultiEchoLaserScan topic in the"
                f" bag (topics: {self.src.describe_topics()})"
            )
        return info

    def _choose_odometry(self, preset: Preset | None) -> None:
        opts, src = self.opts, self.src
        if opts.odom_topic:
            self.odom_topic = _require_topic(src, opts.odom_topic, (bagmsg.ODOMETRY,), "odometry")
            self.notes.append(f"odometry from {self.odom_topic.name}")
            return
        odom_frame = opts.odom_frame or (preset.odom_frame if preset else None)
        base_frame = opts.base_frame or (preset.base_frame if preset else None)
        if odom_frame and base_frame:
            if _probe_tf(src, odom_frame, base_frame) is not None:
                self.tf_odom = (norm_frame(odom_frame), norm_frame(base_frame))
                self.notes.append(f"odometry from tf {odom_frame} -> {base_frame}")
                return
            fallback = _find_topic(src, preset.odom_topic) if preset and preset.odom_topic else None
            if fallback is not None and fallback.msgtype == bagmsg.ODOMETRY:
                self.odom_topic = fallback
                self.notes.append(
                    f"no tf {odom_frame} -> {base_frame} in the bag: odometry from {fallback.name}"
                )
                return
            if opts.odom_frame and opts.base_frame:
                raise InputError(
                    f"{src.path}: no tf chain {odom_frame} -> {base_frame} in the bag"
                    f" (topics: {src.describe_topics()})"
                )
        info = _first_of(src, (bagmsg.ODOMETRY,))
        if info is not None:
            self.odom_topic = info
            self.notes.append(f"odometry from {info.name}")
        else:
            self.notes.append("no odometry in the bag (no Odometry topic, no tf chain asked for)")

    def _odom_child(self) -> str | None:
        if self.odom_topic is None:
            return None
        first = next(iter(self.src.messages([self.odom_topic.name])), None)
        return first[2].child_frame_id if first is not None else None

    def reference(self) -> Trajectory | None:
        info = _find_topic(self.src, REFERENCE_TOPIC)
        if info is None or info.msgtype != bagmsg.PATH:
            return None
        last = None
        for _topic, _t, msg in self.src.messages([info.name]):
            last = msg
        if last is None or not last.poses:
            return None
        self.notes.append(f"reference trajectory from the nav_msgs/Path on {info.name}")
        return bagmsg.path_to_trajectory(last)

    def events(
        self, want_scans: bool = True, want_odom: bool = True
    ) -> Iterator[LaserScan | OdomSample]:
        """Scans and odometry in bag order."""
        topics: dict[str, str] = {}
        if want_scans:
            topics[self.scan.name] = "scan"
        tf_static: dict[str, bool] = {}
        tf_odom = None
        if want_odom and self.odom_topic is not None:
            topics[self.odom_topic.name] = "odom"
        elif want_odom and self.tf_odom is not None:
            tf_static = _tf_topics(self.src)
            topics.update(dict.fromkeys(tf_static, "tf"))
            tf_odom = TfOdometry(*self.tf_odom)
        if not topics:
            return
        scan_type, max_range = self.scan.msgtype, self.opts.max_range
        for topic, t_ns, msg in self.src.messages(topics):
            role = topics[topic]
            try:
                if role == "scan":
                    stamp = t_ns * 1e-9 if self.bag_time else None
                    yield bagmsg.to_scan(msg, scan_type, stamp, max_range)
                elif role == "odom":
                    yield bagmsg.to_odom(msg)
                else:
                    assert tf_odom is not None
                    yield from tf_odom.feed(msg, tf_static[topic])
            except MESSAGE_DAMAGE as exc:
                raise _lacks_fields(self.src, topic, exc) from None

    def scans(self) -> Iterator[LaserScan]:
        return self.events(want_odom=False)  # type: ignore[return-value]

    def odometry(self) -> Iterator[OdomSample]:
        return self.events(want_scans=False)  # type: ignore[return-value]


def read_bag(
    path: Path,
    fmt: str,
    opts: BagOptions,
    *,
    name: str,
    sources: list[SourceFile],
    storage_suffix: str = "",
    want_reference: bool = True,
) -> Sequence:
    """A Sequence over one bag; `fmt` is "ros1bag" or "ros2bag" (sniffed by the caller)."""
    src = open_source(path, fmt, storage_suffix)
    try:
        bag = BagSequence(src, opts)
        reference = bag.reference() if want_reference else None
    except MESSAGE_DAMAGE as exc:
        raise _lacks_fields(src, "a topic it reads first", exc) from None
    meta = SequenceMeta(name=name, format=fmt, sources=sources, notes=bag.notes)
    return Sequence(
        meta,
        bag.scans,
        bag.odometry,
        reference=reference,
        laser_pose=bag.laser_pose,
        events=bag.events,
    )
