"""Names that would collide with the results folder's own files, or carry control characters,
are config errors: a sequence named `report` was deleted with the report rebuild while
results.json called its run ok, and `results.json` as a name failed with a raw exception."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from orchestrate_helpers import write_config

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import DOMAIN_BASE_ENV, load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout


def _doc(seq_name: object, alg_name: object = "odom", path: str = "seq.log") -> dict:
    return {
        "sequences": [{"name": seq_name, "path": path}],
        "algorithms": [{"name": alg_name, "builtin": "odom_slam"}],
    }


@pytest.mark.parametrize(
    "name",
    [
        "report",
        "results.json",
        "runs.sqlite",
        "runs.sqlite-wal",
        "sequences",
        "Report",
        "RESULTS.JSON",
    ],
)
def test_sequence_names_of_the_results_layout_are_reserved(tmp_path: Path, name: str) -> None:
    (tmp_path / "seq.log").write_text("FLASER 0\n")
    with pytest.raises(ConfigError) as err:
        load_config(write_config(tmp_path, _doc(name)))
    message = str(err.value)
    assert "\n" not in message and "bench.yaml" in message
    assert f"sequences[0].name {name!r} is reserved" in message


@pytest.mark.parametrize("name", ["seq\n", "seq\r", "a\tb", "seq\x00", "seq\x1b[31m", "\nseq"])
@pytest.mark.parametrize("section", ["sequences", "algorithms"])
def test_names_with_control_characters_are_rejected(
    tmp_path: Path, name: str, section: str
) -> None:
    (tmp_path / "seq.log").write_text("FLASER 0\n")
    doc = _doc(name) if section == "sequences" else _doc("seq", name)
    with pytest.raises(ConfigError) as err:
        load_config(write_config(tmp_path, doc))
    assert "\n" not in str(err.value).replace(repr(name), "")  # one line (the name is repr'd)
    assert f"{section}[0].name" in str(err.value)


@pytest.mark.e2e
def test_the_results_folder_holds_only_reserved_names_beside_the_sequences(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """What RESERVED_TOP_LEVEL must cover: every name a benchmark writes at the top of its
    results folder (with the report and a prepared synthetic sequence; an unreadable one now
    stops the benchmark before anything is written)."""
    monkeypatch.setenv(DOMAIN_BASE_ENV, "90")
    doc = {
        "iterations": 1,
        "sequences": [{"name": "short", "synthetic": {"length": 5, "seed": 1}}],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    assert orchestrate(load_config(write_config(tmp_path, doc)), out, out=text) == 0
    assert (out / layout.REPORT_DIR / "index.html").is_file(), text.getvalue()
    top = {p.name for p in out.iterdir()} - {"short"}
    assert top and all(layout.is_reserved_top_level(n) for n in top), top
