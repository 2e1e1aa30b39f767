"""The map kernels' two builds (metrics/maps/kernels.py): the AOT module that setup-env.sh
builds is installed and current, computes what the JIT computes, and is set aside when stale."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps import kernels as kernels_module
from slam_bench.metrics.maps.enclosed import enclosed_counts
from slam_bench.metrics.maps.kernels import (
    KERNELS_ENV,
    aot_current,
    aot_kernels,
    jit_kernels,
    kernels,
    source_digest,
)
from slam_bench.metrics.maps.params import EnclosedParams


@pytest.fixture(scope="module")
def aot():
    module = aot_kernels()
    assert module is not None, (
        "the AOT map kernels are not installed or stale: run"
        " scripts/setup-env.sh (python -m"
        " slam_bench.metrics.maps.build_kernels says why not)"
    )
    return module


def test_the_aot_build_is_used_unless_jit_is_asked_for(aot, monkeypatch) -> None:
    assert kernels() is aot
    monkeypatch.setenv(KERNELS_ENV, "jit")
    assert kernels() is jit_kernels()


@pytest.mark.parametrize("seed", range(3))
def test_label_stats_and_drop_unkept_agree(aot, seed: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(1, 200, 2))
    mask = (rng.random((h, w)) < 0.5).astype(np.uint8)
    n, labels = cv2.connectedComponents(mask, connectivity=8, ltype=cv2.CV_32S)
    got, want = aot.label_stats(labels, n), jit_kernels().label_stats(labels, n)
    assert [a.tolist() for a in got] == [a.tolist() for a in want]
    keep = (rng.random(n) < 0.5).astype(np.uint8)
    s = rng.random((h, w)).astype(np.float32)
    s_aot, s_jit = s.copy(), s.copy()
    aot.drop_unkept(s_aot, labels, keep)
    jit_kernels().drop_unkept(s_jit, labels, keep)
    assert np.array_equal(s_aot, s_jit)


@pytest.mark.parametrize("ksize, block", [(3, 3), (3, 2), (5, 3), (3, 5)])
def test_harris_response_agrees(monkeypatch, ksize: int, block: int) -> None:
    """harris_response (its chunks in threads) on either build, and one call of the JIT's
    harris_chunks over all chunks: the same floats."""
    from slam_bench.metrics.maps.harris import _sobel_taps, harris_response

    rng = np.random.default_rng(ksize * 10 + block)
    s = np.ascontiguousarray(rng.random((397, 131)).astype(np.float32) * 100)
    monkeypatch.delenv(KERNELS_ENV, raising=False)
    got = harris_response(s, block, ksize, 0.04)
    monkeypatch.setenv(KERNELS_ENV, "jit")
    want = harris_response(s, block, ksize, 0.04)
    assert np.array_equal(got, want)
    kd, ks = _sobel_taps(ksize)
    whole = np.zeros_like(s)
    jit_kernels().harris_chunks(
        s, kd, ks, block, 1.0 / (float(1 << (ksize - 1)) * block), 0.04, whole, 0, 12, 12
    )
    assert np.array_equal(got, whole)


@pytest.mark.parametrize("strip_rows", [None, 7])
def test_the_sweeps_agree(monkeypatch, strip_rows: int | None) -> None:
    """sweep (a label image) and sweep_graph (strips): the counts at every level, both builds."""
    rng = np.random.default_rng(11)
    values = np.array([-1, 0, 100, 10, 30, 50, 70, 90])
    for _ in range(15):
        h, w = (int(v) for v in rng.integers(8, 60, size=2))
        d = rng.choice(values, size=(h, w), p=rng.dirichlet(np.ones(values.size)))
        grid = OccupancyGrid(data=d.astype(np.int8), resolution=0.05)
        params = EnclosedParams(min_area=int(rng.integers(1, 4)))
        monkeypatch.delenv(KERNELS_ENV, raising=False)
        got = enclosed_counts(grid, params, strip_rows=strip_rows)
        monkeypatch.setenv(KERNELS_ENV, "jit")
        want = enclosed_counts(grid, params, strip_rows=strip_rows)
        assert got == want


def test_a_stale_aot_build_is_set_aside(aot, tmp_path: Path, monkeypatch) -> None:
    """Edited kernel sources (the digest differs) mean the JIT, not yesterday's compiled code."""
    for name in kernels_module._SOURCES:
        shutil.copy(Path(kernels_module.__file__).parent / name, tmp_path / name)
    monkeypatch.setattr(kernels_module, "_HERE", tmp_path)
    assert aot.source_digest() == source_digest()
    with open(tmp_path / "map_kernels.py", "a", encoding="utf-8") as fh:
        fh.write("\n# an edit\n")
    assert aot.source_digest() != source_digest()
    aot_kernels.cache_clear()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # build_kernels --if-stale asks without a warning
            assert not aot_current()
        with pytest.warns(RuntimeWarning, match="stale.*build_kernels --if-stale"):
            assert aot_kernels() is None
        assert kernels() is jit_kernels()
    finally:
        aot_kernels.cache_clear()


def test_aot_kernels_release_the_gil(aot) -> None:
    """Another thread runs while an AOT kernel does (the metrics' two threads rely on it).

    With a switch interval far longer than the calls, a kernel that held the GIL would leave
    the other thread no moment to run between the two reads of its counter; one that releases
    it lets it count during a call. Up to 20 calls (~1 s of the 10 s interval): on a loaded
    machine (CI's test workers on two cores) the other thread may not get a core during one
    call of ~0.05 s, which once failed a single-call version."""
    import sys
    import threading
    import time

    from slam_bench.metrics.maps.harris import _sobel_taps

    s = np.ascontiguousarray(np.random.default_rng(3).random((1000, 1000), dtype=np.float32))
    kd, ks = _sobel_taps(3)
    out = np.zeros_like(s)
    ticks, stop = [0], threading.Event()

    def spin() -> None:
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0)  # gives the GIL back at once: the main thread never waits for it

    interval = sys.getswitchinterval()
    sys.setswitchinterval(10.0)
    thread = threading.Thread(target=spin)
    try:
        thread.start()
        time.sleep(0.05)  # the spinner starts while this thread sleeps
        before = ticks[0]
        for _ in range(20):
            aot.harris_chunks(s, kd, ks, 3, 1.0 / 12.0, 0.04, out, 0, 31, 31)  # ~0.05 s
            if ticks[0] != before:
                break
        counted = ticks[0] - before
    finally:
        stop.set()
        sys.setswitchinterval(interval)
        thread.join()
    assert counted > 0


def test_an_aot_build_for_another_cpu_is_set_aside(aot, monkeypatch) -> None:
    """The AOT build is compiled for the CPU it was built on: on another one (other features,
    e.g. a container image moved), the JIT serves."""
    assert kernels_module.cpu_features()  # Linux: the first CPU's flags
    monkeypatch.setattr(kernels_module, "cpu_features", lambda: b"flags : fpu sse2")
    aot_kernels.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="stale"):
            assert aot_kernels() is None
    finally:
        monkeypatch.undo()
        aot_kernels.cache_clear()
    assert aot_kernels() is aot
