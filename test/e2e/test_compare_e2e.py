"""The regression gate on real benchmarks, and the CI example's commands as its workflow runs
them (examples/ci/slam-bench-gate.yml).

Three short benchmarks (a 5 m synthetic sequence, odom_slam and tiny_slam, 2 iterations,
rate 0), shared by every test of the file:
- base: the workflow's gate step as on a push to main (no baseline yet: benchmark only);
- same: the gate step as on a pull request that changes nothing: the gate must pass;
- worse: `orchestrate --baseline` with tiny_slam's matcher switched off (max_iterations 0, no
  motion sweep: its pose is odometry's), so its ATE is ~50 % worse: the gate must fail it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from browser import HeadlessChromium, chromium_path
from junit_schema import check_junit

from slam_bench.cli.main import main
from slam_bench.compare.outputs import HTML, JUNIT, MARKDOWN
from slam_bench.orchestration.config import DOMAIN_BASE_ENV
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN = 52  # this file's ROS_DOMAIN_IDs: 52, 53 (jobs 2)
REPO = Path(__file__).resolve().parents[2]
CI = REPO / "examples" / "ci"
WORKFLOW = CI / "slam-bench-gate.yml"
VENV_BIN = Path(sys.executable).parent
RUN_HERE = ("gate", "summary")  # run here exactly as the workflow runs them
NEEDS_GITHUB = ("tools", "setup", "baseline", "comment")  # the container's apt, GitHub's API
USES = ("checkout", "junit", "results", "keep-baseline")  # actions: their inputs are checked
WORSE_TINY = {"max_iterations": 0, "motion_sweep": False}


def _workflow() -> dict[str, Any]:
    return yaml.safe_load(WORKFLOW.read_text())


def _steps() -> dict[str, dict[str, Any]]:
    [job] = _workflow()["jobs"].values()
    return {s["id"]: s for s in job["steps"]}


def _env(**overrides: str | Path) -> dict[str, str]:
    env = dict(os.environ)
    env.update({k: str(v) for k, v in _workflow()["env"].items()})
    env.update({k: str(v) for k, v in overrides.items()})
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"  # the setup step's GITHUB_PATH
    env[DOMAIN_BASE_ENV] = str(DOMAIN)
    return env


def _run_step(step_id: str, **overrides: str | Path) -> subprocess.CompletedProcess:
    """The step's `run:` script under bash -eo pipefail (GitHub's default shell), from the
    repository root as on a runner."""
    script = _steps()[step_id]["run"]
    return subprocess.run(
        ["bash", "--noprofile", "--norc", "-eo", "pipefail", "-c", script],
        cwd=REPO,
        env=_env(**overrides),
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    work = tmp_path_factory.mktemp("gate")
    base = _run_step("gate", OUTPUT=work / "base", BASELINE=work / "no-baseline-yet")
    assert base.returncode == 0, base.stdout + base.stderr
    same = _run_step("gate", OUTPUT=work / "same", BASELINE=work / "base")
    summary = work / "summary.md"
    summary_step = _run_step("summary", OUTPUT=work / "same", GITHUB_STEP_SUMMARY=summary)
    doc = yaml.safe_load((CI / "benchmark.yaml").read_text())
    for alg in doc["algorithms"]:
        if alg["name"] == "tiny_slam":
            alg["parameters"] = dict(WORSE_TINY)
    worse_cfg = work / "worse.yaml"
    worse_cfg.write_text(yaml.safe_dump(doc))
    worse = subprocess.run(
        [
            str(VENV_BIN / "slam-bench"),
            "orchestrate",
            str(worse_cfg),
            "--output",
            str(work / "worse"),
            "--baseline",
            str(work / "base"),
            "--thresholds",
            str(CI / "thresholds.yaml"),
            "--no-report",
        ],
        cwd=REPO,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    return {
        "work": work,
        "base": base,
        "same": same,
        "worse": worse,
        "summary": summary,
        "summary_step": summary_step,
    }


def _cases(junit: Path) -> dict[tuple[str, str], str]:
    """(classname, name) -> passed / failure / skipped, after the schema check."""
    root = check_junit(junit.read_text())
    out = {}
    for case in root.iter("testcase"):
        kind = next((c.tag for c in case if c.tag in ("failure", "error", "skipped")), "passed")
        out[(case.get("classname", ""), case.get("name", ""))] = kind
    return out


def test_a_worse_slam_parameter_fails_the_gate(runs: dict[str, Any]) -> None:
    proc, work = runs["worse"], runs["work"]
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "FAIL synth / tiny_slam ate_rmse" in proc.stdout
    cases = _cases(work / "worse" / layout.COMPARE_DIR / JUNIT)
    assert cases[("slam_bench.compare.synth.tiny_slam", "ate_rmse")] == "failure"
    assert cases[("slam_bench.compare.synth.odom_slam", "ate_rmse")] == "passed"
    # one test case per sequence x algorithm x gated metric of the thresholds file
    gated = {
        t["metric"] for t in yaml.safe_load((CI / "thresholds.yaml").read_text())["thresholds"]
    }
    for alg in ("odom_slam", "tiny_slam"):
        assert {n for c, n in cases if c.endswith(f".{alg}")} == gated
    md = (work / "worse" / layout.COMPARE_DIR / MARKDOWN).read_text()
    assert md.startswith("## slam-bench compare: ❌")
    fail = [line for line in md.splitlines() if "**FAIL**" in line]
    assert any("| synth | tiny_slam | ATE RMSE [m] |" in line for line in fail), md


def test_an_identical_benchmark_passes_the_gate(runs: dict[str, Any]) -> None:
    proc, work = runs["same"], runs["work"]
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "gated checks passed" in proc.stdout
    cases = _cases(work / "same" / layout.COMPARE_DIR / JUNIT)
    assert cases and "failure" not in cases.values()
    md = (work / "same" / layout.COMPARE_DIR / MARKDOWN).read_text()
    assert md.startswith("## slam-bench compare: ✅")
    assert runs["summary_step"].returncode == 0 and runs["summary"].read_text() == md
    assert (work / "same" / layout.REPORT_DIR / "index.html").is_file()  # the workflow's report


def test_every_workflow_step_is_run_here_or_accounted_for(runs: dict[str, Any]) -> None:
    """A step added to the workflow must be run here or said why not; the actions' inputs
    point at what the gate step wrote."""
    steps = _steps()
    assert set(steps) == {*RUN_HERE, *NEEDS_GITHUB, *USES}
    assert all("run" in steps[s] for s in (*RUN_HERE, *NEEDS_GITHUB))
    assert all("uses" in steps[s] for s in USES)
    assert "examples/ci/benchmark-gate.sh" in steps["gate"]["run"]
    output = _workflow()["env"]["OUTPUT"]
    junit = steps["junit"]["with"]["report_paths"]
    assert junit == f"{output}/{layout.COMPARE_DIR}/{JUNIT}"
    assert (runs["work"] / "same" / Path(junit).relative_to(output)).is_file()
    for s in ("results", "keep-baseline"):
        assert steps[s]["with"]["path"].rstrip("/") == output
    assert "benchmark only" in runs["base"].stdout


def test_compare_command_on_the_real_runs(
    runs: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """In process (cli.main): the runs are real, the command need not start a process."""
    work = runs["work"]
    base = str(work / "base")
    thresholds = str(CI / "thresholds.yaml")
    assert (
        main(
            [
                "compare",
                base,
                str(work / "worse"),
                "--thresholds",
                thresholds,
                "--output",
                str(tmp_path / "w"),
            ]
        )
        == 1
    )
    assert main(["compare", base, str(work / "same"), "--output", str(tmp_path / "s")]) == 0
    assert "nothing gated" in capsys.readouterr().out  # no thresholds file
    bad = tmp_path / "bad.yaml"
    bad.write_text("thresholds:\n  - metric: ate_rmse\n    relative: -1\n")
    assert main(["compare", base, str(work / "same"), "--thresholds", str(bad)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"slam-bench compare: error: {bad}: thresholds[0].relative must be >= 0, got -1"
    )


@pytest.mark.skipif(chromium_path() is None, reason="chromium is not installed")
def test_the_comparison_page_in_chromium(runs: dict[str, Any], tmp_path: Path) -> None:
    page = runs["work"] / "worse" / layout.COMPARE_DIR / HTML
    with HeadlessChromium() as browser:
        browser.open(page.as_uri())
        assert browser.errors() == []
        state = browser.evaluate("""(() => {
            const imgs = [...document.querySelectorAll('#maps-table img')];
            return {verdict: document.querySelector('#verdict').dataset.verdict,
                    sides: imgs.map(i => i.dataset.side),
                    loaded: imgs.every(i => i.complete && i.naturalWidth > 0),
                    failed: [...document.querySelectorAll('#gate-table tr[data-status=failed]')]
                              .map(r => r.dataset.metric),
                    cells: document.querySelectorAll('div.cell').length};
        })()""")
        browser.screenshot(tmp_path / "compare.png", full_page=True)
    assert state["verdict"] == "failed" and "ate_rmse" in state["failed"]
    assert state["loaded"] and sorted(state["sides"]) == ["baseline"] * 2 + ["candidate"] * 2
    assert state["cells"] == 2
