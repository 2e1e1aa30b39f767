"""SHA-256 of input files, streamed, so a multi-gigabyte bag is hashed in constant memory.

The digests go into Sequence.meta.sources: a result can then name exactly which bytes it
was computed from.
"""
from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

from slam_bench.core.types import SourceFile
from slam_bench.errors import InputError

_BLOCK = 1 << 20


def sha256_file(path: Path | str) -> str:
    """Hex SHA-256 of one file, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            while block := fh.read(_BLOCK):
                digest.update(block)
    except OSError as exc:
        raise InputError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    return digest.hexdigest()


def source_files(paths: Iterable[Path | str]) -> list[SourceFile]:
    """SourceFile records for every regular file given; a directory counts as all its files."""
    out: list[SourceFile] = []
    for p in paths:
        p = Path(p)
        files = sorted(x for x in p.rglob("*") if x.is_file()) if p.is_dir() else [p]
        out.extend(SourceFile(str(f), sha256_file(f)) for f in files)
    return out
