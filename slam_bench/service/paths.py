"""No path traversal: every name a client sends is checked here before it touches the disk.

A client names things (an upload, a library sequence, a file of a report) by relative names.
Each component must be a plain name (no `..`, no absolute path, no NUL or control character,
not hidden), and the path it leads to must stay inside its root with no symlink anywhere on the
way: a symlink in the library or a results folder could point anywhere on the machine.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path, PurePosixPath

from slam_bench.errors import InputError

__all__ = ["NAME_RE", "PathRefused", "check_name", "contained", "has_symlink_inside"]

NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,127}")


class PathRefused(InputError):
    """A name or path a client sent that leads outside where it may go."""


def check_name(name: str, what: str = "name") -> str:
    """A single path component: letters, digits, `_ - .`, starting with a letter or digit."""
    if not isinstance(name, str) or not NAME_RE.fullmatch(name) or ".." in name:
        raise PathRefused(
            f"{what} {name!r} refused: use letters, digits, '_', '-' or '.',"
            " starting with a letter or digit (no '..', no '/')"
        )
    return name


def contained(root: Path, relative: str, what: str = "path") -> Path:
    """root/relative, refused unless every component is a plain name and nothing on the way
    (root itself excluded) is a symlink. The target need not exist."""
    if not isinstance(relative, str) or not relative or "\x00" in relative:
        raise PathRefused(f"{what} {relative!r} refused: empty or not text")
    pure = PurePosixPath(relative)
    if pure.is_absolute() or relative.startswith("\\"):
        raise PathRefused(f"{what} {relative!r} refused: absolute paths are not allowed")
    parts = [p for p in pure.parts if p != "."]
    if not parts:
        raise PathRefused(f"{what} {relative!r} refused: names nothing")
    for part in parts:
        if part == ".." or not NAME_RE.fullmatch(part) or ".." in part:
            raise PathRefused(
                f"{what} {relative!r} refused: component {part!r} is not a plain"
                " name (no '..', no hidden names)"
            )
    root = Path(root).resolve()
    path = root
    for part in parts:
        path = path / part
        try:
            mode = os.lstat(path).st_mode
        except FileNotFoundError:
            continue  # the rest does not exist yet: nothing there to follow
        except OSError as exc:
            raise PathRefused(f"{what} {relative!r}: cannot inspect ({exc.strerror})") from None
        if stat.S_ISLNK(mode):
            raise PathRefused(f"{what} {relative!r} refused: it goes through a symlink")
    return path


def has_symlink_inside(folder: Path) -> Path | None:
    """The first symlink anywhere under `folder`, or None."""
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            if p.is_symlink():
                return p
    return None
