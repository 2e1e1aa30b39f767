"""Run folders sent back by Dask workers without the output folder: packing, unpacking into
place (replacing an earlier attempt, never leaving half a folder), refusing archives that
would write outside the run folder, and the share marker that tells a worker where it is."""

from __future__ import annotations

import io
import tarfile
from pathlib import Path

import pytest

from slam_bench.orchestration.run_transfer import (
    pack_run,
    remove_share_marker,
    sees_folder,
    unpack_run,
    write_share_marker,
)


def _run_folder(path: Path) -> Path:
    (path / "maps").mkdir(parents=True)
    (path / "run.json").write_text('{"status": "ok"}')
    (path / "maps" / "map_0001.pgm").write_bytes(b"P5\n2 1\n255\n\x00\xff")
    return path


def test_round_trip_replaces_an_earlier_attempt(tmp_path: Path) -> None:
    archive = pack_run(_run_folder(tmp_path / "worker" / "run-1"))
    target = tmp_path / "out" / "seq" / "alg" / "run-1"
    target.mkdir(parents=True)
    (target / "stale.txt").write_text("from the failed attempt")
    unpack_run(archive, target)
    assert sorted(p.relative_to(target).as_posix() for p in target.rglob("*")) == [
        "maps",
        "maps/map_0001.pgm",
        "run.json",
    ]
    assert (target / "maps" / "map_0001.pgm").read_bytes() == b"P5\n2 1\n255\n\x00\xff"
    assert [p.name for p in target.parent.iterdir()] == ["run-1"]  # no temp folders left


@pytest.mark.parametrize("name", ["../escape.txt", "/etc/evil", "maps/../../x"])
def test_archives_writing_outside_the_run_folder_are_refused(tmp_path: Path, name: str) -> None:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        data = b"x"
        info = tarfile.TarInfo(name)
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))
    target = _run_folder(tmp_path / "out" / "run-1")
    with pytest.raises(ValueError, match="refusing member"):
        unpack_run(buf.getvalue(), target)
    assert (target / "run.json").read_text() == '{"status": "ok"}'  # the old folder stays
    assert not (tmp_path / "escape.txt").exists()
    assert [p.name for p in target.parent.iterdir()] == ["run-1"]


def test_links_are_refused(tmp_path: Path) -> None:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        info = tarfile.TarInfo("run.json")
        info.type, info.linkname = tarfile.SYMTYPE, "/etc/passwd"
        tar.addfile(info)
    with pytest.raises(ValueError, match="refusing member"):
        unpack_run(buf.getvalue(), tmp_path / "run-1")


def test_share_marker_is_seen_only_with_its_token(tmp_path: Path) -> None:
    name, token = write_share_marker(tmp_path)
    assert sees_folder(tmp_path, name, token)
    assert not sees_folder(tmp_path, name, "another token")
    assert not sees_folder(tmp_path / "missing", name, token)
    remove_share_marker(tmp_path, name)
    assert not sees_folder(tmp_path, name, token)
