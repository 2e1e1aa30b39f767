"""The report as a person opens it: headless Chromium on file://, no server, no network.

The real case runs `slam-bench orchestrate` on a tiny config (a 12 m synthetic sequence,
odom_slam, 2 iterations) and opens the report it built; the fixture case opens the report of
test/support/report_fixture.py (3 algorithms, a failed run, a sequence without reference). Both
check: no console error, every image loaded, the RMSE table shows the numbers of results.json; both
save screenshots inside the results folder (a stable path under the temp dir) and print them.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import report_fixture as fx
from browser import HeadlessChromium, chromium_path

from slam_bench.report.build import build_report
from slam_bench.results import layout

REPO = Path(__file__).resolve().parents[2]
OUT = Path(
    os.environ.get(
        "SLAM_BENCH_BROWSER_OUT", Path(tempfile.gettempdir()) / "slam_bench-report-browser"
    )
)
TINY_CONFIG = """\
# written by test/e2e/test_report_browser_e2e.py: the smallest real benchmark
iterations: 2
jobs: 2
sequences:
  - name: synth-tiny
    synthetic:
      length: 12
      seed: 1
algorithms:
  - name: odom_slam
    builtin: odom_slam
"""
CELL_RE = re.compile(
    r"^(?P<mean>[-\d.e+]+|—)(?: ± (?P<std>[-\d.e+]+))? \(n (?P<n>\d+)/(?P<tot>\d+)\)"
)

IMAGES_JS = """JSON.stringify(Array.from(document.images).map(
  i => ({src: i.getAttribute('src'), complete: i.complete, w: i.naturalWidth})))"""
RMSE_JS = """JSON.stringify((() => {
  const t = document.getElementById('rmse-table');
  if (!t) return null;
  const algs = Array.from(t.querySelectorAll('thead th')).slice(1).map(th => th.textContent);
  return Array.from(t.querySelectorAll('tbody tr')).map(tr => ({
    sequence: tr.querySelector('th').textContent,
    cells: Array.from(tr.querySelectorAll('td')).map((td, k) => ({
      algorithm: algs[k], text: td.textContent.replace(' ★', '').trim(),
      best: td.classList.contains('best')}))}));
})())"""

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.skipif(
        chromium_path() is None, reason="chromium is not installed (scripts/setup-env.sh)"
    ),
]


@pytest.fixture(scope="module")
def real_results() -> Path:
    """A fresh real benchmark: slam-bench orchestrate on the tiny config."""
    base = OUT / "real"
    shutil.rmtree(base, ignore_errors=True)
    base.mkdir(parents=True)
    config = base / "tiny.yaml"
    config.write_text(TINY_CONFIG)
    results = base / "results"
    proc = subprocess.run(
        [sys.executable, "-m", "slam_bench", "orchestrate", str(config), "--output", str(results)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=900,
        env={**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
    )
    assert proc.returncode == 0, (
        f"orchestrate failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    )
    assert (results / layout.REPORT_DIR / "index.html").is_file(), proc.stdout[-3000:]
    return results


@pytest.fixture(scope="module")
def fixture_results() -> Path:
    results = OUT / "fixture" / "results"
    shutil.rmtree(results.parent, ignore_errors=True)
    fx.write_results(results)
    build_report(results)
    return results


def expected_rmse(results: Path) -> dict[tuple[str, str], tuple[list[float], int]]:
    """(sequence, algorithm) -> (ATE RMSE of the ok runs, number of runs), from results.json."""
    doc = json.loads((results / layout.RESULTS_JSON).read_text())
    out: dict[tuple[str, str], tuple[list[float], int]] = {}
    for r in doc["runs"]:
        if not doc["sequences"].get(r["sequence"], {}).get("has_reference"):
            continue
        vals, total = out.get((r["sequence"], r["algorithm"]), ([], 0))
        v = (r.get("metrics") or {}).get("ate_rmse")
        if r["status"] == "ok" and isinstance(v, (int, float)):
            vals = [*vals, float(v)]
        out[(r["sequence"], r["algorithm"])] = (vals, total + 1)
    return out


def check_in_browser(results: Path, capsys: pytest.CaptureFixture) -> None:
    report = results / layout.REPORT_DIR
    index = report / "index.html"
    with HeadlessChromium() as browser:
        browser.open(index.as_uri())
        images = json.loads(browser.evaluate(IMAGES_JS))
        rows = json.loads(browser.evaluate(RMSE_JS))
        errors = browser.errors()
        shot = browser.screenshot(report / "screenshot.png")
        full = browser.screenshot(report / "screenshot-full.png", full_page=True)
        run_pages = sorted((report / "runs").rglob("*.html"))
        browser.open(run_pages[0].as_uri())
        run_images = json.loads(browser.evaluate(IMAGES_JS))
        run_errors = browser.errors()
        browser.screenshot(report / "screenshot-run.png", full_page=True)
    with capsys.disabled():
        print(f"\nreport screenshots: {shot}\n                    {full}")
    assert errors == [], errors
    assert run_errors == [], run_errors
    assert len(images) >= 6, images  # maps, 4 metric plots, trajectories
    for img in images + run_images:
        assert img["complete"] and img["w"] > 0, f"image did not load: {img['src']}"

    expected = expected_rmse(results)
    assert rows is not None, "no RMSE table although a sequence has a reference"
    seen = set()
    for row in rows:
        for cell in row["cells"]:
            key = (row["sequence"], cell["algorithm"])
            vals, total = expected[key]
            m = CELL_RE.match(cell["text"])
            assert m, cell["text"]
            assert (int(m["n"]), int(m["tot"])) == (len(vals), total), cell["text"]
            if vals:
                digits = len(m["mean"].split(".")[1]) if "." in m["mean"] else 0
                tol = 0.51 * 10**-digits + 1e-12
                mean, std = np.mean(vals), np.std(vals, ddof=1) if len(vals) > 1 else 0.0
                assert float(m["mean"]) == pytest.approx(mean, abs=max(tol, 5e-4 * mean))
                if len(vals) > 1:
                    assert float(m["std"]) == pytest.approx(std, abs=max(tol, 5e-3 * std))
            seen.add(key)
    assert seen == set(expected)


def test_report_of_a_real_benchmark_in_chromium(real_results, capsys):
    check_in_browser(real_results, capsys)


def test_report_of_the_fixture_folder_in_chromium(fixture_results, capsys):
    check_in_browser(fixture_results, capsys)
