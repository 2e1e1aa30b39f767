"""Message sources over bag files: (topic, bag time, decoded message) streams, one per pass.

Three sources share one interface so the Sequence builder never knows which it has:
- ROS 1 bags through rosbags' rosbag1 reader (the index);
- ROS 2 bags (sqlite3 or MCAP; a directory with metadata.yaml, or a bare storage file)
  through rosbags' rosbag2 reader;
- ROS 1 bags whose index rosbags refuses, through ros1_chunk_scan (record walk).
rosbags.highlevel.AnyReader is not used because it tells ROS 1 from ROS 2 by the '.bag'
suffix, and open_sequence decides by content; the typestore is built the way AnyReader builds
it (from the message definitions the bag carries), over the distribution's store so that
types a bag omits (e.g. an old 'roslib/Header' definition) still resolve. The ROS 1 store
lacks tf2_msgs; a ROS 1 bag's own definition of tf2_msgs/TFMessage fills the gap.
"""

from __future__ import annotations

import functools
import os
import tempfile
import weakref
from collections.abc import Collection, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import MessageDefinitionFormat
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.msg import normalize_msgtype

from slam_bench.datasets.fast_ros1 import FAST_DECODERS
from slam_bench.datasets.ros1_chunk_scan import Ros1ChunkScan
from slam_bench.errors import InputError


def _flat(exc: object) -> str:
    """An exception's text on one line (the InputError contract)."""
    return " ".join(str(exc).split())


@dataclass(frozen=True)
class TopicInfo:
    name: str
    msgtype: str  # normalised: pkg/msg/Type
    count: int


def _types_from_def(fmt: Any, text: str, msgtype: str) -> dict[str, Any]:
    if fmt == MessageDefinitionFormat.MSG:
        return dict(get_types_from_msg(text, msgtype))
    if fmt == MessageDefinitionFormat.IDL:
        sep = "=" * 80 + "\n"
        if text.startswith(f"{sep}IDL: "):
            out: dict[str, Any] = {}
            for part in text.split(sep)[1:]:
                _hdr, idl = part.split("\n", 1)
                out.update(get_types_from_idl(idl))
            return out
        return dict(get_types_from_idl(text))
    return {}


def parse_definitions(defs: list[tuple[Any, str, str]]) -> dict[str, Any]:
    """The types of the (format, text, msgtype) definitions a bag carries; a damaged text
    raises here, when the bag is opened."""
    typs: dict[str, Any] = {}
    for fmt, text, msgtype in defs:
        typs.update(_types_from_def(fmt, text, msgtype))
    return typs


def build_typestore(typs: dict[str, Any], ros2: bool) -> Any:
    """Typestore = the distribution's store plus the bag's own types (parse_definitions);
    where a bag's definition conflicts with the store, the bag's own wins."""
    base = Stores.ROS2_JAZZY if ros2 else Stores.ROS1_NOETIC
    store = get_typestore(base)
    try:
        store.register(typs)
        return store
    except Exception:  # conflicting definition: bag's own over a copy of the store's
        merged = dict(get_typestore(base).fielddefs)
        merged.update(typs)
        store = get_typestore(Stores.EMPTY)
        store.register(merged)
        return store


class BagSource:
    """Base: `topics` in connection order, `messages(topics)` re-reads the file each call.

    The typestore is built at its first use, not at open: the distribution's store is costly to
    build (rosbags creates a class per message type; docs/performance.md), and a ROS 1 bag of the
    standard LaserScan and Odometry (every benchmark bag the synthetic generator writes) is decoded
    by fast_ros1 without it. The bag's own definitions are still parsed at open (`_types`), so a
    damaged one is refused there as before."""

    path: Path
    format: str
    notes: list[str]
    topics: dict[str, TopicInfo]
    _types: dict[str, Any]
    _ros2: bool

    @functools.cached_property
    def typestore(self) -> Any:
        return build_typestore(self._types, self._ros2)

    def messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Any]]:
        raise NotImplementedError

    def _decode(self, decode: Any, raw: bytes, msgtype: str, topic: str) -> Any:
        try:
            return decode(raw, msgtype)
        except Exception as exc:  # rosbags raises several types for a bad payload
            raise InputError(
                f"{self.path}: cannot decode a {msgtype} message on {topic} ({_flat(exc)})"
            ) from None

    def _ros1_decoder(self, msgtype: str, md5sum: str) -> Any:
        """rosbags' deserializer, or fast_ros1's for a standard LaserScan, Odometry or
        MultiEchoLaserScan."""
        fast = FAST_DECODERS.get((msgtype, md5sum))
        if fast is not None:
            return lambda raw, _t: fast(raw)
        return self.typestore.deserialize_ros1

    def describe_topics(self) -> str:
        return ", ".join(f"{t.name} [{t.msgtype}]" for t in self.topics.values()) or "none"


@contextmanager
def _storage_path(path: Path, suffix: str) -> Iterator[Path]:
    """rosbags picks a bare ROS 2 storage plugin by suffix; give it the right one by symlink."""
    if path.is_dir() or path.suffix == suffix:
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="slam_bench_bag_") as tmp:
        link = Path(tmp) / f"bag{suffix}"
        os.symlink(path.resolve(), link)
        yield link


class RosbagsSource(BagSource):
    """ROS 1 or ROS 2 bag read through rosbags' own readers and index.

    The reader is opened once and kept until the source is closed or collected: rosbags reads
    the bag's whole index at each open, and a Sequence reads its bag four to five times (the
    probes of BagSequence, then the events; the cost: docs/performance.md)."""

    def __init__(self, path: Path, fmt: str, storage_suffix: str = "") -> None:
        self.path, self.format, self.notes = path, fmt, []
        self._ros2 = fmt == "ros2bag"
        self._suffix = storage_suffix
        self._reader_open: Any = None
        self._close = weakref.finalize(self, lambda: None)
        try:
            reader = self._reader()
            conns = list(reader.connections)
            self.topics = {}
            for c in conns:
                # rosbags passes metadata.yaml's values through: a topic "named" 0 is damage
                if not isinstance(c.topic, str) or not isinstance(c.msgtype, str):
                    raise InputError(
                        f"{path}: the bag lists a topic whose name or type is not"
                        f" text ({c.topic!r}: {c.msgtype!r})"
                    )
                old = self.topics.get(c.topic)
                count = c.msgcount + (old.count if old else 0)
                self.topics[c.topic] = TopicInfo(c.topic, c.msgtype, count)
            self._types = parse_definitions(
                [(c.msgdef.format, c.msgdef.data, c.msgtype) for c in conns]
            )
        except BaseException:
            self.close()
            raise

    def _reader(self) -> Any:
        """The open reader (opened at the first call)."""
        if self._reader_open is None:
            # one of the two: rosbag2's import costs ~60 ms of CPU (its storage plugins)
            if self._ros2:
                from rosbags.rosbag2 import Reader as reader_class
            else:
                from rosbags.rosbag1 import Reader as reader_class  # type: ignore[assignment]
            stack = ExitStack()
            try:
                reader = reader_class(stack.enter_context(_storage_path(self.path, self._suffix)))
                reader.open()
            except BaseException:
                stack.close()
                raise
            stack.callback(reader.close)
            self._reader_open = reader
            self._close = weakref.finalize(self, stack.close)
        return self._reader_open

    def close(self) -> None:
        """Close the reader (and remove the storage link); a later read opens it again."""
        self._close()
        self._reader_open = None

    def messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Any]]:
        wanted = set(topics)
        try:
            reader = self._reader()
            conns = [c for c in reader.connections if c.topic in wanted]
            if not conns:
                return
            decoders = {
                c.id: self.typestore.deserialize_cdr
                if self._ros2
                else self._ros1_decoder(c.msgtype, c.digest)
                for c in conns
            }
            for conn, t, raw in reader.messages(connections=conns):
                msg = self._decode(decoders[conn.id], raw, conn.msgtype, conn.topic)
                yield conn.topic, t, msg
        except InputError:
            raise
        except Exception as exc:
            raise InputError(
                f"{self.path}: bag became unreadable while reading"
                f" ({type(exc).__name__}: {_flat(exc)})"
            ) from None


class ChunkScanSource(BagSource):
    """ROS 1 bag read by walking its records (see ros1_chunk_scan)."""

    def __init__(self, path: Path, why: str) -> None:
        self.path, self.format = path, "ros1bag"
        self._scan = Ros1ChunkScan(path)
        self._conns = dict(self._scan.connections)
        self.topics = {}
        for cid, c in self._conns.items():
            msgtype = normalize_msgtype(c.msgtype)
            old = self.topics.get(c.topic)
            count = self._scan.counts.get(cid, 0) + (old.count if old else 0)
            self.topics[c.topic] = TopicInfo(c.topic, msgtype, count)
        defs = [
            (MessageDefinitionFormat.MSG, c.msgdef, normalize_msgtype(c.msgtype))
            for c in self._conns.values()
            if c.msgdef
        ]
        self._types, self._ros2 = parse_definitions(defs), False
        r = self._scan.report
        self.notes = [
            "ROS 1 bag read by walking its records, not through its index: rosbags refused it"
            f" ({why}); {r.chunks} chunks, {r.messages} messages, {r.fixed_index_records}"
            " INDEX_DATA v1 records taken as 12 x count bytes instead of their declared length;"
            " messages in file order"
        ]

    def messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Any]]:
        wanted = {cid for cid, c in self._conns.items() if c.topic in set(topics)}
        if not wanted:
            return
        types = {cid: normalize_msgtype(self._conns[cid].msgtype) for cid in wanted}
        decoders = {cid: self._ros1_decoder(types[cid], self._conns[cid].md5sum) for cid in wanted}
        for cid, t, raw in self._scan.messages(wanted):
            c = self._conns[cid]
            yield c.topic, t, self._decode(decoders[cid], raw, types[cid], c.topic)


def open_source(path: Path, fmt: str, storage_suffix: str = "") -> BagSource:
    """The right source for a bag whose format was sniffed; ROS 1 falls back to the walker."""
    if fmt == "ros2bag":
        try:
            return RosbagsSource(path, fmt, storage_suffix)
        except InputError:
            raise
        except Exception as exc:
            raise InputError(
                f"{path}: unreadable ROS 2 bag ({type(exc).__name__}: {_flat(exc)})"
            ) from None
    try:
        return RosbagsSource(path, fmt)
    except InputError:
        raise
    except Exception as exc:
        why = f"{type(exc).__name__}: {_flat(exc)}" if str(exc) else type(exc).__name__
    try:
        return ChunkScanSource(path, why)
    except InputError as exc:
        raise InputError(f"{exc} (rosbags also refused it: {why})") from None
    except Exception as exc:  # e.g. a damaged message definition the typestore cannot parse
        raise InputError(
            f"{path}: unreadable ROS 1 bag ({type(exc).__name__}: {_flat(exc)};"
            f" rosbags refused it: {why})"
        ) from None
