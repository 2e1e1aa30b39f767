"""Which build of the map metrics' kernels (map_kernels.py) a process uses: the ahead-of-time
module where it is installed and was built from the current sources, else numba's JIT.

Why: a process that evaluates one map (the recorder's final evaluation in every run,
`slam-bench evaluate --map`) spent about half of its time in numba, with every kernel already
in numba's disk cache: its import and, at the first call of any kernel, its registry set-up
(which imports scipy.linalg for BLAS; docs/performance.md). The AOT module (built by
build_kernels.py, which scripts/setup-env.sh runs) needs numpy only. The JIT serves where it is
absent, stale (its digest of the sources and the CPU's features differs: the sources were
edited since, or the package moved to another CPU, e.g. in a container image) or forced with
SLAM_BENCH_MAP_KERNELS=jit; both builds compute the same (test/metrics/test_map_kernels.py).
"""

from __future__ import annotations

import hashlib
import importlib
import os
import warnings
from functools import cache
from pathlib import Path
from types import ModuleType

__all__ = [
    "AOT_MODULE",
    "KERNELS_ENV",
    "STALE_MESSAGE",
    "aot_current",
    "aot_kernels",
    "cpu_features",
    "jit_kernels",
    "kernels",
    "source_digest",
]

AOT_MODULE = "slam_bench.metrics.maps._map_kernels_aot"
KERNELS_ENV = "SLAM_BENCH_MAP_KERNELS"  # "jit": never the AOT module (tests, comparisons)
_HERE = Path(__file__).resolve().parent
# what the compiled code depends on: the kernels, the constants they import, how they are built
_SOURCES = ("map_kernels.py", "labels.py", "build_kernels.py")


def cpu_features() -> bytes:
    """The first CPU's feature line in /proc/cpuinfo (b"" where there is none). The AOT build is
    compiled for the CPU it is built on (pycc's generic x86-64 target ran the Harris response
    1.8x slower than the JIT), so a machine with other features must not run it."""
    try:
        with open("/proc/cpuinfo", "rb") as fh:
            for line in fh:
                if line.startswith((b"flags", b"Features")):
                    return line.strip()
                if not line.strip():
                    break
    except OSError:
        pass
    return b""


def source_digest() -> int:
    """A 62-bit digest of the kernels' sources and this CPU's features, which the AOT module
    returns as it was built."""
    h = hashlib.blake2b(digest_size=8)
    for name in _SOURCES:
        h.update((_HERE / name).read_bytes())
    h.update(cpu_features())
    return int.from_bytes(h.digest(), "little") >> 2


STALE_MESSAGE = (
    "the compiled map kernels are stale (their sources or this CPU changed since"
    " they were built): numba's JIT serves, ~1.5 s slower to start a process;"
    " `python -m slam_bench.metrics.maps.build_kernels --if-stale` rebuilds them"
)


@cache
def aot_kernels() -> ModuleType | None:
    """The AOT module when it is installed and current, else None. A stale one is said once
    per process (a RuntimeWarning): it is set aside silently otherwise, and every recorder's
    final evaluation then pays numba's start-up without a hint why."""
    module = _installed_aot()
    if module is None:
        return None
    if module.source_digest() != source_digest():
        warnings.warn(STALE_MESSAGE, RuntimeWarning, stacklevel=2)
        return None
    return module


def aot_current() -> bool:
    """The AOT module is installed and current (build_kernels --if-stale asks, without the
    warning aot_kernels gives)."""
    module = _installed_aot()
    return module is not None and module.source_digest() == source_digest()


def _installed_aot() -> ModuleType | None:
    try:
        return importlib.import_module(AOT_MODULE)
    except ImportError:
        return None


@cache
def jit_kernels() -> ModuleType:
    return importlib.import_module("slam_bench.metrics.maps.map_kernels")


def kernels() -> ModuleType:
    """The kernels to call: label_stats, drop_unkept, harris_response, sweep, sweep_graph."""
    if os.environ.get(KERNELS_ENV) != "jit":
        aot = aot_kernels()
        if aot is not None:
            return aot
    return jit_kernels()
