"""slam/warmup.py fills numba's cache with the built-in SLAMs' kernels, so a SLAM node's own
warm-up (what runs before it subscribes, inside the start-up limit) then compiles nothing; and
setup-env.sh (so the container image's build too) runs it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# A node's warm-up in a process of its own, then every kernel it reached: compiled, or loaded
# from the cache. As the tiny_slam node builds its core (nodes/slam_node.py, slam/registry.py).
NODE_WARM_UP = """
import sys
from numba.core.registry import CPUDispatcher
from slam_bench.slam import warmup
from slam_bench.slam.registry import builtin
slam = builtin("tiny_slam")
warmup.warm_up(slam.make_core, slam.defaults())
import slam_bench.slam.tiny_kernels as tk, slam_bench.slam.raycast as rc
kernels = [v for m in (tk, rc) for v in vars(m).values() if isinstance(v, CPUDispatcher)]
reached = [k for k in kernels if k.signatures]
assert reached, "the warm-up reached no kernel"
compiled = [k.__name__ for k in reached if sum(k.stats.cache_misses.values())]
print("compiled:", ",".join(compiled))
"""


def _run(code_or_module: list[str], cache: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    return subprocess.run(
        [sys.executable, *code_or_module],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
        cwd=REPO,
    )


@pytest.mark.e2e
def test_after_the_warmup_a_nodes_warm_up_compiles_nothing(tmp_path: Path) -> None:
    cache = tmp_path / "numba-cache"
    cold = _run(["-c", NODE_WARM_UP], cache)  # an empty cache: the node compiles
    assert "compiled: " in cold.stdout and cold.stdout.strip() != "compiled:", cold.stdout
    cache_2 = tmp_path / "numba-cache-2"
    warmed = _run(["-m", "slam_bench.slam.warmup", "tiny_slam"], cache_2)
    assert "warmup: tiny_slam:" in warmed.stderr
    assert any(cache_2.rglob("*.nbi")), "the warm-up wrote no cache"
    node = _run(["-c", NODE_WARM_UP], cache_2)
    assert node.stdout.strip() == "compiled:", node.stdout


def test_setup_env_runs_the_warmup_after_installing() -> None:
    lines = (REPO / "scripts" / "setup-env.sh").read_text().splitlines()
    runs = [i for i, ln in enumerate(lines) if "-m slam_bench.slam.warmup" in ln]
    install = [i for i, ln in enumerate(lines) if 'pip" install' in ln and "-e" in ln]
    assert runs and install and runs[0] > install[0]
