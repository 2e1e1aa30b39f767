"""Which processes a run starts (run.build_commands): the SLAM, then the harness, whose player
and recorder are nodes of one process in every playback mode (the recorder's options in
--recorder-args, checked by the recorder's own parser). Marked e2e: the recorder's module imports
rclpy, and the harness is run as a process for its one-line errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from slam_bench.nodes import recorder
from slam_bench.orchestration.builtins import builtin_command
from slam_bench.orchestration.run import build_commands
from slam_bench.orchestration.run_spec import AlgorithmSpec, RunSpec, SequenceSpec

pytestmark = pytest.mark.e2e
REPO = Path(__file__).resolve().parents[2]


def _spec(tmp_path: Path, rate: float) -> RunSpec:
    return RunSpec(
        sequence=SequenceSpec(
            name="s", path=str(tmp_path / "s.bag"), reference=str(tmp_path / "gt.tum")
        ),
        algorithm=AlgorithmSpec(name="odom_slam", command=builtin_command("odom_slam")),
        iteration=1,
        output_dir=str(tmp_path / "run"),
        domain_id=1,
        rate=rate,
    )


@pytest.mark.parametrize("rate", [0.0, 1.0])
def test_the_harness_process_composes_player_and_recorder_in_every_mode(
    tmp_path: Path, rate: float
) -> None:
    cmds = build_commands(_spec(tmp_path, rate), tmp_path / "run", tmp_path / "p.yaml")
    assert list(cmds) == ["slam", "harness"]
    harness = cmds["harness"]
    assert harness[1:3] == ["-m", "slam_bench.nodes.harness"]
    assert harness[harness.index("--rate") + 1] == repr(rate)
    args = recorder.parse_args(json.loads(harness[harness.index("--recorder-args") + 1]))
    assert args.output_dir == str(tmp_path / "run") and args.evaluate
    assert args.reference == str(tmp_path / "gt.tum")
    # the poses are handed over in memory: no file between the two
    assert args.poses_from is None and "--poses-out" not in harness


@pytest.mark.parametrize(
    "value, said",
    [
        ("{oops", "--recorder-args is not valid JSON"),
        ('{"output_dir": "x"}', "--recorder-args must be a JSON list of strings"),
        (
            '["--map-budget-bytes", "-1", "--output-dir", "x"]',
            "--recorder-args: --map-budget-bytes",
        ),
        (
            '["--output-dir", "x", "--no-such-option"]',
            "--recorder-args: unrecognized arguments: --no-such-option",
        ),
        ('["--pose-type", "Pose"]', "--recorder-args: the following arguments are required"),
    ],
)
def test_bad_recorder_args_are_one_line(tmp_path: Path, value: str, said: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "slam_bench.nodes.harness",
            "--sequence",
            str(tmp_path / "none.bag"),
            "--recorder-args",
            value,
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"harness: error: {said}"), proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_recorder_that_cannot_start_fails_the_harness_in_one_line(tmp_path: Path) -> None:
    """An unreadable --reference inside --recorder-args: exit 5 (the recorder failed), its
    reason in the stats file and one recorder: line on stderr, no traceback."""
    from slam_bench.datasets.synthetic import SyntheticOptions, generate

    seq = generate(tmp_path / "seq", SyntheticOptions(length=1.0, beams=90))
    stats = tmp_path / "stats.json"
    rec = [
        "--output-dir",
        str(tmp_path / "run"),
        "--evaluate",
        "--reference",
        str(tmp_path / "missing.tum"),
    ]
    env = {
        **os.environ,
        "PYTHONPATH": str(REPO),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": "174",
    }  # this test's
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "slam_bench.nodes.harness",
            "--sequence",
            str(seq.bag),
            "--stats-out",
            str(stats),
            "--recorder-args",
            json.dumps(rec),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 5, proc.stderr
    assert "Traceback" not in proc.stderr
    said = [ln for ln in proc.stderr.splitlines() if ln.startswith("recorder: error:")]
    assert len(said) == 1 and "missing.tum" in said[0], proc.stderr
    st = json.loads(stats.read_text())
    assert st["state"] == "failed" and st["reason"].startswith("recorder: ")


def test_a_perturbation_reaches_the_player_with_its_seed(tmp_path: Path) -> None:
    from dataclasses import replace

    from slam_bench.nodes import player

    clean = _spec(tmp_path, 0.0)
    assert (
        "--perturb" not in build_commands(clean, tmp_path / "run", tmp_path / "p.yaml")["harness"]
    )
    noisy = replace(
        clean,
        sequence=replace(clean.sequence, perturb={"scan_drop": {"fraction": 0.25}}),
        iteration=3,
        seed=3,
    )
    harness = build_commands(noisy, tmp_path / "run", tmp_path / "p.yaml")["harness"]
    args = player.build_parser().parse_args(harness[3 : harness.index("--recorder-args")])
    assert player.perturbation(args).canonical() == {"scan_drop": {"fraction": 0.25}}
    assert (args.perturb_seed, args.perturb_iteration) == (3, 3)


def test_a_bad_perturbation_is_one_line(tmp_path: Path) -> None:
    from slam_bench.datasets.synthetic import SyntheticOptions, generate

    seq = generate(tmp_path / "seq", SyntheticOptions(length=1.0, beams=90))
    env = {**os.environ, "PYTHONPATH": str(REPO), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = subprocess.run(
        [sys.executable, "-m", "slam_bench.nodes.harness", "--sequence", str(seq.bag)]
        + ["--perturb", '{"scan_drop": {"fraction": 2}}']
        + ["--recorder-args", json.dumps(["--output-dir", str(tmp_path / "run")])],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode != 0
    last = proc.stderr.strip().splitlines()[-1]
    assert last == "harness: error: --perturb.scan_drop.fraction: must be within [0, 1], got 2", (
        proc.stderr
    )
