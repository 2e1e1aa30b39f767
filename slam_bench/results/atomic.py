"""Crash-safe writes: a result file is either absent or complete, never half-written.

Two things a plain `tempfile` write gets wrong, both fixed here:
* Permissions. mkstemp creates 0600 whatever the umask, so a shared report could not be read
  by anyone else; each file gets 0666 & ~umask, what open() would have given it.
* JSON. Python writes NaN and Infinity as bare tokens, which strict parsers (browsers'
  JSON.parse, jq, most languages) reject. A non-finite number is written as null and its
  place named under NON_FINITE_KEY, so a reader can tell "not finite" from "not computed".
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

NON_FINITE_KEY = "null_because_not_finite"  # JSON has no NaN/inf: these places held one


def current_umask() -> int:
    """The process umask, read without changing it (os.umask(0) would race other threads
    creating files in that instant); /proc has it since Linux 4.7."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # fallback where /proc is absent: set and restore at once
    os.umask(mask)
    return mask


def ensure_dir(path: Path | str, what: str = "output folder") -> Path:
    """Create `path` if needed and prove it takes a file, or raise ConfigError in one line
    (a file in its place, a file above it, a read-only or full file system)."""
    from slam_bench.errors import ConfigError

    path = Path(path)
    existing = next(p for p in (path, *path.parents) if p.exists() or p.is_symlink())
    if not existing.is_dir():
        where = "is a file" if existing == path else f"is under a file ({existing})"
        raise ConfigError(f"{path}: {what} {where}")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ConfigError(f"{path}: {what} is not writable ({exc.strerror or exc})") from None
    return path


def write_bytes(path: Path, data: bytes, mode: int | None = None, *, durable: bool = True) -> None:
    """`mode` None: what open() would give (0666 less the umask); else exactly `mode` (0600
    for a file only its owner may read: mkstemp creates it so, it is never wider).
    durable=False skips the fsync: still never half written (rename), but possibly lost in a
    power cut; for state files rewritten several times a second (a node's progress), where an
    fsync each costs more than the write. Those are written into a folder made when the run
    started, which is not created here: one deleted under the run (with its output folder) is
    not recreated, the write fails instead."""
    path = Path(path)
    if durable:
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~current_umask() if mode is None else mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text(path: Path, text: str, durable: bool = True) -> None:
    write_bytes(path, text.encode("utf-8"), durable=durable)


def write_json(path: Path, obj: Any, durable: bool = True) -> None:
    """Strict JSON (no NaN/Infinity tokens); see the module docstring for non-finite values."""
    clean, replaced = finite_or_null(obj)
    if replaced and isinstance(clean, dict):
        clean[NON_FINITE_KEY] = sorted(set(clean.get(NON_FINITE_KEY, [])) | set(replaced))
    text = json.dumps(clean, indent=2, sort_keys=False, default=_jsonable, allow_nan=False)
    write_text(path, text + "\n", durable)


def finite_or_null(obj: Any, where: str = "") -> tuple[Any, list[str]]:
    """A copy of `obj` with every NaN/inf float (numpy's too) replaced by None, and the
    dotted places replaced ("ate.max", "cpu_percent[3][1]")."""
    replaced: list[str] = []
    return _clean(obj, where, replaced), replaced


def _clean(obj: Any, where: str, replaced: list[str]) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v, f"{where}.{k}" if where else str(k), replaced) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v, f"{where}[{i}]", replaced) for i, v in enumerate(obj)]
    if type(obj).__module__ == "numpy":
        obj = _jsonable(obj)
        if isinstance(obj, list):
            return _clean(obj, where, replaced)
    if isinstance(obj, float) and not math.isfinite(obj):
        replaced.append(where or "(value)")
        return None
    return obj


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
