"""Uploaded sequences: streamed to disk under a size limit, then checked by slam_bench's readers.

The request body is parsed as it arrives (python-multipart's streaming parser), each file part
written straight into a staging folder under DIR/uploads/.incoming, so nothing is held in memory
and nothing lands in the system temp dir. The limit is enforced on the bytes that arrive, not on
what the client announces. The format is decided by content (datasets.open.sniff), never by the
file name: a log part that is no laser log may be an archive (tar, tar.gz or zip) of a ROS 2
bag folder, unpacked member by member with every member checked (no absolute names, no `..`,
no symlinks, hard links or devices). Only a sequence the readers can read through is accepted;
it then moves into DIR/uploads/<user>/<name>/ as a dataset folder (log, reference.tum,
relations.relations).
"""

from __future__ import annotations

import shutil
import stat
import tarfile
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import IO, Any

from python_multipart.exceptions import FormParserError
from python_multipart.multipart import MultipartParser, parse_options_header

from slam_bench.datasets.open import sniff
from slam_bench.datasets.relations import read_relations
from slam_bench.datasets.tum import read_tum
from slam_bench.errors import InputError, SlamBenchError
from slam_bench.service.library import UPLOADS, Catalog, SequenceInfo, describe
from slam_bench.service.paths import NAME_RE, PathRefused, check_name, contained

__all__ = [
    "UploadRefused",
    "BadForm",
    "TooLarge",
    "Staged",
    "StreamingForm",
    "accept_upload",
    "check_free_space",
    "clear_staging",
]

INCOMING = ".incoming"
FILE_PARTS = ("log", "reference", "relations")
TEXT_PARTS = ("name", "csrf_token")
MAX_TEXT = 4096
LOG_SUFFIX = {"ros1bag": ".bag", "carmen": ".log"}


class UploadRefused(InputError):
    """The upload is not accepted (422): the message says why, in one line."""


class BadForm(UploadRefused):
    """400: the body is no multipart/form-data request that parses."""


class TooLarge(UploadRefused):
    """413: more bytes than the configured upload limit."""


class DiskFull(UploadRefused):
    """507: accepting it would leave less free space than configured."""


def check_free_space(folder: Path, incoming: int, min_free: int) -> None:
    free = shutil.disk_usage(folder).free
    if free - incoming < min_free:
        raise DiskFull(
            f"not enough free disk: {free / 2**20:.0f} MiB free, the upload needs"
            f" {incoming / 2**20:.0f} MiB and {min_free / 2**20:.0f} MiB must stay"
            " free"
        )


@dataclass
class Staged:
    folder: Path
    files: dict[str, Path] = field(default_factory=dict)
    fields: dict[str, str] = field(default_factory=dict)


class StreamingForm:
    """Feeds the request body to the multipart parser; file parts go to `folder`."""

    def __init__(self, content_type: str, folder: Path, limit: int) -> None:
        ctype, params = parse_options_header(content_type)
        if ctype != b"multipart/form-data" or b"boundary" not in params:
            raise BadForm("an upload is a multipart/form-data request (with a boundary)")
        self.staged = Staged(folder)
        self.limit = limit
        self.received = 0
        self._header_field = b""
        self._header_value = b""
        self._headers: dict[bytes, bytes] = {}
        self._part: str | None = None
        self._file: IO[bytes] | None = None
        self._text = bytearray()
        self._error: SlamBenchError | None = None
        callbacks: Any = {
            "on_part_begin": self._part_begin,
            "on_part_data": self._part_data,
            "on_part_end": self._part_end,
            "on_header_field": self._on_header_field,
            "on_header_value": self._on_header_value,
            "on_header_end": self._header_end,
            "on_headers_finished": self._headers_finished,
        }
        try:
            self._parser = MultipartParser(params[b"boundary"], callbacks)
        except FormParserError as exc:
            raise BadForm(f"the multipart boundary is refused ({_words(exc)})") from None

    def feed(self, chunk: bytes) -> None:
        self.received += len(chunk)
        if self.received > self.limit:
            raise TooLarge(f"upload larger than the limit of {self.limit / 2**20:.0f} MiB")
        try:
            self._parser.write(chunk)
        except FormParserError as exc:
            raise BadForm(f"the multipart body does not parse ({_words(exc)})") from None
        if self._error is not None:
            raise self._error

    def finish(self) -> Staged:
        try:
            self._parser.finalize()
        except FormParserError as exc:
            raise BadForm(f"the multipart body does not parse ({_words(exc)})") from None
        if self._error is not None:
            raise self._error
        self.close()
        return self.staged

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    # --- parser callbacks ------------------------------------------------------------------
    def _part_begin(self) -> None:
        self._headers = {}
        self._part = None
        self._text = bytearray()

    def _on_header_field(self, data: bytes, start: int, end: int) -> None:
        self._header_field += data[start:end]

    def _on_header_value(self, data: bytes, start: int, end: int) -> None:
        self._header_value += data[start:end]

    def _header_end(self) -> None:
        self._headers[self._header_field.lower()] = self._header_value
        self._header_field = b""
        self._header_value = b""

    def _headers_finished(self) -> None:
        _, params = parse_options_header(self._headers.get(b"content-disposition", b""))
        name = params.get(b"name", b"").decode("utf-8", "replace")
        if name in FILE_PARTS:
            if name in self.staged.files:
                self._error = UploadRefused(f"part '{name}' given twice")
                return
            # The client's file name is never used for the path: only our own fixed names.
            path = self.staged.folder / f"part-{name}"
            self.staged.files[name] = path
            self._file = open(path, "wb")
        elif name not in TEXT_PARTS:
            self._error = UploadRefused(
                f"unknown form field '{name}' (expected {', '.join(TEXT_PARTS + FILE_PARTS)})"
            )
            return
        self._part = name

    def _part_data(self, data: bytes, start: int, end: int) -> None:
        if self._error is not None or self._part is None:
            return
        if self._file is not None:
            self._file.write(data[start:end])
        else:
            self._text += data[start:end]
            if len(self._text) > MAX_TEXT:
                self._error = UploadRefused(f"form field '{self._part}' is too long")

    def _part_end(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
        elif self._part is not None and self._error is None:
            self.staged.fields[self._part] = self._text.decode("utf-8", "replace")
        self._part = None


def clear_staging(uploads: Path) -> None:
    """Staging folders of uploads a killed server never finished: nothing else uses them."""
    shutil.rmtree(uploads / INCOMING, ignore_errors=True)


def new_staging(uploads: Path) -> Path:
    folder = uploads / INCOMING / uuid.uuid4().hex
    folder.mkdir(parents=True)
    return folder


def accept_upload(staged: Staged, user: str, catalog: Catalog, limit: int) -> SequenceInfo:
    """Check what was streamed and move it into the user's uploads; UploadRefused if not."""
    name = staged.fields.get("name", "").strip()
    try:
        check_name(name, "sequence name")
    except PathRefused as exc:
        raise UploadRefused(str(exc)) from None
    log = staged.files.get("log")
    if log is None or log.stat().st_size == 0:
        raise UploadRefused("no sequence file in the upload (form field 'log')")
    dataset = staged.folder / "dataset"
    dataset.mkdir()
    _place_log(log, dataset, limit)
    for part, target in (("reference", "reference.tum"), ("relations", "relations.relations")):
        src = staged.files.get(part)
        if src is None or src.stat().st_size == 0:
            continue
        dst = dataset / target
        src.rename(dst)
        try:
            (read_tum if part == "reference" else read_relations)(dst)
        except (SlamBenchError, ValueError, OSError) as exc:
            raise UploadRefused(f"{part}: not readable: {_one_line(exc, dst, part)}") from None
    info = describe(dataset, f"{UPLOADS}/{name}", name)
    if info.error:
        reason = info.error.replace(str(dataset), name)
        raise UploadRefused(f"{name}: not a readable sequence: {reason}")
    if not info.scans:
        raise UploadRefused(f"{name}: the sequence holds no laser scans")
    stored = contained(catalog.user_dir(user), name, "sequence name")
    stored.parent.mkdir(parents=True, exist_ok=True)
    if stored.exists():
        raise UploadRefused(f"you already have an upload named '{name}'")
    dataset.rename(stored)
    catalog.remember(stored, info)
    return info


def _words(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:200]


def _one_line(exc: BaseException, path: Path, label: str) -> str:
    return " ".join(str(exc).replace(str(path), label).split())


def _place_log(log: Path, dataset: Path, limit: int) -> None:
    """The laser log by content: a log file, or an archive holding a ROS 2 bag folder."""
    try:
        kind = sniff(log)
    except SlamBenchError as exc:
        raise UploadRefused(f"log: {_one_line(exc, log, 'log')}") from None
    if kind is not None:
        suffix = kind.storage_suffix or LOG_SUFFIX.get(kind.kind, "")
        log.rename(dataset / f"log{suffix}")
        return
    bag = dataset / "bag"
    if tarfile.is_tarfile(log):
        _untar(log, bag, limit)
    elif zipfile.is_zipfile(log):
        _unzip(log, bag, limit)
    else:
        raise UploadRefused(
            "log: not a ROS 1 bag, ROS 2 bag (sqlite3, MCAP), CARMEN log or an"
            " archive of a ROS 2 bag folder (the content was checked, not the"
            " file name)"
        )
    log.unlink()
    _flatten(bag)


def _member_path(root: Path, name: str) -> Path:
    pure = PurePosixPath(name)
    parts = [p for p in pure.parts if p not in ("", ".")]
    if pure.is_absolute() or not parts or any(p == ".." or not NAME_RE.fullmatch(p) for p in parts):
        raise UploadRefused(f"archive member {name!r} refused (absolute, '..' or not a plain name)")
    return root.joinpath(*parts)


def _untar(path: Path, root: Path, limit: int) -> None:
    total = 0
    try:
        with tarfile.open(path, "r:*") as tar:
            for m in tar:
                target = _member_path(root, m.name)
                if m.isdir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                if not m.isreg():
                    raise UploadRefused(
                        f"archive member {m.name!r} refused: only files and"
                        " folders (no symlinks, hard links or devices)"
                    )
                total += m.size
                if total > limit:
                    raise TooLarge("archive unpacks beyond the upload limit")
                src = tar.extractfile(m)
                assert src is not None
                _copy_new(src, target)
    except (tarfile.TarError, EOFError, OSError) as exc:
        raise UploadRefused(f"log: archive is damaged ({exc})") from None


def _unzip(path: Path, root: Path, limit: int) -> None:
    total = 0
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                target = _member_path(root, info.filename)
                mode = info.external_attr >> 16
                if info.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                if mode and not stat.S_ISREG(mode):
                    raise UploadRefused(
                        f"archive member {info.filename!r} refused: only files"
                        " and folders (no symlinks or devices)"
                    )
                total += info.file_size
                if total > limit:
                    raise TooLarge("archive unpacks beyond the upload limit")
                with zf.open(info) as src:
                    _copy_new(src, target)
    except (zipfile.BadZipFile, EOFError, OSError, NotImplementedError) as exc:
        raise UploadRefused(f"log: archive is damaged ({exc})") from None


def _copy_new(src: IO[bytes], target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "xb") as dst:  # x: a member repeated in the archive is refused
        shutil.copyfileobj(src, dst, 1 << 20)


def _flatten(bag: Path) -> None:
    """bag/<one folder>/metadata.yaml -> bag/metadata.yaml (archives usually hold the folder)."""
    if not bag.is_dir():
        raise UploadRefused("log: the archive is empty")
    entries = list(bag.iterdir())
    if len(entries) == 1 and entries[0].is_dir() and not (bag / "metadata.yaml").exists():
        inner = entries[0]
        tmp = bag.with_name("bag-inner")
        inner.rename(tmp)
        bag.rmdir()
        tmp.rename(bag)
    if not (bag / "metadata.yaml").is_file():
        raise UploadRefused("log: the archive holds no ROS 2 bag folder (no metadata.yaml)")
