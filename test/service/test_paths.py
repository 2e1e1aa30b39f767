"""Names from clients: plain names only, inside their root, through no symlink."""

from __future__ import annotations

from pathlib import Path

import pytest

from slam_bench.service.paths import PathRefused, check_name, contained


@pytest.mark.parametrize(
    "bad",
    [
        "..",
        "../a",
        "a/../../b",
        "/etc/passwd",
        "a/.hidden",
        "",
        "a\x00b",
        "\\\\server\\share",
        "a//..//b",
    ],
)
def test_contained_refuses_traversal(tmp_path: Path, bad: str) -> None:
    with pytest.raises(PathRefused):
        contained(tmp_path, bad)


def test_contained_refuses_a_symlink_anywhere_on_the_way(tmp_path: Path) -> None:
    (tmp_path / "real").mkdir()
    (tmp_path / "real" / "f.txt").write_text("x")
    (tmp_path / "link").symlink_to(tmp_path / "real")
    assert contained(tmp_path, "real/f.txt") == tmp_path.resolve() / "real" / "f.txt"
    assert contained(tmp_path, "real/not-yet") == tmp_path.resolve() / "real" / "not-yet"
    with pytest.raises(PathRefused, match="symlink"):
        contained(tmp_path, "link/f.txt")


@pytest.mark.parametrize("bad", ["..", "a..b", "a/b", ".x", "-x", "x" * 200, "é"])
def test_check_name(bad: str) -> None:
    with pytest.raises(PathRefused):
        check_name(bad)
    assert check_name("intel-2003.log") == "intel-2003.log"
