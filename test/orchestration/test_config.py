"""Config loading: the shipped configs, defaults, and one-line errors for typos, wrong types
and bad entries. The logic built on a loaded config has its own files (test_matrix.py,
test_run_index.py, test_domains.py, test_resources.py, test_prepare.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from config_docs import base_doc, write

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import DOMAIN_BASE_ENV, load_config

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.usefixtures("no_domain_base_env")


def config_error(tmp_path: Path, doc: dict) -> str:
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, doc))
    message = str(info.value)
    assert "\n" not in message
    return message


def test_shipped_configs_parse() -> None:
    cfg = load_config(REPO / "config" / "default.yaml")
    assert cfg.iterations == 3 and cfg.jobs == 2 and cfg.executor == "local"
    runs = {a.name: cfg.iterations_of(a) for a in cfg.algorithms}
    assert runs == {
        "odom_slam": 1,
        "tiny_slam": 3,
        "hector_slam": 1,
        "gmapping_slam": 3,
        "viny_slam": 3,
        "cartographer_slam": 1,
    }
    assert cfg.sequences[0].synthetic == {"length": 100, "seed": 1}
    assert cfg.algorithms[1].command[1:] == ["-m", "slam_bench.nodes.slam_node", "tiny_slam"]
    long_tour = load_config(REPO / "config" / "long-tour.yaml")
    assert (long_tour.sequences[0].synthetic or {}).get("length") == 400
    assert [a.name for a in long_tour.algorithms][-1] == "cartographer_slam"


def test_example_configs_are_valid_yaml_with_known_keys(tmp_path: Path) -> None:
    """The ROS 2 examples name executables absent here: everything before that check passes."""
    for name in ("example-slam_toolbox.yaml", "example-cartographer.yaml"):
        with pytest.raises(ConfigError, match="executable .* not found"):
            load_config(REPO / "config" / name)
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(REPO / "config" / "example-mit-stata.yaml")


def test_defaults_and_relative_paths(tmp_path: Path) -> None:
    cfg = load_config(write(tmp_path, base_doc(tmp_path)))
    assert cfg.rate == 0.0 and cfg.domain_base == 10 and cfg.limits.wall_timeout_s == 1800.0
    seq = cfg.sequences[0]
    assert seq.path == tmp_path / "seq.bag"
    assert seq.reader_options() == {"scan_topic": "/base_scan"}
    assert cfg.algorithms[1].command[0] == sys.executable
    assert cfg.algorithms[1].pose_topic == "/slam/pose"


def test_typo_names_key_section_and_suggestion(tmp_path: Path) -> None:
    doc = base_doc(tmp_path)
    doc["iteratons"] = 3
    msg = config_error(tmp_path, doc)
    assert msg == (
        f"{tmp_path / 'bench.yaml'}: unknown key 'iteratons' in top level"
        " (did you mean 'iterations'?)"
    )
    doc = base_doc(tmp_path)
    doc["limits"] = {"wall_timout_s": 5}
    assert "unknown key 'wall_timout_s' in limits (did you mean 'wall_timeout_s'?)" in config_error(
        tmp_path, doc
    )
    doc = base_doc(tmp_path)
    doc["algorithms"][1]["remapings"] = {}
    assert "in algorithms[1] (faulty) (did you mean 'remappings'?)" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["metrics"] = {"ate": {"alignement": "se2"}}
    assert "unknown key 'alignement' in metrics.ate (did you mean 'alignment'?)" in config_error(
        tmp_path, doc
    )


@pytest.mark.parametrize(
    "key,value,needle",
    [
        ("iterations", 0, "iterations must be a positive integer"),
        ("jobs", "two", "jobs must be a positive integer"),
        ("rate", -1, "rate must be >= 0"),
        ("executor", "slurm", "executor must be one of local, dask"),
        ("dask_results", "rsync", "dask_results must be one of auto, shared, copy"),
        ("domain_base", 101, "exceeds the highest safe ROS_DOMAIN_ID"),
        ("sequences", [], "'sequences' must be a non-empty list"),
    ],
)
def test_wrong_types(tmp_path: Path, key: str, value: object, needle: str) -> None:
    doc = base_doc(tmp_path)
    doc[key] = value
    assert needle in config_error(tmp_path, doc)


def test_entries_checked(tmp_path: Path) -> None:
    doc = base_doc(tmp_path)
    doc["algorithms"].append({"name": "odom", "builtin": "tiny_slam"})
    assert "duplicate name 'odom' in algorithms" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["algorithms"][0]["builtin"] = "tiny_slm"
    assert "unknown builtin 'tiny_slm' (did you mean 'tiny_slam'?)" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["algorithms"][1]["command"] = ["no-such-slam-binary", "--flag"]
    assert "executable 'no-such-slam-binary' not found on PATH" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["algorithms"][1]["command"] = ["./missing.sh"]
    assert "executable './missing.sh' not found" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["algorithms"][1]["pose"] = {"type": "Pose"}
    assert "pose.type must be one of" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["sequences"][0]["path"] = "nowhere.bag"
    assert "sequences[0] (rec).path: 'nowhere.bag' does not exist" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["sequences"][0]["name"] = "a/b"
    assert "becomes a folder name" in config_error(tmp_path, doc)
    doc = base_doc(tmp_path)
    doc["sequences"][0]["preset"] = "mit_stat"
    assert "did you mean 'mit_stata'?" in config_error(tmp_path, doc)


def test_yaml_syntax_error_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("iterations: 3\nsequences: [\n")
    with pytest.raises(ConfigError, match=r"broken.yaml: invalid YAML at line \d+"):
        load_config(path)
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path / "absent.yaml")


def test_domain_base_from_env_and_overrides(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(DOMAIN_BASE_ENV, "60")
    cfg = load_config(write(tmp_path, base_doc(tmp_path)))
    assert cfg.domain_base == 60
    cfg = cfg.with_overrides(iterations=5, jobs=3, executor="dask", scheduler="tcp://h:8786")
    assert (cfg.iterations, cfg.jobs, cfg.executor, cfg.scheduler) == (5, 3, "dask", "tcp://h:8786")
    with pytest.raises(ConfigError, match="--jobs must be a positive integer"):
        cfg.with_overrides(jobs=0)


def test_a_scheduler_in_the_file_selects_the_dask_executor(tmp_path) -> None:
    from slam_bench.orchestration.config import load_config

    cfg_path = tmp_path / "bench.yaml"
    cfg_path.write_text(
        "scheduler: tcp://127.0.0.1:8786\n"
        "sequences: [{name: s, synthetic: {length: 5}}]\n"
        "algorithms: [odom_slam]\n"
    )
    cfg = load_config(cfg_path)
    assert cfg.executor == "dask" and cfg.scheduler == "tcp://127.0.0.1:8786"


def test_iterations_per_algorithm_and_the_command_line_override(tmp_path: Path) -> None:
    """An algorithm's own `iterations` wins over the top level; --iterations sets them all."""
    from slam_bench.orchestration.config import load_config

    path = tmp_path / "b.yaml"
    path.write_text(
        "iterations: 3\nsequences:\n  - name: s\n    path: s.bag\n"
        "algorithms:\n  - name: odom_slam\n    builtin: odom_slam\n    iterations: 1\n"
        "  - tiny_slam\n"
    )
    (tmp_path / "s.bag").write_bytes(b"")
    cfg = load_config(path)
    assert [cfg.iterations_of(a) for a in cfg.algorithms] == [1, 3] and cfg.run_count() == 4
    every = cfg.with_overrides(iterations=2)
    assert [every.iterations_of(a) for a in every.algorithms] == [2, 2]
    path.write_text(path.read_text().replace("iterations: 1", "iterations: 0"))
    with pytest.raises(ConfigError, match=r"algorithms\[0\] \(odom_slam\)\.iterations"):
        load_config(path)


def test_storage_map_budget(tmp_path: Path) -> None:
    """storage.map_budget_mb: 200 MB by default, 0 = no limit, checked like every key."""
    assert load_config(write(tmp_path, base_doc(tmp_path))).map_budget_bytes == 200_000_000
    doc = {**base_doc(tmp_path), "storage": {"map_budget_mb": 0.5}}
    cfg = load_config(write(tmp_path, doc))
    assert cfg.map_budget_bytes == 500_000 and cfg.to_dict()["storage"] == {"map_budget_mb": 0.5}
    assert (
        load_config(write(tmp_path, {**doc, "storage": {"map_budget_mb": 0}})).map_budget_bytes == 0
    )
    assert "storage.map_budget_mb" in config_error(
        tmp_path, {**doc, "storage": {"map_budget_mb": -1}}
    )
    assert "storage.map_budget_mb" in config_error(
        tmp_path, {**doc, "storage": {"map_budget_mb": "lots"}}
    )
    assert "did you mean 'map_budget_mb'" in config_error(
        tmp_path, {**doc, "storage": {"map_budget": 10}}
    )


def test_the_matrix_is_counted_against_max_runs_before_anything_is_expanded(
    tmp_path: Path,
) -> None:
    """A few zeros too many must be one line, not a billion run specs (machine-wide OOM)."""
    doc = {**base_doc(tmp_path), "iterations": 1_000_000_000}
    message = config_error(tmp_path, doc)
    assert message == (
        f"{tmp_path / 'bench.yaml'}: the matrix has 2,000,000,000 runs (1 sequences x"
        " 2 algorithms x 1,000,000,000 iterations), more than max_runs 10,000"
    )
    assert "max_runs 3" in config_error(tmp_path, {**base_doc(tmp_path), "max_runs": 3})
    assert "max_runs must be a positive integer" in config_error(
        tmp_path, {**base_doc(tmp_path), "max_runs": 0}
    )
    cfg = load_config(write(tmp_path, {**base_doc(tmp_path), "max_runs": 4}))
    assert (cfg.run_count(), cfg.max_runs) == (4, 4)
    with pytest.raises(ConfigError, match=r"\(command line\): the matrix has 10,000,000 runs"):
        cfg.with_overrides(iterations=5_000_000)  # --iterations is counted too


def test_orchestrate_refuses_a_huge_matrix_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from slam_bench.cli.main import main as cli_main

    path = write(tmp_path, {**base_doc(tmp_path), "iterations": 1_000_000_000})
    out = tmp_path / "out"
    assert cli_main(["orchestrate", str(path), "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("more than max_runs 10,000"), err
    assert not out.exists()


def test_of_several_problems_the_one_checked_first_is_told(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One line tells one problem: an entry's name before its other keys, the top level in its
    order of checks (not the file's), limits and metrics in the file's order."""
    doc = base_doc(tmp_path)
    doc["sequences"][0] = {"name": "a/b", "pth": "seq.bag"}
    assert "sequences[0].name 'a/b' must be letters" in config_error(tmp_path, doc)
    doc["sequences"][0] = {}
    assert config_error(tmp_path, doc).endswith("sequences[0] is missing 'name'")
    doc = {**base_doc(tmp_path), "max_runs": 0}
    doc["sequences"].append(dict(doc["sequences"][0]))
    assert config_error(tmp_path, doc).endswith("duplicate name 'rec' in sequences")
    rest = {k: x for k, x in base_doc(tmp_path).items() if k != "algorithms"}
    doc = {"algorithms": [{"name": "x", "builtin": "none_such"}], **rest, "jobs": 0}
    assert "jobs must be a positive integer" in config_error(tmp_path, doc)
    doc = {**base_doc(tmp_path), "limits": {"wall_timeout_s": -1, "startup_timeout_s": 0}}
    assert "limits.wall_timeout_s must be > 0" in config_error(tmp_path, doc)
    metrics = {"corners": {"x": {}}, "ate": {"alignment": "best"}}
    doc = {**base_doc(tmp_path), "metrics": metrics}
    assert "metrics.corners.x must be a number, string or list" in config_error(tmp_path, doc)
    doc["metrics"] = dict(reversed(metrics.items()))
    assert "metrics.ate.alignment must be one of se2, none" in config_error(tmp_path, doc)
    monkeypatch.setenv(DOMAIN_BASE_ENV, "ten")
    assert "unknown key 'iteratons'" in config_error(
        tmp_path, {**base_doc(tmp_path), "iteratons": 1}
    )
    assert (
        config_error(tmp_path, base_doc(tmp_path)) == f"{DOMAIN_BASE_ENV}='ten': must be an integer"
    )


def test_metric_parameters_keep_the_files_order(tmp_path: Path) -> None:
    """results.json's effective config shows them as written (max_gap_s as a number)."""
    doc = {**base_doc(tmp_path), "metrics": {"ate": {"max_gap_s": 2, "alignment": "none"}}}
    cfg = load_config(write(tmp_path, doc))
    assert list(cfg.to_dict()["metrics"]["ate"].items()) == [
        ("max_gap_s", 2.0),
        ("alignment", "none"),
    ]


SHARED = REPO.parent / "shared" / "datasets"
RUNNABLE = {  # the shipped configs a user runs as they are (the example-*.yaml name their files)
    "default.yaml": False,
    "long-tour.yaml": False,
    "originals.yaml": True,  # True: it reads the real logs in ../shared/datasets
    "real-datasets.yaml": True,
    "third-party.yaml": True,
}


@pytest.mark.parametrize("name", sorted(RUNNABLE))
def test_the_shipped_benchmark_configs_load(name: str) -> None:
    """A config the README tells a user to run must pass the loader's checks as shipped (every
    key known, every path and built-in found), not first fail at `orchestrate`."""
    if RUNNABLE[name] and not SHARED.is_dir():
        pytest.skip(f"{name} reads ../shared/datasets, which is not beside this clone")
    cfg = load_config(REPO / "config" / name)
    assert cfg.sequences and cfg.algorithms


@pytest.mark.parametrize(
    "perturb, said",
    [
        (
            {"range_nosie": {"sigma": 0.1}},
            "sequences[0] (rec).perturb: unknown perturbation 'range_nosie'"
            " (did you mean 'range_noise'?)",
        ),
        (
            {"range_noise": {"sigma": -0.1}},
            "sequences[0] (rec).perturb.range_noise.sigma: must be >= 0, got -0.1",
        ),
        (
            {"beam_dropout": {"fraction": 1.5}},
            "sequences[0] (rec).perturb.beam_dropout.fraction: must be within [0, 1], got 1.5",
        ),
    ],
)
def test_perturbations_checked_in_one_line(tmp_path: Path, perturb: dict, said: str) -> None:
    doc = base_doc(tmp_path)
    doc["sequences"][0]["perturb"] = perturb
    msg = config_error(tmp_path, doc)
    assert msg == f"{tmp_path / 'bench.yaml'}: {said}", msg
