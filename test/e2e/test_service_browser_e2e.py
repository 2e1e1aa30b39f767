"""The service as a person uses it: a real `slam-bench serve` on loopback and headless Chromium.

The browser logs in through the form, uploads a short synthetic sequence (bag + reference)
through the upload form, ticks it and two built-ins, submits two iterations, and watches the
live page: the table of runs must change by itself (server-sent events) with live topic
values. Once a run has finished the server is killed with SIGKILL mid-job and started again:
the page reconnects by itself, the job resumes (`orchestrate --resume`), the finished run is
reused rather than lost, and the browser opens the finished report (no console error, the RMSE
table there). The live page's screenshot is saved beside the service folder and printed.
ROS_DOMAIN_IDs from 86 (this file's: domain_base of the service's jobs).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from browser import HeadlessChromium, chromium_path
from service_server import ServiceProcess, add_user

from slam_bench.datasets.synthetic import SyntheticOptions
from slam_bench.datasets.synthetic.generator import generate
from slam_bench.results import layout

DOMAIN = 86
OUT = Path(
    os.environ.get(
        "SLAM_BENCH_BROWSER_OUT", Path(tempfile.gettempdir()) / "slam_bench-service-browser"
    )
)
PASSWORD = "a long enough password"

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.skipif(
        chromium_path() is None, reason="chromium is not installed (scripts/setup-env.sh)"
    ),
]

ROWS_JS = """Array.from(document.querySelectorAll('#runs tbody tr')).map(tr =>
  ({run: tr.dataset.run, state: tr.dataset.state,
    cells: Array.from(tr.querySelectorAll('td')).map(td => td.textContent)}))"""
RUNS_JS = f"JSON.stringify({ROWS_JS})"
# The rows, read at the moment a running row shows its progress ("12 %"), else "": one read, so
# a short run that finishes between a check and a second read cannot fail the test.
RUNS_WITH_PROGRESS_JS = (
    f"(rows => rows.some(r => r.state === 'running' && r.cells[3]"
    f".endsWith(' %')) ? JSON.stringify(rows) : '')({ROWS_JS})"
)


def _runs(browser: HeadlessChromium) -> list[dict]:
    return json.loads(browser.evaluate(RUNS_JS))


def test_log_in_upload_submit_watch_live_survive_a_kill_and_open_the_report(capsys) -> None:
    shutil.rmtree(OUT, ignore_errors=True)
    data = OUT / "data"
    data.mkdir(parents=True)
    (data / "service.yaml").write_text(f"domain_base: {DOMAIN}\nmax_jobs: 1\n")
    seq = generate(OUT / "upload", SyntheticOptions(length=5.0, rate=10.0, beams=270, seed=3))
    add_user(data, "alice", PASSWORD)
    server = ServiceProcess(data).start()
    try:
        with HeadlessChromium(timeout_s=120) as b:
            b.open(f"{server.url}/login")
            b.evaluate(f"""document.getElementById('user').value = 'alice';
                document.getElementById('password').value = {json.dumps(PASSWORD)};
                document.getElementById('login-form').submit(); true""")
            b.wait_for(
                "location.pathname === '/' && document.getElementById('upload-form')"
                " !== null && document.readyState === 'complete'"
            )
            assert "alice" in b.evaluate("document.querySelector('.who').textContent")

            b.evaluate("document.getElementById('upload-name').value = 'office'; true")
            b.set_file("document.getElementById('upload-log')", seq.bag)
            b.set_file("document.getElementById('upload-reference')", seq.ground_truth_tum)
            b.evaluate("document.getElementById('upload-submit').click(); true")
            message = b.wait_for(
                "(t => t.startsWith('accepted') || t.includes(':') &&"
                " !t.startsWith('uploading') ? t : '')(document"
                ".getElementById('upload-message').textContent)",
                120,
            )
            assert message.startswith("accepted uploads/office"), message

            b.wait_for(
                "document.querySelector('.pick-sequence[value=\"uploads/office\"]') !== null"
            )
            b.wait_for("document.querySelectorAll('.pick-algorithm').length > 0")
            b.evaluate("""document.querySelector('.pick-sequence[value="uploads/office"]').click();
                for (const name of ['odom_slam', 'tiny_slam'])
                  document.querySelector('.pick-algorithm[value="' + name + '"]').click();
                document.getElementById('iterations').value = '2';
                document.getElementById('jobs').value = '2';
                document.getElementById('submit-job').click(); true""")
            b.wait_for(
                "location.pathname.startsWith('/jobs/') && document.readyState == 'complete'", 60
            )
            job_id = int(b.evaluate("location.pathname.split('/')[2]"))

            # Live: the page changes by itself, with values from the runs' topics.
            b.wait_for("document.getElementById('live-status').textContent === 'live'", 60)
            b.wait_for(
                "Array.from(document.querySelectorAll('#runs tbody tr[data-state="
                '"running"] td:nth-child(5)\')).some(td => Number(td.textContent) > 0)',
                300,
            )
            first = int(b.evaluate("document.body.dataset.updates"))
            b.wait_for(f"Number(document.body.dataset.updates) > {first}", 120)
            rows = json.loads(b.wait_for(RUNS_WITH_PROGRESS_JS, 300))  # progress, live
            live_shot = b.screenshot(OUT / "live-page.png", full_page=True)
            running = [r for r in rows if r["state"] == "running"]
            assert running and all(r["run"].startswith("office/") for r in running)
            assert any(r["cells"][3].endswith(" %") for r in running), running

            # A finished run, then SIGKILL of the server mid-job.
            b.wait_for(
                "Array.from(document.querySelectorAll('#runs tbody tr')).some("
                "tr => tr.dataset.state === 'ok')",
                600,
            )
            before = {r["run"] for r in _runs(b) if r["state"] == "ok"}
            server.kill()
            b.wait_for("document.getElementById('live-status').textContent !== 'live'", 30)
            server.start()
            done = b.wait_for(
                "['done', 'failed', 'cancelled'].includes(document"
                ".getElementById('job-state').textContent) && document"
                ".getElementById('job-state').textContent",
                900,
            )
            assert done == "done", b.evaluate("document.getElementById('job-message').textContent")
            assert b.evaluate("document.getElementById('live-status').textContent") == "finished"
            rows = _runs(b)
            assert len(rows) == 4 and all(r["state"] == "ok" for r in rows), rows
            final_shot = b.screenshot(OUT / "finished-page.png", full_page=True)
            report = b.evaluate("document.getElementById('report-link').href")
            # The kill cut the event stream and it could not reconnect while the server was
            # down: expected, and only those.
            page_errors = [
                e
                for e in b.errors()
                if not (
                    ("ERR_CONNECTION_REFUSED" in e or "ERR_INCOMPLETE_CHUNKED_ENCODING" in e)
                    and e.endswith(f"/api/jobs/{job_id}/events")
                )
            ]
            b.console.clear()

            b.open(report)
            has_rmse = b.evaluate("document.getElementById('rmse-table') !== null")
            report_errors = b.errors()
            b.screenshot(OUT / "report.png")
    finally:
        server.stop()
    with capsys.disabled():
        print(f"\nservice screenshots: {live_shot}\n                     {final_shot}")
    assert page_errors == [] and report_errors == [], (page_errors, report_errors)
    assert has_rmse
    results = json.loads(
        (data / "jobs" / str(job_id) / "results" / layout.RESULTS_JSON).read_text()
    )
    reused = {
        f"{r['sequence']}/{r['algorithm']}/run-{r['iteration']}"
        for r in results["runs"]
        if r["reused"]
    }
    assert before <= reused, (before, reused)  # finished before the kill: kept, not rerun
    assert (data / "jobs" / str(job_id) / "logs" / "attempt-2").is_dir()  # resumed once
