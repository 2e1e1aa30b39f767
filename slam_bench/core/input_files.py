"""What kind of file a user's path names, checked BEFORE it is opened.

Opening a FIFO for reading blocks until a writer appears (forever, if none does), and a device
or socket is never a dataset; so every reader asks here first and refuses anything that is not
a regular file (or, where a folder is meant, a directory), in one line naming the path.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from slam_bench.errors import InputError, SlamBenchError

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def file_kind(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "a directory" if stat.S_ISDIR(mode) else "not a regular file"


def check_input(
    path: Path | str,
    what: str,
    *,
    allow_dir: bool = False,
    error: type[SlamBenchError] = InputError,
) -> Path:
    """`path` if it is a regular file (or a directory, with allow_dir); else `error`."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode  # follows symlinks: a link to a FIFO is a FIFO
    except FileNotFoundError:
        raise error(f"{path}: {what} does not exist") from None
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if stat.S_ISREG(mode) or (allow_dir and stat.S_ISDIR(mode)):
        return path
    raise error(
        f"{path}: {what} is {file_kind(mode)}, not a "
        f"{'file or folder' if allow_dir else 'regular file'}"
    )
