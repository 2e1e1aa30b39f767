"""What the metric benchmarks share: timing a snippet in a fresh interpreter (our code, main's
code from another checkout, or a peer in its own venv) and printing figures side by side.

Each measurement runs in its own process so that one implementation's imports, caches and
memory never flatter or burden another's; the snippet prints one JSON line with its figures.
"""

from __future__ import annotations

import inspect
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
BENCH_VENV = ROOT / ".venv-bench"


def best_of(fn: Callable[[], Any], repeat: int) -> tuple[float, float, Any]:
    """Best wall time of `repeat` calls, the CPU time of that call (all threads), its result."""
    best, cpu, out = float("inf"), 0.0, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall = time.perf_counter() - t0
        if wall < best:
            best, cpu = wall, time.process_time() - c0
    return best, cpu, out


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# What every child snippet starts with: the two helpers above, by their own source.
TIMER = (
    "import json, resource, time\nfrom typing import Any, Callable\n"
    + inspect.getsource(best_of)
    + inspect.getsource(peak_rss_mb)
)


def run_snippet(
    python: str | Path, code: str, *, code_dir: Path | None = None, timeout: float = 1800.0
) -> dict:
    """Run `code` (after TIMER) in `python`; `code_dir` goes first on sys.path (a checkout of
    slam_bench to measure). Returns the JSON the snippet printed last, or {"error": ...}."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if code_dir is not None:
        env["PYTHONPATH"] = str(code_dir)
    try:
        # cwd: `python -c` puts the working folder first on sys.path, so run where it finds
        # only the checkout being measured (or nothing, for a peer)
        proc = subprocess.run(
            [str(python), "-c", TIMER + code],
            env=env,
            text=True,
            cwd=str(code_dir) if code_dir is not None else "/",
            capture_output=True,
            timeout=timeout,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"error": f"exit {proc.returncode}: {tail}"}
    result: dict = json.loads(lines[-1])
    return result


def rotated_rounds(names: list[str], rounds: int) -> Iterator[tuple[int, str]]:
    """(round, name): every name once a round, the order rotated each round. Why: this
    machine's speed drifts by up to 1.7x within minutes (other tenants), and parties timed one
    after the other would take the drift as their difference; interleaved, each sees the fast
    and the slow spells alike."""
    for r in range(max(1, rounds)):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            yield r, name


def interleaved(parties: dict[str, Callable[[], dict]], rounds: int) -> dict[str, dict]:
    """Each party's best run (lowest wall) over `rounds` rotated rounds (rotated_rounds)."""
    best: dict[str, dict] = {}
    for _r, name in rotated_rounds(list(parties), rounds):
        got = parties[name]()
        if "error" in got:
            best.setdefault(name, got)
        elif "error" in best.get(name, {"error": ""}) or got["wall"] < best[name]["wall"]:
            best[name] = got
    return best


def peer_python(module: str) -> str | None:
    """An interpreter that can import `module`: .venv-bench first (benchmarks/setup-bench-env.sh
    makes it from requirements-bench.txt), then this one. None if neither can."""
    candidates = [BENCH_VENV / "bin" / "python", Path(sys.executable)]
    for py in candidates:
        if (
            py.exists()
            and subprocess.run(
                [str(py), "-c", f"import {module}"], capture_output=True, check=False
            ).returncode
            == 0
        ):
            return str(py)
    return None


def load_average() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def row(label: str, figures: dict, ours: dict | None = None, unit: str = "wall") -> str:
    """One printed line: wall and CPU time (and peak RSS when measured), and how many times
    our figure this is."""
    if "error" in figures:
        return f"  {label:<34} not measured: {figures['error']}"
    wall, cpu = figures["wall"] * 1000, figures["cpu"] * 1000
    text = f"  {label:<34} {wall:8.1f} ms wall {cpu:8.1f} ms cpu"
    if "rss_mb" in figures:
        text += f" {figures['rss_mb']:7.0f} MB peak"
    if ours is not None and "error" not in ours and ours is not figures:
        text += f"   x{figures['wall'] / ours['wall']:.2f} ours (wall)"
        if ours["cpu"] > 0 and figures["cpu"] == figures["cpu"]:  # NaN: a quoted figure
            text += f" x{figures['cpu'] / ours['cpu']:.2f} (cpu)"
    if "value" in figures:
        text += f"   value {figures['value']}"
    return text
