"""`slam-bench serve` flags: users and tokens are managed without starting the server; bad
flags are one line and exit code 2."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from slam_bench.cli.main import main
from slam_bench.service.auth import Credentials


def test_add_user_and_token_then_exit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("a fine password\n"))
    assert main(["serve", "--data", str(tmp_path / "d"), "--add-user", "dana"]) == 0
    assert main(["serve", "--data", str(tmp_path / "d"), "--add-token", "dana"]) == 0
    token = capsys.readouterr().out.strip()
    creds = Credentials(tmp_path / "d")
    assert creds.check_password("dana", "a fine password")
    assert not creds.check_password("dana", "another password")
    assert creds.token_user(token) == "dana" and creds.token_user(token + "x") is None


@pytest.mark.parametrize(
    "args, message",
    [
        (["--port", "0"], "--port 0: must be 1..65535"),
        (["--add-user", "../evil"], "user name '../evil' refused"),
    ],
)
def test_bad_flags_are_one_line(
    tmp_path: Path,
    args: list[str],
    message: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("a fine password\n"))
    assert main(["serve", "--data", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_data_that_is_a_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    (tmp_path / "f").write_text("x")
    assert main(["serve", "--data", str(tmp_path / "f")]) == 2
    assert "is not a folder" in capsys.readouterr().err
