"""metrics/maps/summary.py: one pass gives what OpenCV's separate passes gave (cv2.calcHist's
histogram, cv2.boundingRect of the known and of the free cells), in one thread or several,
with either build of the kernel."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps import summary as summary_module
from slam_bench.metrics.maps.corners import freeness_image
from slam_bench.metrics.maps.kernels import KERNELS_ENV
from slam_bench.metrics.maps.occupied import occupancy_histogram
from slam_bench.metrics.maps.summary import map_summary


def _grid(data: np.ndarray) -> OccupancyGrid:
    return OccupancyGrid(data=data, resolution=0.05)


def _known_box(data: np.ndarray) -> tuple[int, int, int, int]:
    x, y, w, h = cv2.boundingRect(((data >= 0) & (data <= 100)).astype(np.uint8))
    return x, y, w, h


def _random_data(rng: np.random.Generator) -> np.ndarray:
    h, w = (int(v) for v in rng.integers(1, 260, 2))
    data = rng.integers(-128, 128, (h, w)).astype(np.int8)  # any byte: >100 and <0 unknown
    if rng.random() < 0.5:  # a known block inside unknown, with 100 % walls on its rim
        data[:] = -1
        y0, x0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        y1, x1 = int(rng.integers(y0, h)) + 1, int(rng.integers(x0, w)) + 1
        data[y0:y1, x0:x1] = rng.integers(0, 101, (y1 - y0, x1 - x0))
        data[y0, x0:x1] = 100
    return data


def _check(data: np.ndarray) -> None:
    s = map_summary(_grid(data))
    known, unknown = occupancy_histogram(_grid(data))
    assert s.histogram[0].tolist() == known.tolist() and s.histogram[1] == unknown
    assert s.known_box == _known_box(data)
    assert s.free_box == cv2.boundingRect(freeness_image(data))
    assert s.all_free == (data.size > 0 and not data.any())


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("threads", [False, True])
def test_summary_is_opencvs_histogram_and_boxes(seed: int, threads: bool, monkeypatch) -> None:
    if threads:  # rows split between threads, also more threads than some maps have rows
        monkeypatch.setattr(summary_module, "PARALLEL_MIN_CELLS", 1)
    _check(_random_data(np.random.default_rng(seed)))


@pytest.mark.parametrize("jit", [False, True])
def test_edge_cases(jit: bool, monkeypatch) -> None:
    if jit:
        monkeypatch.setenv(KERNELS_ENV, "jit")
    for data in (
        np.full((5, 7), -1, np.int8),
        np.zeros((3, 4), np.int8),
        np.full((1, 1), 100, np.int8),
        np.full((2, 9), 99, np.int8),
        np.zeros((0, 0), np.int8),
        np.zeros((0, 5), np.int8),
    ):
        _check(data)
    big = np.full((300, 300), -1, np.int8)
    big[299, 0] = 0
    big[0, 299] = 100  # known, not free
    _check(big)
    _check(np.asfortranarray(big))  # not C-ordered: copied for the kernel
    s = map_summary(_grid(big))
    assert s.known_box == (0, 0, 300, 300) and s.free_box == (0, 299, 1, 1)


def test_all_free_needs_every_cell_free() -> None:
    assert map_summary(_grid(np.zeros((4, 4), np.int8))).all_free
    one = np.zeros((4, 4), np.int8)
    one[2, 2] = -1
    assert not map_summary(_grid(one)).all_free
