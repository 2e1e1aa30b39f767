"""A real `slam-bench serve` process on loopback, for the service's e2e test and its load
benchmark: a free port, its own folder, started in its own process group and ended by it."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]


def service_folder(base: Path, domain_base: int, max_jobs: int = 1) -> Path:
    """base/data: service.yaml and library/office, a 4 m synthetic sequence (bag + reference)."""
    from slam_bench.datasets.synthetic import SyntheticOptions
    from slam_bench.datasets.synthetic.generator import generate

    data = base / "data"
    (data / "library").mkdir(parents=True)
    (data / "service.yaml").write_text(f"domain_base: {domain_base}\nmax_jobs: {max_jobs}\n")
    seq = generate(base / "synth", SyntheticOptions(length=4.0, rate=10.0, beams=270))
    shutil.copytree(
        seq.bag.parent,
        data / "library" / "office",
        ignore=shutil.ignore_patterns("floorplan.*", "*.json"),
    )
    return data


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def service_env() -> dict[str, str]:
    return {
        **os.environ,
        "PYTHONPATH": str(REPO),
        "PYTHONUNBUFFERED": "1",
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }


def add_user(data: Path, user: str, password: str) -> None:
    subprocess.run(
        [sys.executable, "-m", "slam_bench", "serve", "--data", str(data), "--add-user", user],
        input=password + "\n",
        text=True,
        check=True,
        env=service_env(),
        capture_output=True,
        timeout=120,
    )


def add_token(data: Path, user: str) -> str:
    out = subprocess.run(
        [sys.executable, "-m", "slam_bench", "serve", "--data", str(data), "--add-token", user],
        text=True,
        check=True,
        env=service_env(),
        capture_output=True,
        timeout=120,
    )
    return out.stdout.strip()


class ServiceProcess:
    def __init__(self, data: Path, port: int | None = None) -> None:
        self.data, self.port = data, port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None
        self.starts = 0

    def start(self, timeout_s: float = 120.0) -> ServiceProcess:
        self.starts += 1
        log = open(self.data / f"server-{self.starts}.log", "wb")
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "slam_bench",
                "serve",
                "--data",
                str(self.data),
                "--port",
                str(self.port),
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            env=service_env(),
            start_new_session=True,
        )
        log.close()
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"serve exited with {self.proc.returncode}: {self.log()}")
            try:
                self.get("/healthz")
                return self
            except (urllib.error.URLError, ConnectionError, OSError):
                time.sleep(0.2)
        raise RuntimeError(f"serve did not answer within {timeout_s} s: {self.log()}")

    def log(self) -> str:
        path = self.data / f"server-{self.starts}.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    def get(self, path: str, headers: dict[str, str] | None = None) -> Any:
        req = urllib.request.Request(self.url + path, headers=headers or {})
        with urllib.request.urlopen(req, timeout=30) as res:
            return json.loads(res.read())

    def post_json(self, path: str, body: Any, headers: dict[str, str]) -> Any:
        req = urllib.request.Request(
            self.url + path,
            data=json.dumps(body).encode(),
            headers={**headers, "Content-Type": "application/json"},
            method="POST",
        )
        with urllib.request.urlopen(req, timeout=60) as res:
            return json.loads(res.read())

    def kill(self) -> None:
        """SIGKILL, as a crash would: the server gets no chance to stop its jobs."""
        assert self.proc is not None
        os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=30)

    def stop(self) -> None:
        """SIGTERM to the group, then SIGKILL what is left."""
        if self.proc is None or self.proc.poll() is not None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGTERM)
            self.proc.wait(timeout=90)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=30)
        except ProcessLookupError:
            pass
