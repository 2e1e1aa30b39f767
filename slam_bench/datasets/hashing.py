"""SHA-256 of input files, streamed, so a multi-gigabyte bag is hashed in constant memory.

The digests go into Sequence.meta.sources: a result can then name exactly which bytes it
was computed from.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

from slam_bench.core.types import SourceFile
from slam_bench.errors import InputError

_BLOCK = 1 << 20


# (resolved path, size, mtime_ns) -> digest. The orchestrator opens every input several times
# (generation, preparation, each run's laser pose); a multi-gigabyte bag is read once per
# process, and a file that changed (other size or mtime) is hashed again.
_DIGESTS: dict[tuple[str, int, int], str] = {}


def sha256_file(path: Path | str) -> str:
    """Hex SHA-256 of one file, read in 1 MiB blocks."""
    try:
        st = os.stat(path)
        key = (os.path.realpath(path), st.st_size, st.st_mtime_ns)
        if key in _DIGESTS:
            return _DIGESTS[key]
        digest = hashlib.sha256()
        with open(path, "rb") as fh:
            while block := fh.read(_BLOCK):
                digest.update(block)
    except OSError as exc:
        raise InputError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    _DIGESTS[key] = digest.hexdigest()
    return _DIGESTS[key]


def source_files(paths: Iterable[Path | str]) -> list[SourceFile]:
    """SourceFile records for every regular file given; a directory counts as all its files."""
    out: list[SourceFile] = []
    for p in paths:
        p = Path(p)
        files = sorted(x for x in p.rglob("*") if x.is_file()) if p.is_dir() else [p]
        out.extend(SourceFile(str(f), sha256_file(f)) for f in files)
    return out
