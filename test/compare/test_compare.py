"""slam_bench.compare in process: the significance test chosen, the thresholds file's checks,
the gate's verdicts, the three outputs and `slam-bench compare`'s exit codes. Results folders
are written with chosen numbers (compare_folders.py); real runs: test_compare_e2e.py."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from compare_folders import ok, write_folder
from junit_schema import check_junit
from report_fixture import write_results

from slam_bench.cli.main import main
from slam_bench.compare.comparison import FAILED, PASSED, SKIPPED, compare_results
from slam_bench.compare.keys import HIGHER, LOWER, info, run_values
from slam_bench.compare.outputs import HTML, JUNIT, MARKDOWN, compare_folders
from slam_bench.compare.significance import MANN_WHITNEY, NO_SPREAD, NONE, WELCH, significance
from slam_bench.compare.thresholds import load_thresholds, parse_thresholds
from slam_bench.errors import ConfigError
from slam_bench.report.loading import RunRecord, load_results
from slam_bench.results import layout

CELL = ("synth", "tiny_slam")
ODOM = ("synth", "odom_slam")


def _thresholds(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "thresholds.yaml"
    path.write_text(text)
    return path


def _compare(tmp_path: Path, base: dict, cand: dict, thresholds: str):
    b = write_folder(tmp_path / "base", base)
    c = write_folder(tmp_path / "cand", cand)
    return compare_results(
        load_results(b), load_results(c), load_thresholds(_thresholds(tmp_path, thresholds))
    )


def _verdict(comparison, cell: tuple[str, str], key: str):
    [row] = [
        r
        for c in comparison.cells
        if (c.sequence, c.algorithm) == cell
        for r in c.rows
        if r.key == key
    ]
    return row.verdict


# --- significance --------------------------------------------------------------------------


def test_fewer_than_two_runs_are_not_tested() -> None:
    s = significance([1.0], [2.0, 3.0])
    assert s.test == NONE and s.significant is None and s.p_value is None


def test_runs_without_spread_are_exact() -> None:
    same = significance([0.5, 0.5], [0.5, 0.5])
    assert same.test == NO_SPREAD and same.significant is False and same.p_value == 1.0
    differ = significance([0.5, 0.5], [0.7, 0.7])
    assert differ.test == NO_SPREAD and differ.significant is True


def test_few_runs_use_the_exact_rank_test_and_say_its_smallest_p() -> None:
    s = significance([1.0, 1.1, 1.2], [2.0, 2.1, 2.2])
    assert s.test == MANN_WHITNEY
    assert s.p_value == pytest.approx(0.1) and s.min_p == pytest.approx(0.1)
    assert s.significant is False  # 3 + 3 runs cannot reach p < 0.05
    tied = significance([1.0, 1.0, 1.2], [1.0, 2.1, 2.2])  # ties: exact permutation
    assert tied.test == MANN_WHITNEY and tied.p_value is not None and 0 < tied.p_value <= 1


def test_five_runs_a_side_use_welch() -> None:
    s = significance([1.0, 1.1, 1.2, 1.05, 1.15], [2.0, 2.1, 2.2, 2.05, 2.15, 2.1])
    assert s.test == WELCH and s.significant is True
    assert s.p_value is not None and s.p_value < 1e-6


# --- keys ----------------------------------------------------------------------------------


def test_every_numeric_leaf_is_a_metric_but_the_inputs_are_not() -> None:
    run = RunRecord(
        "s",
        "a",
        1,
        layout.STATUS_OK,
        None,
        Path("s/a/run-1"),
        metrics={
            "ate_rmse": 0.1,
            "ate": {"rmse": 0.1, "transform": {"x": 1.0}},
            "parameters": {"ate": {"max_gap_s": 0.5}},
            "notes": ["n"],
            "final_trajectory": {"ate": {"rmse": 0.2}},
            "flag": True,
        },
        resources={
            "cpu_seconds": 3.0,
            "cpu_percent": [[0, 1]],
            "rate": 0.0,
            "per_scan_latency_ms": {"median": 1.5},
        },
        wall_time_s=1.0,
    )
    values = run_values(run)
    assert values == {
        "ate_rmse": 0.1,
        "ate.rmse": 0.1,
        "final_trajectory.ate.rmse": 0.2,
        "cpu_seconds": 3.0,
        "per_scan_latency_ms.median": 1.5,
    }
    assert info("final_trajectory.ate.rmse").direction == LOWER  # an error of a trajectory metric
    assert info("ate.n_matched").direction is None
    assert info("real_time_factor").direction == HIGHER


# --- the thresholds file -------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, key, problem",
    [
        ("thresholds:\n  - metric: ate_rmse\n    relativ: 0.1\n", "thresholds[0]", "'relative'"),
        ("thresholds:\n  - relative: 0.1\n", "thresholds[0]", "missing 'metric'"),
        ("thresholds:\n  - metric: ate_rmse\n", "thresholds[0]", "needs a limit"),
        ("thresholds:\n  - metric: ate_rmse\n    absolute: -1\n", "thresholds[0].absolute", ">= 0"),
        (
            "thresholds:\n  - metric: ate_rmse\n    relative: .inf\n",
            "thresholds[0].relative",
            "finite",
        ),
        (
            "thresholds:\n  - metric: ate_rmse\n    absolute: 1\n    direction: down\n",
            "thresholds[0].direction",
            "lower, higher",
        ),
        (
            "thresholds:\n  - metric: ate_rmse\n    absolute: 1\n    significant: yes please\n",
            "thresholds[0].significant",
            "true or false",
        ),
        (
            "thresholds:\n"
            "  - {metric: ate_rmse, absolute: 1}\n"
            "  - {metric: ate_rmse, relative: 1}\n",
            "thresholds[1]",
            "same metric",
        ),
        ("alpha: 2\n", "alpha", "between 0 and 1"),
        ("thresholds: {metric: ate_rmse}\n", "thresholds", "list"),
        ("- metric: ate_rmse\n", "thresholds.yaml", "mapping"),
        ("thresholds: [\n", "thresholds.yaml", "invalid YAML"),
        ("treshold: []\n", "top level", "'thresholds'"),
    ],
)
def test_a_bad_thresholds_file_is_one_line_naming_file_and_key(
    tmp_path: Path, text: str, key: str, problem: str
) -> None:
    with pytest.raises(ConfigError) as err:
        load_thresholds(_thresholds(tmp_path, text))
    message = str(err.value)
    assert "\n" not in message and "thresholds.yaml" in message
    assert key in message and problem in message


def test_a_missing_thresholds_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_thresholds(tmp_path / "none.yaml")


def test_names_neither_folder_has_are_typos(tmp_path: Path) -> None:
    for text, hint in (
        ("{metric: ate_rmes, relative: 0.1}", "did you mean 'ate_rmse'"),
        ("{metric: ate_rmse, relative: 0.1, algorithm: tiny_slm}", "did you mean 'tiny_slam'"),
    ):
        with pytest.raises(ConfigError) as err:
            _compare(tmp_path, {CELL: [ok(0.1)]}, {CELL: [ok(0.1)]}, f"thresholds: [{text}]")
        assert "neither results folder" in str(err.value) and hint in str(err.value)


def test_a_metric_without_a_better_side_needs_a_direction(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as err:
        _compare(
            tmp_path,
            {CELL: [ok(0.1)]},
            {CELL: [ok(0.1)]},
            "thresholds: [{metric: per_scan_latency_ms.n, absolute: 1}]",
        )
    assert "thresholds[0].direction: 'per_scan_latency_ms.n' has no known better side" in str(
        err.value
    )


def test_the_most_specific_entry_applies() -> None:
    t = parse_thresholds(
        {
            "thresholds": [
                {"metric": "cpu_seconds", "relative": 0.1},
                {"metric": "cpu_seconds", "relative": 0.5, "algorithm": "tiny_slam"},
                {
                    "metric": "cpu_seconds",
                    "relative": 0.9,
                    "sequence": "s",
                    "algorithm": "tiny_slam",
                },
            ]
        }
    )
    relative = {
        (seq, alg): getattr(t.for_check(seq, alg, "cpu_seconds"), "relative", None)
        for seq, alg in [("s", "tiny_slam"), ("other", "tiny_slam"), ("s", "hector_slam")]
    }
    assert relative == {
        ("s", "tiny_slam"): 0.9,
        ("other", "tiny_slam"): 0.5,
        ("s", "hector_slam"): 0.1,
    }
    assert t.for_check("s", "hector_slam", "ate_rmse") is None


# --- verdicts ------------------------------------------------------------------------------


def test_relative_and_absolute_limits(tmp_path: Path) -> None:
    base = {CELL: [ok(0.100), ok(0.102)]}
    cand = {CELL: [ok(0.112), ok(0.114)]}  # 12 % worse, by 0.012
    for limits, status in (
        ("relative: 0.1", FAILED),
        ("relative: 0.2", PASSED),
        ("absolute: 0.01", FAILED),
        ("absolute: 0.02", PASSED),
        ("relative: 0.1, absolute: 0.02", PASSED),  # the larger allowance
        ("relative: 0.1, absolute: 0.005", FAILED),
    ):
        c = _compare(
            tmp_path / limits.replace(" ", ""),
            base,
            cand,
            f"thresholds: [{{metric: ate_rmse, {limits}}}]",
        )
        assert _verdict(c, CELL, "ate_rmse").status == status, limits
        assert c.exit_code == (1 if status == FAILED else 0)


def test_better_is_never_a_failure_and_higher_is_better_where_said(tmp_path: Path) -> None:
    c = _compare(
        tmp_path,
        {CELL: [ok(0.2), ok(0.2)]},
        {CELL: [ok(0.1), ok(0.1)]},
        "thresholds: [{metric: ate_rmse, absolute: 0},"
        " {metric: corners, absolute: 0, direction: higher}]",
    )
    assert _verdict(c, CELL, "ate_rmse").status == PASSED
    assert _verdict(c, CELL, "corners").status == PASSED  # equal is not worse
    c = _compare(
        tmp_path / "2",
        {CELL: [ok(0.2), ok(0.2)]},
        {CELL: [ok(0.3), ok(0.3)]},
        "thresholds: [{metric: ate_rmse, absolute: 0, direction: higher}]",
    )
    assert _verdict(c, CELL, "ate_rmse").status == PASSED


def test_significant_true_spares_a_difference_within_the_noise(tmp_path: Path) -> None:
    base = {CELL: [ok(0.1, cpu=1.0), ok(0.1, cpu=2.0)]}
    cand = {CELL: [ok(0.1, cpu=1.5), ok(0.1, cpu=2.5)]}
    c = _compare(tmp_path, base, cand, "thresholds: [{metric: cpu_seconds, relative: 0.1}]")
    assert _verdict(c, CELL, "cpu_seconds").status == FAILED
    c = _compare(
        tmp_path / "2",
        base,
        cand,
        "thresholds: [{metric: cpu_seconds, relative: 0.1, significant: true}]",
    )
    v = _verdict(c, CELL, "cpu_seconds")
    assert v.status == PASSED and "not significant" in v.message


def test_missing_values_and_cells(tmp_path: Path) -> None:
    base = {CELL: [ok(0.1), ok(0.1)], ODOM: [ok(0.3), ok(0.3)]}
    cand = {CELL: [None, None], ("other", "tiny_slam"): [ok(0.1)]}
    c = _compare(
        tmp_path,
        base,
        cand,
        "thresholds: [{metric: ate_rmse, relative: 0.1}, {metric: ok_fraction, absolute: 0}]",
    )
    assert _verdict(c, CELL, "ate_rmse").status == FAILED  # every candidate run failed
    assert "no value" in _verdict(c, CELL, "ate_rmse").message
    assert _verdict(c, CELL, "ok_fraction").status == FAILED
    assert _verdict(c, ODOM, "ate_rmse").message == "not run in the candidate"
    assert _verdict(c, ("other", "tiny_slam"), "ate_rmse").status == SKIPPED


def test_changed_metric_parameters_are_said(tmp_path: Path) -> None:
    se2: dict[str, Any] = {"parameters": {"ate": {"alignment": "se2", "max_gap_s": 0.5}}}
    none: dict[str, Any] = {"parameters": {"ate": {"alignment": "none", "max_gap_s": 0.5}}}
    b = write_folder(tmp_path / "base", {CELL: [ok(0.1, **se2)]})
    c = write_folder(tmp_path / "cand", {CELL: [ok(0.1, **none)]})
    comparison, out = compare_folders(b, c, None)
    assert comparison.cells[0].parameter_changes == ["ate.alignment: 'se2' → 'none'"]
    assert "metric parameters differ" in (out / MARKDOWN).read_text()
    assert "ate.alignment: &#x27;se2&#x27; → &#x27;none&#x27;" in (out / HTML).read_text()


def test_a_metric_only_one_run_set_has_is_compared_when_both_have_it(tmp_path: Path) -> None:
    extra: dict[str, Any] = {"final_trajectory": {"ate": {"rmse": 0.05}}}
    c = _compare(
        tmp_path,
        {CELL: [ok(0.1, **extra), ok(0.1, **extra)]},
        {CELL: [ok(0.1, final_trajectory={"ate": {"rmse": 0.09}})] * 2},
        "thresholds: [{metric: final_trajectory.ate.rmse, relative: 0.2}]",
    )
    assert _verdict(c, CELL, "final_trajectory.ate.rmse").status == FAILED


# --- outputs and the command ---------------------------------------------------------------


def test_outputs_say_the_same_and_junit_is_valid(tmp_path: Path) -> None:
    base = write_folder(tmp_path / "base", {CELL: [ok(0.1), ok(0.1)], ODOM: [ok(0.3)] * 2})
    cand = write_folder(tmp_path / "cand", {CELL: [ok(0.2), ok(0.2)], ODOM: [ok(0.3)] * 2})
    thresholds = _thresholds(
        tmp_path,
        "thresholds: [{metric: ate_rmse, relative: 0.1}, {metric: cpu_seconds, relative: 0.5}]",
    )
    comparison, out = compare_folders(base, cand, thresholds)
    assert out == cand / layout.COMPARE_DIR and comparison.exit_code == 1
    root = check_junit((out / JUNIT).read_text())
    assert root.get("tests") == "4" and root.get("failures") == "1"
    [failure] = root.iter("failure")
    case = next(c for c in root.iter("testcase") if c.find("failure") is not None)
    assert case.get("name") == "ate_rmse"
    assert case.get("classname") == "slam_bench.compare.synth.tiny_slam"
    assert "worse by 0.1" in failure.get("message", "")
    md = (out / MARKDOWN).read_text()
    assert md.startswith("## slam-bench compare: ❌ 1 of 4 gated checks failed")
    fail_line = next(line for line in md.splitlines() if "**FAIL**" in line)
    assert "| synth | tiny_slam | ATE RMSE [m] |" in fail_line and "+100.0 %" in fail_line
    assert "Mann–Whitney U" in md  # the method is named
    html = (out / HTML).read_text()
    assert 'data-verdict="failed"' in html and "ATE RMSE" in html


def test_a_long_comparison_folds_the_other_metrics_away(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from slam_bench.compare import markdown

    base = write_folder(tmp_path / "base", {CELL: [ok(0.1)]})
    cand = write_folder(tmp_path / "cand", {CELL: [ok(0.2)]})
    _, out = compare_folders(base, cand, None)
    full = (out / MARKDOWN).read_text()
    assert "<details>" in full and "per_scan_latency_ms.n" in full
    monkeypatch.setattr(markdown, "MAX_CHARS", len(full) - 10)
    _, out = compare_folders(base, cand, None)
    short = (out / MARKDOWN).read_text()
    assert "<details>" not in short and "per_scan_latency_ms.n" not in short
    assert "more metrics both sides have are on the HTML" in short


def test_no_thresholds_gates_nothing(tmp_path: Path) -> None:
    base = write_folder(tmp_path / "base", {CELL: [ok(0.1)]})
    cand = write_folder(tmp_path / "cand", {CELL: [ok(9.0)]})
    comparison, out = compare_folders(base, cand, None, tmp_path / "out")
    assert comparison.exit_code == 0 and not comparison.verdicts
    root = check_junit((out / JUNIT).read_text())
    assert root.get("tests") == "0"
    assert "no thresholds: nothing gated" in (out / MARKDOWN).read_text()


def test_maps_of_both_sides_at_one_scale(tmp_path: Path) -> None:
    base = write_results(tmp_path / "base", seed=7)
    cand = write_results(tmp_path / "cand", seed=8)
    _, out = compare_folders(base, cand, None)
    html = (out / HTML).read_text()
    img = out / "img" / "maps" / "synthetic_stata"
    assert (img / "tiny_slam-baseline.png").is_file()
    assert (img / "tiny_slam-candidate.png").is_file()
    assert html.count('data-side="baseline"') == html.count('data-side="candidate"') > 0


def test_the_command_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = write_folder(tmp_path / "base", {CELL: [ok(0.1), ok(0.1)]})
    worse = write_folder(tmp_path / "worse", {CELL: [ok(0.2), ok(0.2)]})
    same = write_folder(tmp_path / "same", {CELL: [ok(0.1), ok(0.1)]})
    thr = str(_thresholds(tmp_path, "thresholds: [{metric: ate_rmse, relative: 0.1}]"))
    assert main(["compare", str(base), str(worse), "--thresholds", thr]) == 1
    assert "FAIL synth / tiny_slam ate_rmse" in capsys.readouterr().out
    assert main(["compare", str(base), str(same), "--thresholds", thr]) == 0
    assert "all 1 gated checks passed" in capsys.readouterr().out
    before = (same / layout.COMPARE_DIR / MARKDOWN).read_text()
    (tmp_path / "bad").mkdir()
    bad = str(_thresholds(tmp_path / "bad", "thresholds: [{metric: ate_rmse}]"))
    assert main(["compare", str(base), str(same), "--thresholds", bad]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "thresholds.yaml: thresholds[0] needs a limit" in err[0]
    assert main(["compare", str(base), str(tmp_path / "nothing")]) == 2
    assert "results.json" in capsys.readouterr().err
    assert (same / layout.COMPARE_DIR / MARKDOWN).read_text() == before  # kept on bad input


def test_compare_is_a_reserved_sequence_name() -> None:
    assert layout.is_reserved_top_level("compare") and layout.is_reserved_top_level("Compare")


def test_junit_names_and_messages_are_escaped(tmp_path: Path) -> None:
    cell = ("seq<&>", 'alg"x')
    base = write_folder(tmp_path / "base", {cell: [ok(0.1)]})
    cand = write_folder(tmp_path / "cand", {cell: [ok(0.5)]})
    thr = _thresholds(tmp_path, "thresholds: [{metric: ate_rmse, absolute: 0}]")
    _, out = compare_folders(base, cand, thr)
    root = check_junit((out / JUNIT).read_text())
    suite = root.find("testsuite")
    assert suite is not None and suite.get("name") == 'seq<&> / alg"x'
    assert root.get("failures") == "1"


def test_orchestrate_gate_flags_are_checked_before_anything_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = Path(__file__).resolve().parents[2] / "examples" / "ci" / "benchmark.yaml"
    (tmp_path / "typo").mkdir()
    base = write_folder(tmp_path / "base", {CELL: [ok(0.1)]})
    thr = str(_thresholds(tmp_path, "thresholds: [{metric: ate_rmse, relative: 0.1}]"))
    out = tmp_path / "out"
    for args, problem in (
        (["--thresholds", thr], "--thresholds needs --baseline DIR"),
        (["--baseline", str(out)], "is the --output folder"),
        (["--baseline", str(tmp_path / "none")], "results file not found"),
        (["--baseline", str(base), "--thresholds", str(tmp_path / "no.yaml")], "does not exist"),
        (
            [
                "--baseline",
                str(base),
                "--thresholds",
                str(
                    _thresholds(tmp_path / "typo", "thresholds: [{metric: ate_rmse, relatve: 0.1}]")
                ),
            ],
            "did you mean 'relative'",
        ),
    ):
        assert main(["orchestrate", str(config), "--output", str(out), *args]) == 2, args
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and problem in err[0], (args, err)
        assert not out.exists()
