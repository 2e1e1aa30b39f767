"""Shared by the service's tests: a service folder with a tiny library, users and tokens, an
in-process client (Starlette's TestClient: no server process, no job processes), logging in
through the real login form."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

from fastapi.testclient import TestClient

from slam_bench.service.app import create_app
from slam_bench.service.auth import AUTH_FILE, Credentials
from slam_bench.service.settings import ServiceSettings

PASSWORD = "correct horse battery"
CSRF_RE = re.compile(r'<meta name="csrf-token" content="([^"]+)">')


def carmen_log(path: Path, scans: int = 20, step: float = 0.1) -> Path:
    """A straight drive, ODOM + FLASER per step, as text: a CARMEN log slam_bench reads."""
    lines = [
        "# CARMEN log written by test/support/service_fixture.py",
        "PARAM robot_front_laser_max 50.0 nohost 0",
    ]
    for i in range(scans):
        t = 100.0 + 0.2 * i
        x = step * i
        lines.append(f"ODOM {x:.3f} 0.000 0.000 0.1 0.0 0.0 {t:.3f} nohost {t:.3f}")
        ranges = " ".join(f"{2.0 + math.sin(k + i) * 0.1:.3f}" for k in range(9))
        lines.append(
            f"FLASER 9 {ranges} {x:.3f} 0.000 0.000 {x:.3f} 0.000 0.000 "
            f"{t + 0.05:.3f} nohost {t + 0.05:.3f}"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


_AUTH: dict[str, bytes] = {}  # auth.json with the two users, hashed once per test session


def make_data(tmp: Path) -> Path:
    """DIR with library/straight.log (a CARMEN log), users alice and bob."""
    data = tmp / "data"
    carmen_log(data / "library" / "straight.log")
    if "auth" not in _AUTH:  # argon2 is slow on purpose: hash the users once
        creds = Credentials(data)
        creds.add_user("alice", PASSWORD)
        creds.add_user("bob", PASSWORD)
        _AUTH["auth"] = creds.path.read_bytes()
    else:
        fd = os.open(data / AUTH_FILE, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(_AUTH["auth"])
    return data


def client_for(data: Path, **settings: Any) -> TestClient:
    app = create_app(ServiceSettings(data=data, **settings), run_jobs=False)
    return TestClient(app, raise_server_exceptions=False)


def token_for(data: Path, user: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {Credentials(data).add_token(user)}"}


def csrf_of(client: TestClient, url: str = "/login") -> str:
    page = client.get(url)
    match = CSRF_RE.search(page.text)
    assert match, page.text[:300]
    return match.group(1)


def log_in(client: TestClient, user: str = "alice") -> str:
    """Logs in through the form; returns the new session's CSRF token."""
    token = csrf_of(client)
    res = client.post(
        "/login",
        data={"user": user, "password": PASSWORD, "csrf_token": token},
        follow_redirects=False,
    )
    assert res.status_code == 303, res.text
    return csrf_of(client, "/")


def upload(
    client: TestClient,
    name: str,
    log: bytes,
    headers: dict[str, str] | None = None,
    filename: str = "log.bin",
    **extra: bytes,
) -> Any:
    files: dict[str, Any] = {"log": (filename, log)}
    files.update({k: (f"{k}.txt", v) for k, v in extra.items()})
    return client.post("/api/uploads", data={"name": name}, files=files, headers=headers or {})
