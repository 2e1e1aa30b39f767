"""Issue 26 item 6: Schemathesis generates requests from the service's own OpenAPI document and
sends them to a real `slam-bench serve` on loopback, over every operation, once with an API
token and once without: no reply may be a 5xx, and every reply must be one the document
describes (status code, content type, headers, body schema; the allowed methods of a 405),
auth must not be ignored where it is declared, and schema-invalid requests must be refused.

Left out: positive_data_acceptance (a schema-valid job or upload is accepted). A JSON schema
cannot say which library files exist or what a readable laser log is, so generated jobs and
uploads are refused, rightly, with a 422.

One job exists before the run (it fails at once: its sequence is no laser log), so the job
routes answer 200 (its snapshot, its event stream, its results download) and 409 (cancel)
as well as 404. The examples per operation (30, with a fixed seed) bound the test's time;
SLAM_BENCH_SCHEMATHESIS_EXAMPLES and SLAM_BENCH_SCHEMATHESIS_SEED change them."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from service_fixture import make_data
from service_server import ServiceProcess

from slam_bench.service.auth import Credentials

pytestmark = pytest.mark.e2e

EXAMPLES = int(os.environ.get("SLAM_BENCH_SCHEMATHESIS_EXAMPLES", "30"))
SEED = os.environ.get("SLAM_BENCH_SCHEMATHESIS_SEED", "26")
CHECKS_LEFT_OUT = "positive_data_acceptance"
ST = Path(sys.executable).with_name("st")
ACCESS = re.compile(r'^INFO: +127\.0\.0\.1:\d+ - "[A-Z]+ ', re.MULTILINE)


def _failed_job(server: ServiceProcess, token: str) -> int:
    auth = {"Authorization": f"Bearer {token}"}
    job = {
        "iterations": 1,
        "sequences": [{"name": "broken", "path": "library/broken.log"}],
        "algorithms": ["odom_slam"],
    }
    with httpx.Client(base_url=server.url, headers=auth, timeout=60) as c:
        res = c.post("/api/jobs", json=job)
        assert res.status_code == 201, res.text
        job_id = int(res.json()["id"])
        deadline = time.monotonic() + 60
        while c.get(f"/api/jobs/{job_id}").json()["job"]["state"] != "failed":
            assert time.monotonic() < deadline, server.log()
            time.sleep(0.3)
    return job_id


def _requests_served(server: ServiceProcess) -> int:
    """uvicorn's access log lines so far: every request the server answered."""
    log = server.data / f"server-{server.starts}.log"
    return len(ACCESS.findall(log.read_text(errors="replace")))


def _schemathesis(server: ServiceProcess, work: Path, name: str, headers: list[str]) -> int:
    """Runs `st run`; returns the number of requests the server answered meanwhile."""
    har = work / f"{name}.har.json"
    before = _requests_served(server)
    argv = [
        str(ST),
        "run",
        f"{server.url}/openapi.json",
        "--checks",
        "all",
        "--exclude-checks",
        CHECKS_LEFT_OUT,
        "--max-examples",
        str(EXAMPLES),
        "--seed",
        SEED,
        "--workers",
        "1",
        "--request-timeout",
        "30",
        "--generation-database",
        "none",
        "--no-color",
        "--report",
        "har",
        "--report-har-path",
        str(har),
        *headers,
    ]
    out = subprocess.run(
        argv, cwd=work, capture_output=True, text=True, timeout=300, env={**os.environ}
    )
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-6000:]
    generated = re.search(r"(\d+) generated, (\d+) passed", text)
    assert generated and generated[1] == generated[2], text[-3000:]
    operations = re.search(r"Tested: (\d+)", text)
    assert operations and int(operations[1]) == 10, text[-3000:]  # every API operation
    cases = len(json.loads(har.read_text())["log"]["entries"])  # one per test case
    requests = _requests_served(server) - before
    assert requests >= cases == int(generated[1])
    print(f"schemathesis {name}: {cases} test cases, {requests} requests, 0 failures")
    return requests


def test_schemathesis_finds_no_server_error_and_no_reply_outside_the_schema(
    tmp_path: Path,
) -> None:
    data = make_data(tmp_path)
    (data / "library" / "broken.log").write_text("no laser log\n")
    (data / "service.yaml").write_text("domain_base: 93\n")
    token = Credentials(data).add_token("alice")
    server = ServiceProcess(data).start()
    try:
        _failed_job(server, token)
        with_token = _schemathesis(
            server, tmp_path, "with-token", ["--header", f"Authorization: Bearer {token}"]
        )
        without = _schemathesis(server, tmp_path, "without-credentials", [])
        assert with_token > 100 and without > 100
        log = server.log()
    finally:
        server.stop()
    full_log = "".join(p.read_text(errors="replace") for p in data.glob("server-*.log"))
    assert "Traceback" not in full_log and " 500 " not in full_log, log
    # Hundreds of generated uploads, every one refused: none kept, no staging folder left.
    assert [p.name for p in (data / "uploads").iterdir()] in ([], [".incoming"])
    assert not any((data / "uploads" / ".incoming").glob("*"))
