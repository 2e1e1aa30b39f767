"""The service's API and its security rules, in process (no server, no job processes: the
queue thread is off, so a submitted job stays queued). Each rule of issue 14 item 4 has its
test here: callers for every change, reads open or closed, CSRF, upload limit, free disk,
content sniffing, path traversal, what a job may read, one-line JSON errors."""

from __future__ import annotations

import json
import os
import sqlite3
import time
from pathlib import Path
from typing import Any

import pytest
from service_fixture import (
    PASSWORD,
    carmen_log,
    client_for,
    csrf_of,
    log_in,
    make_data,
    token_for,
    upload,
)

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import parse_config


@pytest.fixture
def data(tmp_path: Path) -> Path:
    return make_data(tmp_path)


def _one_line_error(res: object) -> str:
    body = res.json()  # type: ignore[attr-defined]
    assert set(body) == {"error"}, body
    assert "\n" not in body["error"] and "Traceback" not in body["error"]
    return body["error"]


JOB: dict[str, Any] = {
    "iterations": 2,
    "sequences": [{"name": "straight", "path": "library/straight.log"}],
    "algorithms": ["odom_slam", "tiny_slam"],
}


def test_every_change_needs_a_caller(data: Path) -> None:
    with client_for(data) as c:
        for res in (
            c.post("/api/jobs", json=JOB),
            c.post("/api/jobs/1/cancel"),
            upload(c, "x", carmen_log(data / "x.log").read_bytes()),
        ):
            assert res.status_code == 401
            assert "log in or send an API token" in _one_line_error(res)
        bad = c.post("/api/jobs", json=JOB, headers={"Authorization": "Bearer not-a-token"})
        assert bad.status_code == 401 and _one_line_error(bad) == "invalid API token"
        ok = c.post("/api/jobs", json=JOB, headers=token_for(data, "alice"))
        assert ok.status_code == 201, ok.text
        assert ok.json()["state"] == "queued" and ok.json()["runs"] == 4


def test_passwords_are_stored_as_argon2_hashes_and_checked(data: Path) -> None:
    stored = json.loads((data / "auth.json").read_text())
    assert stored["users"]["alice"].startswith("$argon2id$")
    assert PASSWORD not in (data / "auth.json").read_text()
    assert (os.stat(data / "auth.json").st_mode & 0o077) == 0
    with client_for(data) as c:
        token = csrf_of(c)
        res = c.post(
            "/login", data={"user": "alice", "password": "wrong password", "csrf_token": token}
        )
        assert res.status_code == 401 and "wrong user name or password" in res.text
        res = c.post("/login", data={"user": "nobody", "password": PASSWORD, "csrf_token": token})
        assert res.status_code == 401
        assert c.get("/api/me").json()["user"] is None


def test_browser_session_changes_need_the_csrf_token(data: Path) -> None:
    with client_for(data) as c:
        token = csrf_of(c)
        no_csrf = c.post("/login", data={"user": "alice", "password": PASSWORD})
        assert no_csrf.status_code == 403 and "CSRF" in _one_line_error(no_csrf)
        csrf = log_in(c)
        assert c.get("/api/me").json()["user"] == "alice"
        assert csrf != token  # a new session gets a new token
        refused = c.post("/api/jobs", json=JOB)
        assert refused.status_code == 403 and "CSRF" in _one_line_error(refused)
        wrong = c.post("/api/jobs", json=JOB, headers={"X-CSRF-Token": token})
        assert wrong.status_code == 403
        ok = c.post("/api/jobs", json=JOB, headers={"X-CSRF-Token": csrf})
        assert ok.status_code == 201, ok.text
        assert c.post("/logout", data={}).status_code == 403  # the logout form too
        c.post("/logout", data={"csrf_token": csrf})
        assert c.get("/api/me").json()["user"] is None


def test_reads_open_or_closed_by_configuration(data: Path) -> None:
    with client_for(data) as c:
        assert c.get("/api/sequences").status_code == 200
        assert c.get("/api/jobs").status_code == 200
    with client_for(data, reads="closed") as c:
        for url in ("/api/sequences", "/api/algorithms", "/api/jobs"):
            res = c.get(url)
            assert res.status_code == 401 and "closed" in _one_line_error(res)
        assert c.get("/", follow_redirects=False).headers["location"] == "/login"
        assert c.get("/api/jobs", headers=token_for(data, "bob")).status_code == 200
        log_in(c, "bob")
        assert c.get("/api/sequences").status_code == 200


def test_library_lists_what_the_readers_find(data: Path) -> None:
    (data / "library" / "notes.txt").write_text("not a laser log\n")
    with client_for(data) as c:
        deadline = time.monotonic() + 60  # described in a background thread
        while True:
            seqs = {s["ref"]: s for s in c.get("/api/sequences").json()["sequences"]}
            if not any(s["pending"] for s in seqs.values()) or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        s = seqs["library/straight.log"]
        assert (s["format"], s["scans"], s["reference"]) == ("carmen", 20, False)
        assert s["duration_s"] == pytest.approx(3.8)
        assert s["path_length_m"] == pytest.approx(1.9) and s["path_length_from"] == "odometry"
        assert "unrecognised format" in seqs["library/notes.txt"]["error"]
        algs = c.get("/api/algorithms").json()["algorithms"]
        assert {"name": "tiny_slam", "kind": "builtin"} in algs


def test_upload_is_sniffed_by_content_not_by_name(data: Path) -> None:
    headers = token_for(data, "alice")
    log = carmen_log(data / "src" / "a.log").read_bytes()
    with client_for(data) as c:
        fake = upload(
            c, "fake", b"GIF89a not a laser log at all\n" * 10, headers, filename="recording.bag"
        )
        assert fake.status_code == 422
        assert "not a ROS 1 bag" in _one_line_error(fake)
        ok = upload(c, "drive", log, headers, filename="holiday.jpg")
        assert ok.status_code == 201, ok.text
        assert (ok.json()["ref"], ok.json()["format"], ok.json()["scans"]) == (
            "uploads/drive",
            "carmen",
            20,
        )
        again = upload(c, "drive", log, headers)
        assert again.status_code == 422 and "already" in _one_line_error(again)
        bad_ref = upload(c, "withref", log, headers, reference=b"1.0 2.0 nonsense\n")
        assert bad_ref.status_code == 422 and "reference" in _one_line_error(bad_ref)
        listed = [s["ref"] for s in c.get("/api/sequences", headers=headers).json()["sequences"]]
        assert "uploads/drive" in listed
        bob = token_for(data, "bob")
        assert "uploads/drive" not in [
            s["ref"] for s in c.get("/api/sequences", headers=bob).json()["sequences"]
        ]
    assert not list((data / "uploads" / ".incoming").iterdir())  # staging cleaned every time


def test_upload_size_limit_and_free_disk(data: Path) -> None:
    headers = token_for(data, "alice")
    big = carmen_log(data / "src" / "big.log", scans=1000).read_bytes()
    assert len(big) > 150 * 1024  # the limit plus the slack left for form fields
    with client_for(data, upload_limit_mb=0.01) as c:  # 10 KiB
        res = upload(c, "big", big, headers)
        assert res.status_code == 413 and "limit" in _one_line_error(res)

        def chunks() -> object:
            yield b"x" * 1000

        res = c.post(
            "/api/uploads",
            content=chunks(),
            headers={**headers, "Content-Type": "multipart/form-data; boundary=b"},
        )
        assert res.status_code == 411
    with client_for(data, min_free_mb=1e9) as c:
        res = upload(c, "small", carmen_log(data / "src" / "s.log").read_bytes(), headers)
        assert res.status_code == 507 and "free disk" in _one_line_error(res)
    assert not (data / "uploads" / "alice" / "big").exists()


@pytest.mark.parametrize(
    "path",
    [
        "/etc/passwd",
        "library/../auth.json",
        "../data/auth.json",
        "library/../../etc",
        "uploads/../../auth.json",
        "jobs/1",
        "library/linked",
        "uploads/bobs",
        "library/holds-link",
    ],
)
def test_a_job_reads_only_the_library_and_its_own_uploads(data: Path, path: str) -> None:
    (data / "library" / "linked").symlink_to(data / "library" / "straight.log")
    carmen_log(data / "uploads" / "bob" / "bobs" / "log.log")
    (data / "library" / "holds-link").mkdir()
    (data / "library" / "holds-link" / "log.log").symlink_to(data / "library" / "straight.log")
    with client_for(data) as c:
        job = {"sequences": [{"name": "s", "path": path}], "algorithms": ["odom_slam"]}
        res = c.post("/api/jobs", json=job, headers=token_for(data, "alice"))
        assert res.status_code == 422, res.text
        message = _one_line_error(res)
        assert message.startswith("job: sequences[0].path"), message
        ref = {
            "sequences": [{"name": "s", "path": "library/straight.log", "reference": path}],
            "algorithms": ["odom_slam"],
        }
        res = c.post("/api/jobs", json=ref, headers=token_for(data, "alice"))
        assert res.status_code == 422 and "reference" in _one_line_error(res)


@pytest.mark.parametrize(
    "change, refused",
    [
        (
            {"algorithms": [{"name": "x", "command": ["/bin/sh", "-c", "id"]}]},
            "algorithms[0].command",
        ),
        (
            {"algorithms": [{"name": "t", "builtin": "tiny_slam", "env": {"LD_PRELOAD": "/x.so"}}]},
            "algorithms[0].env",
        ),
        ({"executor": "dask"}, "'executor' is set by the service"),
        ({"scheduler": "tcp://10.0.0.1:8786"}, "'scheduler' is set by the service"),
        ({"network": "inherit"}, "'network' is set by the service"),
        ({"domain_base": 0}, "'domain_base' is set by the service"),
        ({"jobs": 64}, "jobs 64 is more than this service allows"),
    ],
)
def test_a_job_cannot_choose_programs_or_where_runs_execute(
    data: Path, change: dict, refused: str
) -> None:
    with client_for(data) as c:
        res = c.post("/api/jobs", json={**JOB, **change}, headers=token_for(data, "alice"))
        assert res.status_code == 422 and refused in _one_line_error(res)


def test_a_job_is_validated_exactly_as_a_config_file(data: Path) -> None:
    """Same loader, same messages: compare with parse_config on the same mapping."""
    typo = {**JOB, "iteratons": 3}
    with pytest.raises(ConfigError) as direct:
        parse_config({**typo, "sequences": [{"name": "s", "synthetic": {}}]}, data, label="job")
    with client_for(data) as c:
        res = c.post("/api/jobs", json=typo, headers=token_for(data, "alice"))
        assert res.status_code == 422
        assert (
            _one_line_error(res)
            == str(direct.value)
            == ("job: unknown key 'iteratons' in top level (did you mean 'iterations'?)")
        )
        yaml_job = (
            "iterations: 1\nsequences:\n  - {name: s, path: library/straight.log}\n"
            "algorithms: [odom_slam]\n"
        )
        res = c.post(
            "/api/jobs",
            content=yaml_job,
            headers={**token_for(data, "alice"), "Content-Type": "application/yaml"},
        )
        assert res.status_code == 201, res.text
        written = (data / "jobs" / str(res.json()["id"]) / "config.yaml").read_text()
        assert str(data / "library" / "straight.log") in written and "domain_base: 10" in written


def test_cancel_is_for_the_owner_and_a_queued_job_ends_at_once(data: Path) -> None:
    with client_for(data) as c:
        job = c.post("/api/jobs", json=JOB, headers=token_for(data, "alice")).json()
        res = c.post(f"/api/jobs/{job['id']}/cancel", headers=token_for(data, "bob"))
        assert res.status_code == 403 and "belongs to alice" in _one_line_error(res)
        res = c.post(f"/api/jobs/{job['id']}/cancel", headers=token_for(data, "alice"))
        assert res.status_code == 200 and res.json()["state"] == "cancelled"
        again = c.post(f"/api/jobs/{job['id']}/cancel", headers=token_for(data, "alice"))
        assert again.status_code == 409
        listed = c.get("/api/jobs").json()["jobs"]
        assert [(j["id"], j["state"]) for j in listed] == [(job["id"], "cancelled")]


def test_results_files_refuse_traversal_and_symlinks(data: Path) -> None:
    with client_for(data) as c:
        job = c.post("/api/jobs", json=JOB, headers=token_for(data, "alice")).json()
        results = data / "jobs" / str(job["id"]) / "results"
        (results / "report").mkdir(parents=True)
        (results / "report" / "index.html").write_text("<p>report</p>")
        (results / "report" / "leak.html").symlink_to(data / "auth.json")
        assert c.get(f"/jobs/{job['id']}/results/report/index.html").text == "<p>report</p>"
        for path in (
            "report/leak.html",
            "report/..%2f..%2fconfig.yaml",
            ".orchestrate.lock",
            "%2Fetc%2Fpasswd",
        ):
            res = c.get(f"/jobs/{job['id']}/results/{path}")
            assert res.status_code in (400, 404), (path, res.status_code)
            assert "argon2" not in res.text
            _one_line_error(res)


def test_errors_are_one_line_json_never_a_traceback(data: Path) -> None:
    with client_for(data) as c:
        for res in (
            c.get("/api/nothing-here"),
            c.get("/api/jobs/not-a-number"),
            c.get("/api/jobs/999"),
            c.delete("/api/jobs"),
        ):
            assert res.status_code in (404, 405, 422)
            _one_line_error(res)

        def boom(user: object) -> None:
            raise RuntimeError("secret detail\nTraceback (most recent call last)")

        c.app.state.service.catalog.entries = boom  # type: ignore[attr-defined]
        res = c.get("/api/sequences")
        assert res.status_code == 500
        assert _one_line_error(res) == "internal error (the server's log has the details)"
        bad = c.post("/api/jobs", content=b"{not json", headers=token_for(data, "alice"))
        assert bad.status_code == 400 and _one_line_error(bad).startswith("body is not JSON")


def test_a_405_names_every_method_of_the_path(data: Path) -> None:
    """GET and POST /api/jobs are two routes; Starlette's 405 named the first one's only."""
    with client_for(data) as c:
        res = c.request("OPTIONS", "/api/jobs")
        assert res.status_code == 405 and res.headers["allow"] == "GET, POST"
        assert c.put("/api/jobs/1/cancel").headers["allow"] == "POST"
        _one_line_error(res)


def test_openapi_documents_the_api(data: Path) -> None:
    with client_for(data) as c:
        paths = c.get("/openapi.json").json()["paths"]
    for path in (
        "/api/sequences",
        "/api/algorithms",
        "/api/uploads",
        "/api/jobs",
        "/api/jobs/{job_id}",
        "/api/jobs/{job_id}/events",
        "/api/jobs/{job_id}/cancel",
        "/api/jobs/{job_id}/results.tar.gz",
    ):
        assert path in paths, path


def test_configured_commands_are_picked_by_name(data: Path) -> None:
    configured = [
        {
            "name": "lab_slam",
            "command": ["sh", "-c", "exit 0"],
            "parameters": {"resolution": 0.05, "beams": 100},
        }
    ]
    with client_for(data, algorithms=configured) as c:
        algs = c.get("/api/algorithms").json()["algorithms"]
        assert {"name": "lab_slam", "kind": "command"} in algs
        job = {
            **JOB,
            "algorithms": ["odom_slam", {"name": "lab_slam", "parameters": {"beams": 50}}],
        }
        res = c.post("/api/jobs", json=job, headers=token_for(data, "alice"))
        assert res.status_code == 201, res.text
        written = (data / "jobs" / str(res.json()["id"]) / "config.yaml").read_text()
    assert "exit 0" in written and "beams: 50" in written and "resolution: 0.05" in written


def test_event_stream_sends_snapshots_and_ends_with_the_job(data: Path) -> None:
    with client_for(data) as c:
        job = c.post("/api/jobs", json=JOB, headers=token_for(data, "alice")).json()
        c.post(f"/api/jobs/{job['id']}/cancel", headers=token_for(data, "alice"))
        with c.stream("GET", f"/api/jobs/{job['id']}/events") as res:
            assert res.headers["content-type"].startswith("text/event-stream")
            assert res.headers["x-accel-buffering"] == "no"
            text = "".join(res.iter_text())
    events = [block for block in text.split("\n\n") if block.startswith("event:")]
    assert [e.split("\n")[0] for e in events] == ["event: snapshot", "event: end"]
    snap = json.loads(events[0].split("data: ", 1)[1])
    assert snap["job"]["state"] == "cancelled" and snap["total_runs"] == 4
    # Runs of a cancelled job that never started end cancelled, not pending forever: in the
    # job store (the API's job record), in the snapshot the page draws.
    assert [r["state"] for r in snap["runs"]] == ["cancelled"] * 4
    assert (snap["finished_runs"], snap["not_run"], snap["job"]["not_run"]) == (0, 4, 4)
    with sqlite3.connect(data / "jobs.sqlite") as db:
        (not_run,) = db.execute("SELECT not_run FROM jobs WHERE id=?", (job["id"],)).fetchone()
    assert json.loads(not_run) == [
        f"straight/{a}/run-{k}" for a in JOB["algorithms"] for k in (1, 2)
    ]


def test_download_streams_the_results_folder(data: Path) -> None:
    import io
    import tarfile

    with client_for(data) as c:
        job = c.post("/api/jobs", json=JOB, headers=token_for(data, "alice")).json()
        assert c.get(f"/api/jobs/{job['id']}/results.tar.gz").status_code == 404
        results = data / "jobs" / str(job["id"]) / "results"
        (results / "report").mkdir(parents=True)
        (results / "results.json").write_text("{}")
        (results / "report" / "index.html").write_text("<p>r</p>")
        res = c.get(f"/api/jobs/{job['id']}/results.tar.gz")
        assert res.status_code == 200 and res.headers["content-type"] == "application/gzip"
        assert f"job-{job['id']}-results.tar.gz" in res.headers["content-disposition"]
    with tarfile.open(fileobj=io.BytesIO(res.content), mode="r:gz") as tar:
        assert sorted(tar.getnames()) == [
            f"job-{job['id']}-results/report/index.html",
            f"job-{job['id']}-results/results.json",
        ]


def test_failed_logins_are_throttled_per_client_and_user(data: Path) -> None:
    with client_for(data) as c:
        token = csrf_of(c)
        for _ in range(5):
            res = c.post("/login", data={"user": "alice", "password": "guess", "csrf_token": token})
            assert res.status_code == 401
        res = c.post("/login", data={"user": "alice", "password": PASSWORD, "csrf_token": token})
        assert res.status_code == 429 and "too many failed logins" in res.text
        assert c.get("/api/me").json()["user"] is None
        log_in(c, "bob")  # another user from the same client is not locked out
        assert c.get("/api/me").json()["user"] == "bob"
