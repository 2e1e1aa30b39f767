"""Issue 10, items 8-11 and 13: every bad input is one line and exit 2 (never a traceback, never
a hang), numbers that cannot be finite are refused, results files are strict JSON that honours
the umask, and a TUM file that contradicts itself is an error rather than a silent 70 m ATE."""

from __future__ import annotations

import json
import math
import os
import re
import stat
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from slam_bench.cli.main import main as cli_main
from slam_bench.core.types import OdomSample
from slam_bench.datasets.stata_bag import write_stata_bag
from slam_bench.datasets.tum import read_tum
from slam_bench.errors import ConfigError, InputError
from slam_bench.metrics.evaluate import evaluate_files
from slam_bench.orchestration.config import load_config
from slam_bench.results import atomic, layout

REPO = Path(__file__).resolve().parents[2]


def cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    """Exit code and stderr lines of `slam-bench ARGV`, run in this process."""
    code = cli_main(argv)
    return code, capsys.readouterr().err.strip().splitlines()


def cli_subprocess(argv: list[str], timeout: float = 60) -> tuple[int, list[str]]:
    """The same in a subprocess: for inputs that used to hang (a FIFO), bounded by timeout."""
    proc = subprocess.run(
        [sys.executable, "-m", "slam_bench", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    return proc.returncode, proc.stderr.strip().splitlines()


def write_map(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    img = np.full((40, 40), 254, np.uint8)
    img[5:35, 5] = img[5:35, 34] = img[5, 5:35] = img[34, 5:35] = 0
    (folder / "map.pgm").write_bytes(b"P5\n40 40\n255\n" + img.tobytes())
    (folder / "map.yaml").write_text("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    return folder / "map.yaml"


def write_tum_lines(path: Path, rows: list[tuple[float, float, float]]) -> Path:
    path.write_text("".join(f"{t:.6f} {x!r} {y!r} 0 0 0 0 1\n" for t, x, y in rows))
    return path


def square_rows(n: int = 60) -> list[tuple[float, float, float]]:
    return [(1.0 + 0.1 * i, math.cos(0.1 * i), math.sin(0.1 * i)) for i in range(n)]


def base_config(tmp_path: Path, **top: object) -> Path:
    doc = {"sequences": [{"name": "s", "synthetic": {"length": 6}}], "algorithms": ["odom_slam"]}
    doc.update(top)
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


# --- item 8: evaluate --out, --scheduler, YAML alias bombs, special files -------------------


@pytest.mark.parametrize("case", ["a file", "under a file", "read-only"])
def test_unusable_evaluate_out_is_one_line(
    tmp_path: Path, case: str, capsys: pytest.CaptureFixture[str]
) -> None:
    map_yaml = write_map(tmp_path / "in")
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    if case == "a file":
        out = blocker
    elif case == "under a file":
        out = blocker / "sub" / "dir"
    elif os.geteuid() == 0:  # root writes through any mode bits; /proc/self takes no new file
        out = Path("/proc/self")
    else:
        out = tmp_path / "ro"
        out.mkdir()
        out.chmod(0o555)
    code, err = cli(["evaluate", "--map", str(map_yaml), "--out", str(out)], capsys)
    assert code == 2 and len(err) == 1, err
    assert str(out) in err[0] and "output folder" in err[0], err
    assert blocker.read_text() == "x"


@pytest.mark.parametrize(
    "address",
    [
        "tcp://127.0.0.1:notaport",
        "http://127.0.0.1:8786",
        "tcp://:8786",
        "127.0.0.1:99999",
        "tcp://h:8786\n",
    ],
)
def test_malformed_scheduler_is_one_line(
    tmp_path: Path, address: str, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = base_config(tmp_path)
    code, err = cli(
        ["orchestrate", str(cfg), "--output", str(tmp_path / "out"), "--scheduler", address], capsys
    )
    assert code == 2 and len(err) == 1, err
    assert "--scheduler" in err[0] and "not a Dask scheduler address" in err[0]
    with pytest.raises(ConfigError, match="scheduler .* is not a Dask scheduler address"):
        load_config(base_config(tmp_path, scheduler=address))
    assert not (tmp_path / "out").exists()


def test_good_scheduler_addresses_pass(tmp_path: Path) -> None:
    for address in (
        "tcp://10.0.0.5:8786",
        "10.0.0.5:8786",
        "tls://sched.lab-1:8786",
        "tcp://[::1]:8786",
    ):
        assert load_config(base_config(tmp_path, scheduler=address)).scheduler == address


BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(8)
)


def test_yaml_alias_bomb_config_is_one_line_and_quick(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "bomb.yaml"
    cfg.write_text(
        BOMB + "sequences: [{name: s, synthetic: {length: 6}}]\n"
        "algorithms: [odom_slam]\nmetrics: {corners: {x: *i}}\n"
    )
    code, err = cli(["orchestrate", str(cfg), "--output", str(tmp_path / "out")], capsys)
    assert code == 2 and len(err) == 1, err
    assert str(cfg) in err[0] and "expands to more than" in err[0]


def test_yaml_alias_bomb_and_recursion_in_a_map_yaml(tmp_path: Path) -> None:
    map_yaml = write_map(tmp_path)
    map_yaml.write_text(map_yaml.read_text() + BOMB)
    from slam_bench.metrics.maps import load_map

    with pytest.raises(InputError, match="expands to more than"):
        load_map(map_yaml)
    map_yaml.write_text("image: map.pgm\nresolution: 0.05\norigin: &o [0, 0, *o]\n")
    with pytest.raises(InputError, match="recursive"):
        load_map(map_yaml)


@pytest.mark.parametrize(
    "role", ["config", "map", "trajectory", "sequence", "reference", "bag storage"]
)
@pytest.mark.e2e
def test_a_fifo_as_input_is_one_line_not_a_hang(tmp_path: Path, role: str) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    map_yaml = write_map(tmp_path / "in")
    ref = write_tum_lines(tmp_path / "ref.tum", square_rows())
    if role == "config":
        argv = ["orchestrate", str(fifo), "--output", str(tmp_path / "out")]
    elif role == "map":
        argv = ["evaluate", "--map", str(fifo), "--out", str(tmp_path / "out")]
    elif role == "trajectory":
        argv = [
            "evaluate",
            "--map",
            str(map_yaml),
            "--trajectory",
            str(fifo),
            "--reference",
            str(ref),
            "--out",
            str(tmp_path / "out"),
        ]
    elif role == "sequence":
        argv = ["convert", str(fifo), str(tmp_path / "out")]
    elif role == "bag storage":  # a real ROS 2 bag folder whose storage file is the FIFO
        from fuzz_targets import _ros2_bag

        bag = _ros2_bag(tmp_path, "mcap")
        (storage,) = bag.glob("*.mcap")
        storage.unlink()
        fifo = fifo.rename(storage)
        argv = ["convert", str(bag), str(tmp_path / "out")]
    else:
        cfg = tmp_path / "bench.yaml"
        cfg.write_text(
            yaml.safe_dump(
                {
                    "sequences": [
                        {"name": "s", "synthetic": {"length": 6}, "reference": str(fifo)}
                    ],
                    "algorithms": ["odom_slam"],
                }
            )
        )
        argv = ["orchestrate", str(cfg), "--output", str(tmp_path / "out")]
    code, err = cli_subprocess(argv, timeout=60)
    assert code == 2 and len(err) == 1, err
    assert "FIFO" in err[0] and str(fifo) in err[0], err


# --- item 9: non-finite numbers, strict JSON -----------------------------------------------


@pytest.mark.parametrize(
    "key, value",
    [
        ("rate", ".nan"),
        ("rate", ".inf"),
        ("limits", "{wall_timeout_s: .inf}"),
        ("limits", "{stall_timeout_sim_s: .nan}"),
        ("metrics", "{ate: {max_gap_s: .inf}}"),
        ("metrics", "{rpe: {max_gap_s: .nan}}"),
        ("metrics", "{relations: {max_gap_s: .nan}}"),
        ("metrics", "{corners: {gaussian_sigma: .nan}}"),
        ("metrics", "{enclosed_areas: {min_area: .inf}}"),
    ],
)
def test_non_finite_config_numbers_are_refused(tmp_path: Path, key: str, value: str) -> None:
    cfg = tmp_path / "bench.yaml"
    cfg.write_text(
        "sequences: [{name: s, synthetic: {length: 6}}]\nalgorithms: [odom_slam]\n"
        f"{key}: {value}\n"
    )
    with pytest.raises(ConfigError) as info:
        load_config(cfg)
    message = str(info.value)
    assert re.search(r"(must be|expected) a finite number", message) and "\n" not in message


def test_non_finite_sequence_window_is_refused(tmp_path: Path) -> None:
    cfg = tmp_path / "bench.yaml"
    cfg.write_text(
        "sequences: [{name: s, synthetic: {length: 6}, duration: .inf}]\nalgorithms: [odom_slam]\n"
    )
    with pytest.raises(ConfigError, match=r"duration must be a finite number"):
        load_config(cfg)


@pytest.mark.parametrize(
    "flags",
    [["--max-gap", "nan"], ["--max-gap", "inf"], ["--rpe-delta", "nan"], ["--rpe-delta=-inf"]],
)
def test_non_finite_cli_numbers_are_refused(
    tmp_path: Path, flags: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    map_yaml = write_map(tmp_path / "in")
    ref = write_tum_lines(tmp_path / "ref.tum", square_rows())
    code, err = cli(
        [
            "evaluate",
            "--map",
            str(map_yaml),
            "--trajectory",
            str(ref),
            "--reference",
            str(ref),
            "--out",
            str(tmp_path / "out"),
            *flags,
        ],
        capsys,
    )
    assert code == 2 and len(err) == 1 and flags[0].split("=")[0] in err[0], err
    assert not (tmp_path / "out").exists()


@pytest.mark.e2e
def test_monitor_timeout_nan_is_refused() -> None:
    code, err = cli_subprocess(["monitor", "--timeout", "nan"], timeout=60)  # it never ended
    assert code == 2 and len(err) == 1 and "--timeout" in err[0]


def _strict(text: str) -> Any:
    def refuse(token: str) -> object:
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def test_results_json_is_strict_and_says_which_values_were_not_finite(tmp_path: Path) -> None:
    path = tmp_path / "r.json"
    atomic.write_json(
        path,
        {
            "a": float("nan"),
            "runs": [{"rtf": float("inf")}, {"rtf": 1.5}],
            "arr": np.array([1.0, -np.inf]),
            "n": np.float32("nan"),
        },
    )
    doc = _strict(path.read_text())
    assert doc == {
        "a": None,
        "runs": [{"rtf": None}, {"rtf": 1.5}],
        "arr": [1.0, None],
        "n": None,
        "null_because_not_finite": ["a", "arr[1]", "n", "runs[0].rtf"],
    }


def test_metrics_json_notes_a_non_finite_metric(tmp_path: Path, monkeypatch) -> None:
    """A metric that came out NaN is null in metrics.json, with a note saying why."""
    from slam_bench.metrics import evaluate as evaluate_mod

    real = evaluate_mod._map_metrics

    def nan_corners(grid, params, notes):
        values, parameters = real(grid, params, notes)
        return dict(values, occupied_proportion=float("nan")), parameters

    monkeypatch.setattr(evaluate_mod, "_map_metrics", nan_corners)
    m = evaluate_files(write_map(tmp_path / "in"), tmp_path / "out")
    doc = _strict((tmp_path / "out" / layout.METRICS_JSON).read_text())
    assert doc["occupied_proportion"] is None and m["occupied_proportion"] is None
    assert any("occupied_proportion was not a finite number" in n for n in doc["notes"])
    assert doc[atomic.NON_FINITE_KEY] == ["occupied_proportion"]
    assert not (tmp_path / "out" / layout.OCCUPIED_TXT).exists()


def test_metrics_json_lists_non_finite_values_under_the_promised_key(tmp_path: Path) -> None:
    """README: a value that is not finite is null and its place listed under
    `null_because_not_finite` (not only in `notes`). Positions near the float limit make the
    squared errors overflow: a real trajectory whose ATE and RPE are infinite."""
    from slam_bench.core.types import Trajectory
    from slam_bench.datasets.tum import write_tum

    t = np.arange(20) * 0.1
    write_tum(tmp_path / "ref.tum", Trajectory(t, np.column_stack([t, 0 * t]), 0 * t))
    far = Trajectory(t, np.column_stack([t * 1e200, 0 * t + 1e200]), 0 * t)
    write_tum(tmp_path / "est.tum", far)
    with np.errstate(all="ignore"):
        m = evaluate_files(
            None, tmp_path / "out", trajectory=tmp_path / "est.tum", reference=tmp_path / "ref.tum"
        )
    doc = _strict((tmp_path / "out" / layout.METRICS_JSON).read_text())
    listed = doc[atomic.NON_FINITE_KEY]
    assert "ate_rmse" in listed and "ate.rmse" in listed and "rpe.translation.rmse" in listed
    assert all(f"{w} was not a finite number: written as null" in doc["notes"] for w in listed)
    assert doc["ate_rmse"] is None and m[atomic.NON_FINITE_KEY] == listed
    assert "rpe.rotation.rmse" not in listed and doc["rpe"]["rotation"]["rmse"] == 0.0


# --- item 10: a sequence that cannot be read is an input error before any run ---------------


def test_unreadable_sequences_are_input_errors_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch
) -> None:
    monkeypatch.setenv("SLAM_BENCH_DOMAIN_BASE", "81")  # this file's id, should a run start
    text = tmp_path / "notes.txt"
    text.write_text("just some text\n")
    empty = tmp_path / "empty"
    empty.mkdir()
    odom_only = tmp_path / "odom_only.bag"
    write_stata_bag(
        odom_only, [OdomSample(1.0 + 0.1 * i, 0.1 * i, 0, 0) for i in range(5)], with_tf=False
    )
    cfg = tmp_path / "bench.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "sequences": [
                    {"name": "text", "path": str(text)},
                    {"name": "empty", "path": str(empty)},
                    {"name": "noscan", "path": str(odom_only)},
                    {"name": "wrongtopic", "path": str(odom_only), "topics": {"scan": "/nope"}},
                    {"name": "fine", "synthetic": {"length": 6}},
                ],
                "algorithms": ["odom_slam"],
            },
            sort_keys=False,
        )
    )
    out = tmp_path / "out"
    code, err = cli(["orchestrate", str(cfg), "--output", str(out)], capsys)
    assert code == 2, err
    assert len(err) == 4, err
    for line, (name, path) in zip(
        err, [("text", text), ("empty", empty), ("noscan", odom_only), ("wrongtopic", odom_only)]
    ):
        assert line.startswith(f"slam-bench orchestrate: error: sequence '{name}': {path}"), line
    assert "'/nope'" in err[3]
    assert not (out / layout.RESULTS_JSON).exists()
    assert not (out / "sequences" / "fine").exists()  # recorded ones are checked first


def test_a_window_beyond_the_sequence_is_refused_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch
) -> None:
    """start_offset past the last scan (or a window between two scans) plays nothing: every run
    would fail blaming the SLAM ("published no pose"). Refused in one line naming the sequence
    and the key, before any run."""
    monkeypatch.setenv("SLAM_BENCH_DOMAIN_BASE", "81")  # this file's id, should a run start
    cfg = tmp_path / "bench.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "sequences": [
                    {"name": "fine", "synthetic": {"length": 6}, "start_offset": 1},
                    {"name": "late", "synthetic": {"length": 6}, "start_offset": 100000},
                ],
                "algorithms": ["odom_slam"],
            },
            sort_keys=False,
        )
    )
    out = tmp_path / "out"
    code, err = cli(["orchestrate", str(cfg), "--output", str(out)], capsys)
    assert code == 2, err
    assert len(err) == 1, err
    assert "sequences[1] ('late'): start_offset 100000 s is beyond the sequence" in err[0]
    assert str(cfg) in err[0] and "its scans span" in err[0]
    assert not (out / layout.RESULTS_JSON).exists() and not list(out.glob("late*"))


# --- item 11: duplicate TUM stamps ----------------------------------------------------------


def test_tum_with_conflicting_duplicate_stamps_is_an_error(tmp_path: Path) -> None:
    rows = square_rows()
    ref = write_tum_lines(tmp_path / "ref.tum", rows)
    bad_rows = rows[:30] + [(rows[10][0], rows[10][1] + 70.0, rows[10][2])] + rows[30:]
    est = write_tum_lines(tmp_path / "est.tum", bad_rows)
    with pytest.raises(InputError) as info:
        read_tum(est)
    assert str(info.value).startswith(f"{est}:31: stamp 2.000000000 is already on line 11")
    with pytest.raises(InputError, match="already on line 11"):
        evaluate_files(write_map(tmp_path / "in"), tmp_path / "out", trajectory=est, reference=ref)


def test_tum_with_a_repeated_identical_line_reads_once(tmp_path: Path) -> None:
    rows = square_rows()
    est = write_tum_lines(tmp_path / "est.tum", rows[:20] + [rows[5]] + rows[20:])
    traj = read_tum(est)
    assert len(traj) == len(rows) and len(np.unique(traj.stamps)) == len(rows)


# --- item 13: result files honour the umask -------------------------------------------------


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_result_files_honour_the_umask(tmp_path: Path, umask: int, mode: int) -> None:
    old = os.umask(umask)
    try:
        evaluate_files(write_map(tmp_path / "in"), tmp_path / "out")
        atomic.write_json(tmp_path / "out" / layout.RESULTS_JSON, {"x": 1})
    finally:
        os.umask(old)
    for name in (layout.METRICS_JSON, layout.OCCUPIED_TXT, layout.RESULTS_JSON):
        assert stat.S_IMODE((tmp_path / "out" / name).stat().st_mode) == mode, name
