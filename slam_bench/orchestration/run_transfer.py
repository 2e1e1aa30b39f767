"""Run folders from Dask workers that share no filesystem with the orchestrator.

A worker that cannot see the output folder runs in a temporary folder of its own, packs the
run folder (tar.gz) into its task result, and the orchestrator unpacks it where the run belongs.
Whether a worker sees the output folder is tested, not assumed from the path existing: the
orchestrator leaves a marker file with a random token in the output folder, and only a worker
that reads the same token there writes in place (the same path on another host may be a
different, local folder whose results the orchestrator would never see).
"""

from __future__ import annotations

import io
import shutil
import tarfile
import tempfile
import uuid
from pathlib import Path, PurePosixPath

MARKER_PREFIX = ".dask-share-"


def write_share_marker(root: Path) -> tuple[str, str]:
    """(marker file name, token) in `root`, for workers to test that they see this folder."""
    name, token = f"{MARKER_PREFIX}{uuid.uuid4().hex}", uuid.uuid4().hex
    (Path(root) / name).write_text(token)
    return name, token


def remove_share_marker(root: Path, name: str) -> None:
    (Path(root) / name).unlink(missing_ok=True)


def sees_folder(root: Path, marker: str, token: str) -> bool:
    """True where `root` is the orchestrator's output folder itself (shared filesystem)."""
    try:
        return (Path(root) / marker).read_text() == token
    except OSError:
        return False


def pack_run(run_dir: Path) -> bytes:
    """The run folder's files as tar.gz bytes, paths relative to the folder."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz", compresslevel=6) as tar:
        for path in sorted(Path(run_dir).rglob("*")):
            if path.is_file() or path.is_dir():
                tar.add(path, arcname=path.relative_to(run_dir).as_posix(), recursive=False)
    return buf.getvalue()


def unpack_run(archive: bytes, run_dir: Path) -> None:
    """Put a packed run folder at `run_dir`, replacing what an earlier attempt left there.

    Unpacked next to it first and renamed into place, so a failure (a full disk, a bad
    archive) leaves either the old folder or the new one, never half of it. Only plain files
    and folders below run_dir are accepted."""
    run_dir = Path(run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    incoming = Path(tempfile.mkdtemp(prefix=f".{run_dir.name}.incoming-", dir=run_dir.parent))
    try:
        with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
            members = tar.getmembers()
            for m in members:
                parts = PurePosixPath(m.name).parts
                if m.name.startswith("/") or ".." in parts or not (m.isfile() or m.isdir()):
                    raise ValueError(f"run archive for {run_dir}: refusing member {m.name!r}")
            for m in members:
                target = incoming / m.name
                if m.isdir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                src = tar.extractfile(m)
                assert src is not None
                with src, open(target, "wb") as dst:
                    shutil.copyfileobj(src, dst)
        incoming.chmod(0o755)
        old = None
        if run_dir.exists():
            old = run_dir.with_name(f".{run_dir.name}.old-{uuid.uuid4().hex[:8]}")
            run_dir.rename(old)
        try:
            incoming.rename(run_dir)
        except BaseException:
            if old is not None:
                old.rename(run_dir)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(incoming, ignore_errors=True)
        raise
