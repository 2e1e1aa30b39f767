"""The results download: a streamed tar.gz that holds every plain file and nothing a symlink
points at."""

from __future__ import annotations

import io
import tarfile
from pathlib import Path

from slam_bench.service.archive import stream_tar_gz


def test_stream_is_a_tar_gz_of_the_plain_files_only(tmp_path: Path) -> None:
    root = tmp_path / "results"
    (root / "s" / "a" / "run-1").mkdir(parents=True)
    (root / "results.json").write_text("{}")
    big = bytes(range(256)) * 1000  # several chunks
    (root / "s" / "a" / "run-1" / "map.pgm").write_bytes(big)
    (root / ".orchestrate.lock").write_text("123")
    (root / "secret").symlink_to(tmp_path / "outside.txt")
    (tmp_path / "outside.txt").write_text("not yours")
    (root / "linked-dir").symlink_to(tmp_path, target_is_directory=True)
    chunks = list(stream_tar_gz(root, "job-1-results"))
    assert len(chunks) > 2
    with tarfile.open(fileobj=io.BytesIO(b"".join(chunks)), mode="r:gz") as tar:
        names = tar.getnames()
        assert sorted(names) == ["job-1-results/results.json", "job-1-results/s/a/run-1/map.pgm"]
        member = tar.extractfile("job-1-results/s/a/run-1/map.pgm")
        assert member is not None and member.read() == big
