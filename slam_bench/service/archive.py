"""A job's results folder as a .tar.gz, produced while it is sent (never built on disk first).

Each member is a tar header (tarfile.TarInfo.tobuf) and the file's bytes in 64 KiB chunks,
all through one zlib stream in gzip format, so memory stays at a chunk whatever the folder's
size. A file is sent at the size it had when its header was written (a file still growing is
cut there, one that shrank is padded), as tar requires. Symlinks and anything that is not a
plain file are left out: a results folder holds none, and one planted there must not leak what
it points at.
"""

from __future__ import annotations

import os
import stat
import tarfile
import zlib
from collections.abc import Iterator
from pathlib import Path

__all__ = ["stream_tar_gz"]

CHUNK = 1 << 16
BLOCK = tarfile.BLOCKSIZE
SKIP = (".orchestrate.lock",)


def stream_tar_gz(folder: Path, arcname: str) -> Iterator[bytes]:
    gz = zlib.compressobj(6, zlib.DEFLATED, 31)  # wbits 31: gzip header and trailer
    for path, name in _files(folder, arcname):
        try:
            st = os.lstat(path)
            fh = open(path, "rb")
        except OSError:
            continue
        with fh:
            info = tarfile.TarInfo(name)
            info.size, info.mtime, info.mode = st.st_size, int(st.st_mtime), 0o644
            yield gz.compress(info.tobuf(tarfile.GNU_FORMAT))
            left = st.st_size
            while left > 0:
                data = fh.read(min(CHUNK, left)) or b"\0" * min(CHUNK, left)
                left -= len(data)
                yield gz.compress(data)
            pad = (-st.st_size) % BLOCK
            if pad:
                yield gz.compress(b"\0" * pad)
    yield gz.compress(b"\0" * (2 * BLOCK)) + gz.flush()


def _files(folder: Path, arcname: str) -> Iterator[tuple[Path, str]]:
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        base = Path(dirpath)
        dirnames[:] = sorted(d for d in dirnames if not (base / d).is_symlink())
        rel = base.relative_to(folder)
        for name in sorted(filenames):
            path = base / name
            try:
                regular = stat.S_ISREG(os.lstat(path).st_mode)
            except OSError:
                continue
            if regular and name not in SKIP:
                yield path, f"{arcname}/{(rel / name).as_posix()}"
