"""Read a ROS 1 bag (v2.0) by walking its records front to back, ignoring its index.

Why: rosbags reads a bag through its index, and refuses a bag whose index is damaged.
ccny-demo/demo.bag is such a bag: its two INDEX_DATA records (version 1) declare
data_len = 20 x count but hold 12 x count bytes, the size version 1 defines (8-byte time +
4-byte offset per entry). The chunks themselves are intact. So this walker reads every
record in file order, takes 12 x count as the length of a version-1 index record whatever
it declares, takes connections (with their message definitions) and messages from inside
the chunks, and leaves the payloads to rosbags' deserializer. Messages come in file order
(chunk after chunk), which for a recorded bag is receive order.

A bag damaged beyond that (bad magic, a record cut short, a header that does not parse, an
undecompressable chunk) raises one InputError line naming the file and the byte offset.
"""

from __future__ import annotations

import bz2
import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from slam_bench.errors import InputError

MAGIC = b"#ROSBAG V2.0\n"

OP_MSG_DATA = 0x02
OP_BAG_HEADER = 0x03
OP_INDEX_DATA = 0x04
OP_CHUNK = 0x05
OP_CHUNK_INFO = 0x06
OP_CONNECTION = 0x07

_U32 = struct.Struct("<I")
_MAX_HEADER = 1 << 24  # no sane record header is 16 MiB


@dataclass(frozen=True)
class Ros1Connection:
    """One connection record: enough to pick topics and build the types to decode them."""

    id: int
    topic: str
    msgtype: str  # as written in the bag, e.g. "sensor_msgs/LaserScan"
    md5sum: str
    msgdef: str


@dataclass
class ScanReport:
    """What a full walk found, for Sequence.meta.notes."""

    chunks: int = 0
    messages: int = 0
    fixed_index_records: int = 0


def _parse_header(data: bytes | memoryview, where: str) -> dict[str, bytes]:
    """Record header: a run of (uint32 length, b"name=value") fields."""
    fields: dict[str, bytes] = {}
    pos, end = 0, len(data)
    while pos < end:
        if pos + 4 > end:
            raise ValueError(f"header field length cut short {where}")
        (n,) = _U32.unpack_from(data, pos)
        pos += 4
        if n > end - pos:
            raise ValueError(f"header field overruns its header {where}")
        field = bytes(data[pos : pos + n])
        pos += n
        name, sep, value = field.partition(b"=")
        if not sep:
            raise ValueError(f"header field without '=' {where}")
        fields[name.decode("ascii", "replace")] = value
    return fields


def _u32(fields: dict[str, bytes], key: str, where: str) -> int:
    value = fields.get(key)
    if value is None or len(value) != 4:
        raise ValueError(f"record without a 4-byte {key!r} field {where}")
    return _U32.unpack(value)[0]


def _time_ns(value: bytes | None, where: str) -> int:
    if value is None or len(value) != 8:
        raise ValueError(f"message record without an 8-byte time {where}")
    sec, nsec = struct.unpack("<II", value)
    return sec * 1_000_000_000 + nsec


def _connection(fields: dict[str, bytes], data: bytes | memoryview, where: str) -> Ros1Connection:
    conn = _u32(fields, "conn", where)
    inner = _parse_header(data, where)
    topic = (fields.get("topic") or inner.get("topic") or b"").decode("utf-8", "replace")
    msgtype = inner.get("type", b"").decode("utf-8", "replace")
    if not topic or not msgtype:
        raise ValueError(f"connection record without topic or type {where}")
    return Ros1Connection(
        conn,
        topic,
        msgtype,
        inner.get("md5sum", b"").decode("ascii", "replace"),
        inner.get("message_definition", b"").decode("utf-8", "replace"),
    )


def _decompress(kind: bytes, data: bytes, size: int, where: str) -> bytes:
    if kind == b"none":
        out = data
    elif kind == b"bz2":
        out = bz2.decompress(data)
    elif kind == b"lz4":
        from lz4.frame import decompress  # a dependency of rosbags

        out = decompress(data)
    else:
        raise ValueError(f"chunk with unknown compression {kind!r} {where}")
    if len(out) != size:
        raise ValueError(f"chunk holds {len(out)} bytes, header says {size} {where}")
    return out


class Ros1ChunkScan:
    """Index-free reader of one ROS 1 bag; every `messages()` call re-reads the file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.connections: dict[int, Ros1Connection] = {}
        self.counts: dict[int, int] = {}
        self.report = ScanReport()
        for item in self._walk(None):
            if isinstance(item, Ros1Connection):
                self.connections.setdefault(item.id, item)
            else:
                self.counts[item[0]] = self.counts.get(item[0], 0) + 1
                self.report.messages += 1
        if not self.connections:
            raise InputError(f"{path}: ROS 1 bag holds no connection records")

    def messages(self, conn_ids: Collection[int]) -> Iterator[tuple[int, int, bytes]]:
        """(connection id, bag time ns, raw payload) of the chosen connections, in file order."""
        wanted = set(conn_ids)
        for item in self._walk(wanted):
            if not isinstance(item, Ros1Connection):
                yield item

    def _walk(self, wanted: set[int] | None) -> Iterator[Ros1Connection | tuple[int, int, bytes]]:
        try:
            fh = open(self.path, "rb")
        except OSError as exc:
            raise InputError(f"{self.path}: cannot open ({exc.strerror or exc})") from None
        with fh:
            if fh.read(len(MAGIC)) != MAGIC:
                raise InputError(f"{self.path}: not a ROS 1 bag v2.0 (bad magic)")
            try:
                yield from self._records(fh, wanted)
            except ValueError as exc:
                raise InputError(f"{self.path}: ROS 1 bag damaged beyond repair: {exc}") from None

    def _records(
        self, fh: BinaryIO, wanted: set[int] | None
    ) -> Iterator[Ros1Connection | tuple[int, int, bytes]]:
        count_report = wanted is None
        while True:
            offset = fh.tell()
            where = f"at byte {offset}"
            raw = fh.read(4)
            if not raw:
                return
            if len(raw) < 4:
                raise ValueError(f"record cut short {where}")
            (hlen,) = _U32.unpack(raw)
            if hlen > _MAX_HEADER:
                raise ValueError(f"record header length {hlen} is absurd {where}")
            header = fh.read(hlen)
            if len(header) < hlen:
                raise ValueError(f"record header cut short {where}")
            fields = _parse_header(header, where)
            op = fields.get("op")
            if op is None or len(op) != 1:
                raise ValueError(f"record without an op code {where}")
            raw = fh.read(4)
            if len(raw) < 4:
                raise ValueError(f"record data length cut short {where}")
            (dlen,) = _U32.unpack(raw)
            opcode = op[0]
            if opcode == OP_INDEX_DATA:
                ver = _u32(fields, "ver", where)
                if ver == 1:
                    true_len = 12 * _u32(fields, "count", where)
                    if true_len != dlen and count_report:
                        self.report.fixed_index_records += 1
                    dlen = true_len
                self._skip(fh, dlen, where)
            elif opcode == OP_CHUNK:
                data = fh.read(dlen)
                if len(data) < dlen:
                    raise ValueError(f"chunk cut short {where}")
                compression = fields.get("compression", b"none")
                size = _u32(fields, "size", where)
                try:
                    plain = _decompress(compression, data, size, where)
                except (OSError, EOFError, RuntimeError) as exc:
                    raise ValueError(f"chunk does not decompress ({exc}) {where}") from None
                if count_report:
                    self.report.chunks += 1
                yield from self._chunk(memoryview(plain), offset, wanted)
            elif opcode == OP_CONNECTION:
                data = fh.read(dlen)
                if len(data) < dlen:
                    raise ValueError(f"connection record cut short {where}")
                yield _connection(fields, data, where)
            elif opcode == OP_MSG_DATA:  # outside any chunk: legal, though rosbag never writes it
                data = fh.read(dlen)
                if len(data) < dlen:
                    raise ValueError(f"message record cut short {where}")
                conn = _u32(fields, "conn", where)
                if wanted is None or conn in wanted:
                    yield conn, _time_ns(fields.get("time"), where), data
            elif opcode in (OP_BAG_HEADER, OP_CHUNK_INFO):
                self._skip(fh, dlen, where)
            else:
                raise ValueError(f"unknown record op 0x{opcode:02x} {where}")

    @staticmethod
    def _skip(fh: BinaryIO, n: int, where: str) -> None:
        start = fh.tell()
        fh.seek(n, 1)
        end = fh.seek(0, 2)
        if start + n > end:
            raise ValueError(f"record data cut short {where}")
        fh.seek(start + n)

    def _chunk(
        self, buf: memoryview, chunk_offset: int, wanted: set[int] | None
    ) -> Iterator[Ros1Connection | tuple[int, int, bytes]]:
        pos, end = 0, len(buf)
        while pos < end:
            where = f"at byte {pos} of the chunk at byte {chunk_offset}"
            if pos + 4 > end:
                raise ValueError(f"chunk record cut short {where}")
            (hlen,) = _U32.unpack_from(buf, pos)
            if hlen > end - pos - 8:
                raise ValueError(f"chunk record header overruns the chunk {where}")
            fields = _parse_header(buf[pos + 4 : pos + 4 + hlen], where)
            pos += 4 + hlen
            (dlen,) = _U32.unpack_from(buf, pos)
            pos += 4
            if dlen > end - pos:
                raise ValueError(f"chunk record data overruns the chunk {where}")
            data = buf[pos : pos + dlen]
            pos += dlen
            op = fields.get("op")
            if op == bytes([OP_MSG_DATA]):
                conn = _u32(fields, "conn", where)
                if wanted is None or conn in wanted:
                    yield conn, _time_ns(fields.get("time"), where), bytes(data)
            elif op == bytes([OP_CONNECTION]):
                yield _connection(fields, data, where)
            else:
                raise ValueError(f"unexpected record op {op!r} inside a chunk {where}")
