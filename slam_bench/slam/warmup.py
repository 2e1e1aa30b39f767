"""Compile the built-in SLAMs' numba kernels before anything is timed.

Every built-in node runs `warm_up` on a throw-away core before it subscribes to the scans, so
compilation is not counted in the first scan's latency. The kernels are numba JIT functions
cached on disk (`cache=True`, in the `__pycache__` folders beside their sources): a machine or
container image whose cache is empty compiles them in each SLAM's first run, inside the
harness's start-up limit (`limits.startup_timeout_s`), which a busy machine can exceed.

`python -m slam_bench.slam.warmup` (run by scripts/setup-env.sh, and so in the container
image's build) runs that same warm-up, and then a short drive through the fake room, for
every built-in core, which fills the cache for the machine it runs on. It is idempotent: with
the cache filled, numba loads the kernels instead of compiling them. The cache is valid for the
sources and the CPU it was made with; numba compiles again, on first use, for any other.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam.base import SlamCore
from slam_bench.slam.registry import BUILTINS

WARMUP_BEAMS = 360
# The drive after the node's own warm-up: enough scans for the kernels a node reaches only
# later in a run (gmapping's resampling, a graph SLAM's submap and optimisation steps).
DRIVE_SCANS = 60


def _scan(stamp: float) -> LaserScan:
    """A closed, non-circular room around the sensor (the same scan at every pose)."""
    angles = np.linspace(-np.pi, np.pi, WARMUP_BEAMS, endpoint=False)
    ranges = (4.0 + np.cos(3 * angles)).astype(np.float32)
    return LaserScan(
        stamp=stamp,
        ranges=ranges,
        angle_min=float(angles[0]),
        angle_increment=float(angles[1] - angles[0]),
        range_min=0.1,
        range_max=30.0,
    )


def warm_up(core_factory: Callable[[dict[str, Any]], SlamCore], params: dict[str, Any]) -> None:
    """Run a throw-away core on two fake scans: what each built-in node does before it
    subscribes, so compilation happens before the first real scan, not inside its latency."""
    core = core_factory(params)
    for i, odom in enumerate((Pose2D(0.0, 0.0, 0.0), Pose2D(0.05, 0.0, 0.01))):
        core.process(_scan(float(i)), odom)
    core.occupancy_grid()
    core.close()  # a background thread the throw-away core started


def drive(core: SlamCore, scans: int = DRIVE_SCANS) -> None:
    """A slow arc through the fake room with one large step half-way (what a sweep over the
    odometry's error window answers), then what a node does at the end of a sequence."""
    for i in range(scans):
        jump = 0.0 if i < scans // 2 else 1.0
        core.process(_scan(0.1 * i), Pose2D(0.02 * i + jump, 0.01 * i, 0.01 * i + 0.5 * jump))
    core.finish()
    core.final_trajectory()
    core.occupancy_grid()
    core.close()


def warm(name: str) -> float:
    """Warm one built-in's kernels (slam/registry.py); the seconds it took."""
    start = time.monotonic()
    slam = BUILTINS[name]
    warm_up(slam.make_core, slam.defaults())
    drive(slam.make_core(slam.defaults()))
    return time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m slam_bench.slam.warmup",
        description="Compile the built-in SLAMs' numba kernels into numba's cache.",
    )
    parser.add_argument("names", nargs="*", help=f"built-ins to warm ({', '.join(BUILTINS)}; all)")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in BUILTINS]
    if unknown:
        parser.error(f"unknown built-in {unknown[0]!r} (known: {', '.join(BUILTINS)})")
    for name in args.names or list(BUILTINS):
        print(f"warmup: {name}: {warm(name):.1f} s", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
