"""Load test of `slam-bench serve`: 20 concurrent clients polling and streaming while 3 jobs queue.

A real server process on loopback (its own folder under the temp dir, `max_jobs: 1`, so of the
three jobs one runs and two wait), a short synthetic sequence in its library, three jobs
submitted through the API. Then, for --duration seconds, half the clients poll (job list, a
job's snapshot, the library) and half stream a job's server-sent events (each stream is one
request: its latency is the time to the first snapshot; reconnecting when a job ends). Bounded
in time and count; all traffic stays on 127.0.0.1. Prints requests served, errors (must be 0),
p50 / p95 / max latency, events received, the server's CPU seconds, and the machine's load.

    .venv/bin/python benchmarks/bench_service.py [--clients 20 --duration 60 --domain-base 86]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx
import psutil

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "test"))

from service_server import ServiceProcess, add_token, service_folder  # noqa: E402

MAX_REQUESTS_PER_CLIENT = 100_000  # a bound besides the duration


class Tally:
    def __init__(self) -> None:
        self.latencies: list[float] = []
        self.errors: list[str] = []
        self.events = 0

    def ok(self, seconds: float) -> None:
        self.latencies.append(seconds)

    def fail(self, what: str) -> None:
        self.errors.append(what)


async def poller(
    client: httpx.AsyncClient, job_ids: list[int], stop: float, tally: Tally, k: int
) -> None:
    urls = ["/api/jobs", f"/api/jobs/{job_ids[k % len(job_ids)]}", "/api/sequences"]
    for i in range(MAX_REQUESTS_PER_CLIENT):
        if time.monotonic() >= stop:
            return
        url = urls[i % len(urls)]
        t0 = time.monotonic()
        try:
            res = await client.get(url)
            if res.status_code != 200:
                tally.fail(f"GET {url}: {res.status_code} {res.text[:200]}")
            else:
                tally.ok(time.monotonic() - t0)
        except httpx.HTTPError as exc:
            tally.fail(f"GET {url}: {type(exc).__name__} {exc}")
        await asyncio.sleep(0.05)


async def streamer(
    client: httpx.AsyncClient, job_ids: list[int], stop: float, tally: Tally, k: int
) -> None:
    for i in range(MAX_REQUESTS_PER_CLIENT):
        if time.monotonic() >= stop:
            return
        url = f"/api/jobs/{job_ids[(k + i) % len(job_ids)]}/events"
        t0 = time.monotonic()
        first = True
        try:
            async with client.stream("GET", url, timeout=httpx.Timeout(30.0)) as res:
                if res.status_code != 200:
                    tally.fail(f"GET {url}: {res.status_code}")
                    continue
                async for line in res.aiter_lines():
                    if line.startswith("event: snapshot"):
                        tally.events += 1
                        if first:
                            tally.ok(time.monotonic() - t0)
                            first = False
                    if time.monotonic() >= stop:
                        break
            if first:
                tally.fail(f"GET {url}: stream ended without a snapshot")
        except httpx.HTTPError as exc:
            tally.fail(f"GET {url}: {type(exc).__name__} {exc}")


async def load(url: str, job_ids: list[int], clients: int, duration: float) -> Tally:
    tally = Tally()
    stop = time.monotonic() + duration
    limits = httpx.Limits(max_connections=clients + 5)
    async with httpx.AsyncClient(base_url=url, limits=limits, timeout=30.0) as client:
        tasks = [
            (poller if k % 2 == 0 else streamer)(client, job_ids, stop, tally, k)
            for k in range(clients)
        ]
        await asyncio.gather(*tasks)
    return tally


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of load")
    ap.add_argument("--jobs", type=int, default=3, help="jobs submitted (max_jobs: 1)")
    ap.add_argument("--domain-base", type=int, default=86)
    ap.add_argument("--keep", action="store_true", help="keep the service folder")
    args = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

    base = Path(tempfile.mkdtemp(prefix="slam_bench-bench-service-"))
    data = service_folder(base, args.domain_base, max_jobs=1)
    token = add_token(data, "bench")
    auth = {"Authorization": f"Bearer {token}"}
    server = ServiceProcess(data).start()
    try:
        job = {
            "iterations": 1,
            "jobs": 1,
            "rate": 0,
            "sequences": [{"name": "office", "path": "library/office"}],
            "algorithms": ["odom_slam"],
        }
        job_ids = [server.post_json("/api/jobs", job, auth)["id"] for _ in range(args.jobs)]
        states_before = [server.get(f"/api/jobs/{j}")["job"]["state"] for j in job_ids]
        proc = psutil.Process(server.proc.pid)  # type: ignore[union-attr]
        cpu0 = sum(proc.cpu_times()[:2])
        load0 = os.getloadavg()
        t0 = time.monotonic()
        tally = asyncio.run(load(server.url, job_ids, args.clients, args.duration))
        wall = time.monotonic() - t0
        cpu = sum(proc.cpu_times()[:2]) - cpu0
        states_after = [server.get(f"/api/jobs/{j}")["job"]["state"] for j in job_ids]
        for j in job_ids:
            if server.get(f"/api/jobs/{j}")["job"]["state"] in ("queued", "running"):
                server.post_json(f"/api/jobs/{j}/cancel", {}, auth)
    finally:
        server.stop()
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    lat = sorted(tally.latencies)
    p95 = lat[max(0, int(round(0.95 * len(lat))) - 1)] if lat else float("nan")
    print(
        f"clients {args.clients} ({(args.clients + 1) // 2} polling, {args.clients // 2}"
        f" streaming), {wall:.1f} s of load, jobs {states_before} -> {states_after}"
    )
    print(f"requests served {len(lat)}  errors {len(tally.errors)}  events received {tally.events}")
    if lat:
        print(
            f"latency p50 {statistics.median(lat) * 1000:.1f} ms  p95 {p95 * 1000:.1f} ms"
            f"  max {lat[-1] * 1000:.1f} ms  (streams: time to first snapshot)"
        )
    print(
        f"server CPU {cpu:.1f} s over {wall:.1f} s; load average before"
        f" {load0[0]:.1f}, after {os.getloadavg()[0]:.1f} (2 cores)"
    )
    for e in tally.errors[:10]:
        print(f"  error: {e}")
    return 0 if not tally.errors else 1


if __name__ == "__main__":
    sys.exit(main())
