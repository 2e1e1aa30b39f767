"""DIR/service.yaml: checked like a config file, one line naming the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from slam_bench.errors import ConfigError
from slam_bench.service.settings import load_settings


def test_defaults_without_a_file(tmp_path: Path) -> None:
    s = load_settings(tmp_path)
    assert (s.max_jobs, s.reads, s.library_dir) == (1, "open", tmp_path.resolve() / "library")


def test_values_are_read(tmp_path: Path) -> None:
    (tmp_path / "service.yaml").write_text(
        "max_jobs: 3\nreads: closed\nupload_limit_mb: 10\ndomain_base: 86\nlibrary: lib\n"
        "algorithms:\n  - {name: mine, command: [sh, -c, 'exit 0']}\n"
    )
    s = load_settings(tmp_path)
    assert (s.max_jobs, s.reads, s.upload_limit_bytes, s.domain_base) == (
        3,
        "closed",
        10 * 2**20,
        86,
    )
    assert s.library_dir == tmp_path.resolve() / "lib"
    assert s.algorithms == [{"name": "mine", "command": ["sh", "-c", "exit 0"]}]


def test_run_bound_and_trusted_proxies(tmp_path: Path) -> None:
    assert (load_settings(tmp_path).max_runs, load_settings(tmp_path).trusted_proxies) == (1000, ())
    (tmp_path / "service.yaml").write_text(
        "max_runs: 40\ntrusted_proxies: [127.0.0.1, 10.1.2.3/8, '::1']\n"
    )
    s = load_settings(tmp_path)
    assert (s.max_runs, s.trusted_proxies) == (40, ("127.0.0.1/32", "10.0.0.0/8", "::1/128"))


@pytest.mark.parametrize(
    "text, message",
    [
        ("max_job: 2\n", "unknown key 'max_job' (did you mean 'max_jobs'?)"),
        ("max_jobs: 0\n", "max_jobs must be an integer in 1..64"),
        ("reads: public\n", "reads must be one of open, closed"),
        ("max_runs: 1000000\n", "max_runs must be an integer in 1..100000"),
        ("trusted_proxies: 127.0.0.1\n", "trusted_proxies must be a list"),
        ("trusted_proxies: [nginx]\n", "trusted_proxies[0] 'nginx' is not an IP address"),
        ("upload_limit_mb: .nan\n", "upload_limit_mb must be a finite number > 0"),
        ("algorithms: [{name: x}]\n", "algorithms[0] must be a mapping with 'name' and 'command'"),
        ("- a\n", "must be a mapping"),
        (
            "algorithms: [{name: x, command: [no-such-slam-here]}]\n",
            "algorithms[0] (x).command: executable 'no-such-slam-here' not found on PATH",
        ),
    ],
)
def test_mistakes_are_one_line(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "service.yaml").write_text(text)
    with pytest.raises(ConfigError) as err:
        load_settings(tmp_path)
    assert message in str(err.value) and "service.yaml" in str(err.value)
