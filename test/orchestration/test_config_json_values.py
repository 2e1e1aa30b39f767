"""Config values JSON (or ROS) cannot hold, duplicate keys and over-long names: each a one-line
ConfigError naming the file and the line or key, before any run (and a 4xx from the service,
which checks a job with the same loader)."""

from __future__ import annotations

from pathlib import Path

import pytest
from config_docs import base_doc, write
from service_fixture import client_for, make_data, token_for

from slam_bench.compare.thresholds import load_thresholds
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import load_config

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.usefixtures("no_domain_base_env")

CONFIG = """\
iterations: 1
sequences:
  - name: rec
    path: seq.bag
algorithms:
  - name: tiny
    builtin: tiny_slam
    parameters:
      {parameter}
"""


def _config_error(tmp_path: Path, text: str) -> str:
    (tmp_path / "seq.bag").write_bytes(b"not read by load_config")
    path = tmp_path / "bench.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    return message


@pytest.mark.parametrize(
    ("parameter", "needle"),
    [
        ("blob: !!binary aGVsbG8=", "line 9: a !!binary value has no JSON form"),
        ("since: 2024-05-01", "line 9: a date or time has no JSON form (quote it for a string)"),
        ("at: 2024-05-01 12:00:00", "line 9: a date or time has no JSON form"),
        ("seen: !!set {a, b}", "line 9: a !!set has no JSON form"),
    ],
)
def test_a_value_json_cannot_hold_is_refused_with_its_line(
    tmp_path: Path, parameter: str, needle: str
) -> None:
    assert needle in _config_error(tmp_path, CONFIG.format(parameter=parameter))


def test_a_quoted_date_is_a_string(tmp_path: Path) -> None:
    (tmp_path / "seq.bag").write_bytes(b"")
    path = tmp_path / "bench.yaml"
    path.write_text(CONFIG.format(parameter="since: '2024-05-01'"))
    assert load_config(path).algorithms[0].parameters == {"since": "2024-05-01"}


def test_duplicate_keys_are_refused_at_every_level(tmp_path: Path) -> None:
    top = "iterations: 1\n" + CONFIG
    assert "line 2: duplicate key 'iterations'" in _config_error(
        tmp_path, top.format(parameter="seed: 1")
    )
    message = _config_error(tmp_path, CONFIG.format(parameter="seed: 1\n      seed: 2"))
    assert "line 10: duplicate key 'seed' in a mapping" in message


def test_a_merge_key_may_be_overridden_but_not_repeated() -> None:
    doc = "base: &b {x: 1, y: 2}\nc:\n  <<: *b\n  x: 3\n"
    assert load_yaml(doc, "f", ConfigError)["c"] == {"x": 3, "y": 2}
    with pytest.raises(ConfigError, match="line 5: duplicate key 'x'"):
        load_yaml(doc + "  x: 4\n", "f", ConfigError)


def test_duplicate_keys_in_a_thresholds_file(tmp_path: Path) -> None:
    path = tmp_path / "gate.yaml"
    path.write_text("thresholds:\n  - metric: ate_rmse\n    relative: 0.1\n    relative: 0.5\n")
    with pytest.raises(ConfigError, match=r"gate.yaml: invalid YAML at line 4: duplicate key"):
        load_thresholds(path)


def test_the_shipped_yaml_files_load_through_the_strict_loader() -> None:
    """config/*.yaml, the SLAM parameter files among them: no duplicate key, no date."""
    names = sorted(p.name for p in (REPO / "config").glob("*.yaml"))
    assert "tiny_slam.yaml" in names and "default.yaml" in names
    for name in names:
        path = REPO / "config" / name
        assert load_yaml(path.read_text(), str(path), ConfigError) is not None


@pytest.mark.parametrize("value", ["9223372036854775808", "-9223372036854775809"])
def test_an_integer_beyond_int64_is_refused(tmp_path: Path, value: str) -> None:
    message = _config_error(tmp_path, CONFIG.format(parameter=f"seed: {value}"))
    assert f"algorithms[0] (tiny).parameters: parameter seed: integer {value}" in message
    assert "outside int64" in message
    nested = CONFIG.format(parameter=f"ns: {{big: [1, {value}]}}")
    assert "parameter ns.big[1]: integer" in _config_error(tmp_path, nested)


def test_the_int64_bounds_themselves_pass(tmp_path: Path) -> None:
    (tmp_path / "seq.bag").write_bytes(b"")
    path = tmp_path / "bench.yaml"
    path.write_text(
        CONFIG.format(parameter="seed: 9223372036854775807\n      low: [1, -9223372036854775808]")
    )
    params = load_config(path).algorithms[0].parameters
    assert params == {"seed": 2**63 - 1, "low": [1, -(2**63)]}


@pytest.mark.parametrize("section", ["sequences", "algorithms"])
def test_names_have_a_length_limit(tmp_path: Path, section: str) -> None:
    doc = base_doc(tmp_path)
    doc[section][0]["name"] = "a" * 256
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, doc))
    assert str(info.value).endswith(
        f"{section}[0].name is 256 characters long, more than 64 (it becomes a folder name)"
    )
    doc[section][0]["name"] = "a" * 64
    assert load_config(write(tmp_path, doc))


def test_the_service_answers_such_a_job_with_a_one_line_4xx(tmp_path: Path) -> None:
    data = make_data(tmp_path)
    job = (
        "iterations: 1\nsequences:\n  - {name: s, path: library/straight.log}\n"
        "algorithms:\n  - name: tiny\n    builtin: tiny_slam\n    parameters: PARAMS\n"
    )
    yaml_headers = {**token_for(data, "alice"), "Content-Type": "application/yaml"}
    with client_for(data) as c:
        for parameter, needle in [
            ("{blob: !!binary aGVsbG8=}", "job: invalid YAML at line 7: a !!binary value"),
            ("{since: 2024-05-01}", "job: invalid YAML at line 7: a date or time"),
            ("{seed: 1, seed: 2}", "job: invalid YAML at line 7: duplicate key 'seed'"),
            ("{seed: 99999999999999999999}", "parameter seed: integer 99999999999999999999"),
        ]:
            res = c.post(
                "/api/jobs", content=job.replace("PARAMS", parameter), headers=yaml_headers
            )
            assert 400 <= res.status_code < 500, (parameter, res.status_code, res.text)
            body = res.json()
            assert set(body) == {"error"} and "\n" not in body["error"], body
            assert needle in body["error"], body
        res = c.post(
            "/api/jobs",
            json={
                "sequences": [{"name": "s" * 65, "path": "library/straight.log"}],
                "algorithms": ["odom_slam"],
            },
            headers=token_for(data, "alice"),
        )
        assert res.status_code == 422 and "more than 64" in res.json()["error"], res.text
        assert not (data / "jobs").exists() or not any((data / "jobs").iterdir())
