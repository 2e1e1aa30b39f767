"""`slam-bench evaluate` with any of its inputs, in process (cli.main): a map alone, a trajectory
alone (with its reference and/or relations), both, and several trajectories against one
reference as a table; and the combinations that have nothing to compute."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest
from evaluate_inputs import write_inputs

from slam_bench.cli.evaluate_table import TABLE_CSV
from slam_bench.cli.main import main
from slam_bench.metrics.evaluate import NO_MAP_NOTE
from slam_bench.results import layout

MAP_TXT = (layout.OCCUPIED_TXT, layout.CORNERS_TXT, layout.ENCLOSED_TXT)


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, Path]:
    return write_inputs(tmp_path)


def _metrics(folder: Path) -> dict:
    return json.loads((folder / layout.METRICS_JSON).read_text())


def test_map_alone(inputs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["evaluate", "--map", str(inputs["map"]), "--out", str(out)]) == 0
    m = _metrics(out)
    assert m["ate_rmse"] is None and m["rpe"] is None and m["relations"] is None
    assert all(m[k] is not None for k in ("occupied_proportion", "corners", "enclosed_areas"))
    assert all((out / name).is_file() for name in MAP_TXT)
    assert not (out / layout.RMSE_TXT).exists()


@pytest.mark.parametrize("with_ref, with_rels", [(True, False), (False, True), (True, True)])
def test_trajectory_without_a_map(
    inputs: dict[str, Path], tmp_path: Path, with_ref: bool, with_rels: bool
) -> None:
    out = tmp_path / "out"
    args = [
        "evaluate",
        "--trajectory",
        str(inputs["est"]),
        "--out",
        str(out),
        "--alignment",
        "none",
    ]
    args += ["--reference", str(inputs["ref"])] if with_ref else []
    args += ["--relations", str(inputs["rels"])] if with_rels else []
    assert main(args) == 0
    m = _metrics(out)
    assert (m["ate_rmse"] == pytest.approx(0.5)) if with_ref else m["ate_rmse"] is None
    assert (m["relations"] is not None) == with_rels
    assert all(m[k] is None for k in ("occupied_proportion", "corners", "enclosed_areas"))
    assert NO_MAP_NOTE in m["notes"]
    assert not any((out / name).exists() for name in MAP_TXT)
    assert set(m["parameters"]) == ({"ate", "rpe"} if with_ref else set()) | (
        {"relations"} if with_rels else set()
    )


def test_map_and_trajectory(inputs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert (
        main(
            [
                "evaluate",
                "--map",
                str(inputs["map"]),
                "--trajectory",
                str(inputs["est"]),
                "--reference",
                str(inputs["ref"]),
                "--alignment",
                "none",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    m = _metrics(out)
    assert m["ate_rmse"] == pytest.approx(0.5) and m["corners"] is not None
    assert NO_MAP_NOTE not in m["notes"]


def test_several_trajectories_make_a_table(
    inputs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "b"
    other.mkdir()
    shutil.copy(inputs["est"], other / "est.tum")  # the same stem twice: est, est-2
    out = tmp_path / "out"
    assert (
        main(
            [
                "evaluate",
                "--trajectory",
                str(inputs["est"]),
                str(other / "est.tum"),
                str(inputs["ref"]),
                "--reference",
                str(inputs["ref"]),
                "--relations",
                str(inputs["rels"]),
                "--map",
                str(inputs["map"]),
                "--alignment",
                "none",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].split()[:3] == ["trajectory", "ate_rmse", "ate_mean"]
    rows = list(csv.DictReader((out / TABLE_CSV).open()))
    assert [r["trajectory"] for r in rows] == ["est", "est-2", "ref"]
    assert [float(r["ate_rmse"]) for r in rows] == pytest.approx([0.5, 0.5, 0.0], abs=1e-9)
    assert [int(r["rel_used"]) for r in rows] == [3, 3, 3]
    for name in ("est", "est-2", "ref"):
        m = _metrics(out / name)
        assert m["ate"]["n_matched"] == 80 and m["corners"] is None
    assert _metrics(out)["corners"] is not None  # the map once, in DIR itself
    assert printed[1].split()[0] == "est" and any(line.startswith("map: ") for line in printed)


def test_a_bad_trajectory_among_several_writes_nothing(
    inputs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.tum"
    bad.write_text("not a TUM line\n")
    out = tmp_path / "out"
    assert (
        main(
            [
                "evaluate",
                "--trajectory",
                str(inputs["est"]),
                str(bad),
                "--reference",
                str(inputs["ref"]),
                "--out",
                str(out),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.tum" in err[0]
    assert not out.exists()


@pytest.mark.parametrize(
    "args, problem",
    [
        ([], "nothing to evaluate"),
        (["--trajectory", "{est}"], "a trajectory alone has no metric"),
        (["--reference", "{ref}"], "needs a trajectory"),
        (["--trajectory", "{est}", "{est}"], "several trajectories need a reference"),
    ],
)
def test_inputs_with_nothing_to_compute(
    inputs: dict[str, Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    args: list[str],
    problem: str,
) -> None:
    given = [a.format(est=inputs["est"], ref=inputs["ref"]) for a in args]
    assert main(["evaluate", *given, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and problem in err[0]
