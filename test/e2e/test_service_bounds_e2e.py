"""Issue 26: every user-sized input of a real `slam-bench serve` is bounded before it is used,
and a bad one is a one-line 4xx, never a 500 with a traceback in the log: the size of a job's
matrix (counted, never expanded), JSON nesting, multipart bodies that do not parse, job ids
beyond SQLite's int64; an upload leaves no staging folder; the login throttle believes
X-Forwarded-For only from configured proxies. One server for the whole file (its jobs never
start: they name a library file no reader accepts, so a job that got through would fail in
prepare within a second, but none is meant to get through)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from service_fixture import PASSWORD, client_for, make_data
from service_server import ServiceProcess

from slam_bench.service.auth import Credentials

pytestmark = pytest.mark.e2e

MAX_RUNS = 1000  # the default of service.yaml max_runs
BIG = 2**63  # one above SQLite's largest INTEGER


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServiceProcess]:
    data = make_data(tmp_path_factory.mktemp("bounds"))
    (data / "library" / "broken.log").write_text("no laser log\n")
    (data / "service.yaml").write_text("domain_base: 91\n")
    proc = ServiceProcess(data).start()
    try:
        yield proc
    finally:
        proc.stop()


@pytest.fixture(scope="module")
def auth(server: ServiceProcess) -> dict[str, str]:
    return {"Authorization": f"Bearer {Credentials(server.data).add_token('alice')}"}


def _error(res: httpx.Response, status: int) -> str:
    assert res.status_code == status, (res.status_code, res.text[:500])
    body = res.json()
    assert set(body) == {"error"} and "\n" not in body["error"], body
    return str(body["error"])


def _no_traceback(server: ServiceProcess) -> None:
    log = (server.data / f"server-{server.starts}.log").read_text(errors="replace")
    assert "Traceback" not in log and "internal error" not in log, log[-3000:]


def _job(iterations: int, **extra: Any) -> dict[str, Any]:
    return {
        "iterations": iterations,
        "sequences": [{"name": "broken", "path": "library/broken.log"}],
        "algorithms": ["odom_slam"],
        **extra,
    }


def test_a_jobs_matrix_is_counted_against_the_services_max_runs(
    server: ServiceProcess, auth: dict[str, str]
) -> None:
    with httpx.Client(base_url=server.url, headers=auth, timeout=60) as c:
        message = _error(c.post("/api/jobs", json=_job(MAX_RUNS + 1)), 422)
        assert message == (
            f"job: the matrix has {MAX_RUNS + 1:,} runs (1 sequences x 1 algorithms x"
            f" {MAX_RUNS + 1:,} iterations), more than max_runs {MAX_RUNS:,}"
        )
        # A billion is refused as fast: counted, never expanded into labels.
        message = _error(c.post("/api/jobs", json=_job(1_000_000_000)), 422)
        assert "1,000,000,000 runs" in message
        yaml_body = "iterations: 1000000000\nsequences: [{name: b, path: library/broken.log}]\n"
        res = c.post(
            "/api/jobs",
            content=yaml_body + "algorithms: [odom_slam]\n",
            headers={"Content-Type": "application/yaml"},
        )
        assert "more than max_runs" in _error(res, 422)
        # A job may ask for fewer than the service allows, never more.
        message = _error(c.post("/api/jobs", json=_job(2, max_runs=MAX_RUNS + 1)), 422)
        assert message == (
            f"job: max_runs {MAX_RUNS + 1} is more than this service allows in one job ({MAX_RUNS})"
        )
        assert "more than max_runs 1" in _error(c.post("/api/jobs", json=_job(2, max_runs=1)), 422)
        assert c.get("/api/jobs").json()["jobs"] == []
    _no_traceback(server)


def test_json_nested_beyond_a_config_is_a_400_or_422(
    server: ServiceProcess, auth: dict[str, str]
) -> None:
    deep = b'{"sequences": ' + b"[" * 100_000 + b"]" * 100_000 + b"}"
    with httpx.Client(base_url=server.url, headers=auth, timeout=60) as c:
        res = c.post("/api/jobs", content=deep, headers={"Content-Type": "application/json"})
        assert "nested too deeply" in _error(res, 400)
        middling = {"algorithms": ["odom_slam"], "sequences": [], "metrics": {}}
        inner: Any = middling["metrics"]
        for _ in range(200):  # parses, but copying and writing it would recurse
            inner["a"] = {}
            inner = inner["a"]
        assert _error(c.post("/api/jobs", json=middling), 422) == (
            "job: nested more than 32 levels deep"
        )
        yaml_deep = "sequences: " + "[" * 5000 + "]" * 5000 + "\nalgorithms: []\n"
        res = c.post("/api/jobs", content=yaml_deep, headers={"Content-Type": "application/yaml"})
        assert _error(res, 422).startswith("job: ")
    _no_traceback(server)


def test_uploads_that_do_not_parse_are_a_400_and_leave_no_staging_folder(
    server: ServiceProcess, auth: dict[str, str]
) -> None:
    incoming = server.data / "uploads" / ".incoming"
    with httpx.Client(base_url=server.url, headers=auth, timeout=60) as c:
        for ctype, body in (
            ("application/json", b'{"name": "x"}'),  # not multipart at all
            ("multipart/form-data", b"--x\r\n"),  # no boundary
            ("multipart/form-data; boundary=zz", b"garbage that is no multipart body"),
            ("multipart/form-data; boundary=zz", b"--zz\r\nBad Header Line\r\n\r\nx\r\n--zz--"),
        ):
            res = c.post("/api/uploads", content=body, headers={"Content-Type": ctype})
            assert not incoming.exists() or list(incoming.iterdir()) == [], ctype
            assert "multipart" in _error(res, 400), ctype
    _no_traceback(server)


def test_job_ids_beyond_int64_are_404(server: ServiceProcess, auth: dict[str, str]) -> None:
    with httpx.Client(base_url=server.url, timeout=60) as c:
        for path in (
            f"/jobs/{BIG}",
            f"/api/jobs/{BIG}",
            f"/api/jobs/{BIG}/events",
            f"/api/jobs/{BIG}/results.tar.gz",
            f"/jobs/{BIG}/results/report/index.html",
            f"/api/jobs/{10**40}",
        ):
            assert _error(c.get(path), 404).startswith("no job"), path  # reads are open
        res = c.post(f"/api/jobs/{BIG}/cancel", headers=auth)
        assert _error(res, 404) == f"no job {BIG}"
    _no_traceback(server)


def test_the_login_throttle_ignores_forwarded_addresses_from_unconfigured_proxies(
    server: ServiceProcess,
) -> None:
    """Rotating X-Forwarded-For from loopback (uvicorn's default trust) used to be a fresh
    client each time: now the header is ignored unless service.yaml names the proxy."""
    with httpx.Client(base_url=server.url, timeout=60) as c:
        page = c.get("/login").text
        token = page.split('name="csrf-token" content="', 1)[1].split('"', 1)[0]
        codes = []
        for i in range(7):
            res = c.post(
                "/login",
                data={"user": "bob", "password": "guess", "csrf_token": token},
                headers={"X-Forwarded-For": f"203.0.113.{i + 1}"},
            )
            codes.append(res.status_code)
        assert codes == [401] * 5 + [429] * 2


def test_a_configured_proxy_forwards_the_client_address(tmp_path: Path) -> None:
    """Behind a proxy named in trusted_proxies, each forwarded client has its own count."""
    data = make_data(tmp_path)
    (data / "service.yaml").write_text("domain_base: 91\ntrusted_proxies: [127.0.0.1]\n")
    proxied = ServiceProcess(data).start()
    try:
        with httpx.Client(base_url=proxied.url, timeout=60) as c:
            page = c.get("/login").text
            token = page.split('name="csrf-token" content="', 1)[1].split('"', 1)[0]

            def attempt(client_address: str) -> int:
                return c.post(
                    "/login",
                    data={"user": "bob", "password": "guess", "csrf_token": token},
                    headers={"X-Forwarded-For": client_address},
                ).status_code

            assert [attempt(f"203.0.113.{i + 1}") for i in range(6)] == [401] * 6
            assert [attempt("198.51.100.7") for _ in range(6)] == [401] * 5 + [429]
    finally:
        proxied.stop()


def test_a_restart_clears_staging_left_by_an_interrupted_upload(tmp_path: Path) -> None:
    data = make_data(tmp_path)
    stale = data / "uploads" / ".incoming" / "0123abcd"
    stale.mkdir(parents=True)
    (stale / "part-log").write_bytes(b"half an upload")
    with client_for(data) as c:
        assert c.get("/healthz").status_code == 200
    assert not stale.parent.exists()
    assert PASSWORD  # the fixture's users are there: the folder is a real service folder
