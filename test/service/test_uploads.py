"""Uploads arriving as archives: a ROS 2 bag folder in a tar.gz or zip is unpacked member by
member, and a member that could land outside the staging folder, or is not a plain file or
folder, refuses the whole upload (issue 14 item 4: no path traversal)."""

from __future__ import annotations

import io
import tarfile
import zipfile
from pathlib import Path

import pytest
from service_fixture import carmen_log, client_for, make_data, token_for, upload

from slam_bench.datasets.convert import convert_to_mcap
from slam_bench.datasets.open import open_sequence


@pytest.fixture
def data(tmp_path: Path) -> Path:
    return make_data(tmp_path)


def _tar(members: list[tarfile.TarInfo], payload: bytes = b"x") -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for m in members:
            if m.isreg():
                m.size = len(payload)
                tar.addfile(m, io.BytesIO(payload))
            else:
                tar.addfile(m)
    return buf.getvalue()


def _member(name: str, kind: bytes = tarfile.REGTYPE, link: str = "") -> tarfile.TarInfo:
    m = tarfile.TarInfo(name)
    m.type, m.linkname = kind, link
    return m


def test_a_ros2_bag_folder_in_a_tar_gz_or_zip_is_accepted(data: Path, tmp_path: Path) -> None:
    bag = tmp_path / "drive_bag"
    convert_to_mcap(open_sequence(carmen_log(tmp_path / "drive.log")), bag)
    assert (bag / "metadata.yaml").is_file()
    tgz = io.BytesIO()
    with tarfile.open(fileobj=tgz, mode="w:gz") as tar:
        tar.add(bag, arcname="drive_bag")
    zipped = io.BytesIO()
    with zipfile.ZipFile(zipped, "w") as zf:
        for f in sorted(bag.iterdir()):
            zf.write(f, f.name)  # no top folder this time
    headers = token_for(data, "alice")
    with client_for(data) as c:
        for name, body in (("from-tar", tgz.getvalue()), ("from-zip", zipped.getvalue())):
            res = upload(c, name, body, headers, filename="bag.tar.gz")
            assert res.status_code == 201, res.text
            assert (res.json()["format"], res.json()["scans"]) == ("ros2bag", 20)
            assert (data / "uploads" / "alice" / name / "bag" / "metadata.yaml").is_file()


@pytest.mark.parametrize(
    "members, why",
    [
        ([_member("../escaped.txt")], "'..'"),
        ([_member("bag/../../escaped.txt")], "'..'"),
        ([_member("/tmp/escaped.txt")], "absolute"),
        ([_member("bag/metadata.yaml", tarfile.SYMTYPE, "/etc/passwd")], "symlinks"),
        ([_member("bag/metadata.yaml", tarfile.LNKTYPE, "../../auth.json")], "hard links"),
        ([_member("bag/dev", tarfile.CHRTYPE)], "devices"),
        ([_member("bag/.hidden")], "not a plain name"),
    ],
)
def test_archive_members_that_could_escape_are_refused(data: Path, members: list, why: str) -> None:
    with client_for(data) as c:
        res = upload(c, "evil", _tar(members), token_for(data, "alice"))
    assert res.status_code == 422, res.text
    assert why in res.json()["error"]
    assert not (data / "uploads" / "escaped.txt").exists()
    assert not (data / "escaped.txt").exists() and not Path("/tmp/escaped.txt").exists()
    assert not (data / "uploads" / "alice" / "evil").exists()


def test_zip_members_with_dot_dot_or_symlinks_are_refused(data: Path) -> None:
    for name, attr in (("../escaped.txt", 0o100644), ("bag/link", 0o120777)):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            info = zipfile.ZipInfo(name)
            info.external_attr = attr << 16
            zf.writestr(info, b"/etc/passwd")
        with client_for(data) as c:
            res = upload(c, "evil", buf.getvalue(), token_for(data, "alice"))
        assert res.status_code == 422 and "refused" in res.json()["error"], res.text
    assert not (data / "uploads" / "escaped.txt").exists()


@pytest.mark.parametrize("name", ["..", "../x", "a/b", "/abs", ".hidden", "a\nb", ""])
def test_upload_names_that_are_not_plain_folder_names_are_refused(data: Path, name: str) -> None:
    with client_for(data) as c:
        res = upload(c, name, carmen_log(data / "src.log").read_bytes(), token_for(data, "alice"))
    assert res.status_code == 422 and "sequence name" in res.json()["error"]
