"""The faster map metrics give what straightforward references give: the corners pipeline with
cv2.cornerHarris and a materialised cleaned image (as before the speed-up), the Harris response
itself, the loader's look-up tables, and compute_map_metrics' shared histogram and threads."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

import slam_bench.metrics.maps.corners as corners
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps import compute_map_metrics, load_map, write_map
from slam_bench.metrics.maps.enclosed import count_enclosed_areas, enclosed_counts
from slam_bench.metrics.maps.harris import harris_response
from slam_bench.metrics.maps.occupied import occupied_proportion
from slam_bench.metrics.maps.params import CornerParams, EnclosedParams


def _reference_corners(grid: OccupancyGrid, p: CornerParams) -> int:
    """The corners metric written plainly with OpenCV (docs/metrics.md §2.2)."""

    def log(f: np.ndarray) -> np.ndarray:
        blurred = cv2.GaussianBlur(f, (0, 0), p.gaussian_sigma)
        return np.abs(cv2.Laplacian(blurred, cv2.CV_32F, ksize=p.laplacian_ksize))

    def clean(s: np.ndarray, threshold: float) -> np.ndarray:
        mask = np.where(s > threshold, np.uint8(255), np.uint8(0))
        _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        keep = (stats[:, cv2.CC_STAT_AREA] >= p.min_component_area).astype(np.uint8)
        keep[0] = 0
        return cv2.copyTo(s, keep[labels])

    def harris(s: np.ndarray) -> np.ndarray:
        return cv2.cornerHarris(s, p.harris_block_size, p.harris_ksize, p.harris_k)

    m = corners._margin(p)
    side = 40 + int(12 * p.gaussian_sigma)
    square = np.zeros((side + 2 * m + 8, side + 2 * m + 8), dtype=np.float32)
    square[m + 4 : m + 4 + side, m + 4 : m + 4 + side] = corners.AMPLITUDE
    s = log(square)
    edge = float(s[m + 4 + side // 2].max())
    peak = float(harris(clean(s, p.structure_threshold * edge)).max())
    f = corners.freeness_image(grid.data)
    x, y, w, h = cv2.boundingRect(f)
    if w == 0:
        return 0
    f = cv2.copyMakeBorder(f[y : y + h, x : x + w], m, m, m, m, cv2.BORDER_CONSTANT, value=0)
    r = harris(clean(log(f.astype(np.float32)), p.structure_threshold * edge))
    like = np.where(r > p.harris_threshold * peak, np.uint8(255), np.uint8(0))
    if p.merge_distance > 0:
        d = p.merge_distance + 1
        like = cv2.dilate(like, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d, d)))
    return int(cv2.connectedComponents(like, connectivity=8)[0]) - 1


def _random_map(rng: np.random.Generator, size: int) -> OccupancyGrid:
    """Rooms of random size and angle, blurred walls, noise, specks and unknown patches."""
    occ: np.ndarray = np.zeros((size, size), dtype=np.float32)
    known = np.zeros((size, size), dtype=np.uint8)
    for _ in range(int(rng.integers(2, 7))):
        c = tuple(float(v) for v in rng.uniform(size * 0.2, size * 0.8, 2))
        wh = tuple(float(v) for v in rng.uniform(size * 0.1, size * 0.4, 2))
        box = cv2.boxPoints((c, wh, float(rng.uniform(0, 90)))).astype(np.int32)
        cv2.fillPoly(known, [box], 1)
        cv2.polylines(occ, [box], True, 1.0, int(rng.integers(1, 4)))
    occ = cv2.GaussianBlur(occ, (0, 0), float(rng.uniform(0.3, 1.2)))
    occ = occ + rng.random(occ.shape, dtype=np.float32) * float(rng.uniform(0, 0.1))
    specks = rng.integers(0, size, (size, 2))
    occ[specks[:, 0], specks[:, 1]] = 1.0
    data = np.rint(np.clip(occ, 0, 1) * 100).astype(np.int8)
    data[known == 0] = -1
    holes = rng.integers(0, size, (size // 4, 2))
    data[holes[:, 0], holes[:, 1]] = -1
    return OccupancyGrid(data=data, resolution=0.05)


@pytest.mark.parametrize("seed", range(8))
def test_corners_equal_the_plain_opencv_pipeline(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = _random_map(rng, int(rng.integers(120, 320)))
    p = CornerParams()
    assert corners.count_corners(grid, p) == _reference_corners(grid, p)


@pytest.mark.parametrize(
    "params",
    [
        {"harris_ksize": 1},
        {"harris_ksize": 5},
        {"harris_ksize": 7},
        {"harris_block_size": 2},
        {"harris_block_size": 5},
        {"gaussian_sigma": 2.0, "laplacian_ksize": 5},
        {"min_component_area": 0, "merge_distance": 0},
        {"harris_k": 0.1, "harris_threshold": 0.3},
    ],
)
def test_corners_equal_the_plain_pipeline_for_other_parameters(params: dict) -> None:
    grid = _random_map(np.random.default_rng(len(str(params))), 220)
    p = CornerParams(**params)
    assert corners.count_corners(grid, p) == _reference_corners(grid, p)


@pytest.mark.parametrize("seed", range(4))
def test_corners_by_strips_equal_the_whole_image(seed: int) -> None:
    """The strip-wise path (huge maps) counts what the whole-image path counts, whatever the
    strip height: strips thinner than their context, blobs and groups across boundaries."""
    rng = np.random.default_rng(50 + seed)
    grid = _random_map(rng, int(rng.integers(150, 320)))
    params = [
        CornerParams(),
        CornerParams(min_component_area=0, merge_distance=0),
        CornerParams(gaussian_sigma=2.0, laplacian_ksize=5, harris_block_size=5),
    ]
    p = params[seed % len(params)]
    whole = corners.count_corners(grid, p)
    for rows in (5, 40, int(rng.integers(41, 200))):
        assert corners.count_corners(grid, p, strip_rows=rows) == whole, rows


@pytest.mark.parametrize("seed", range(5))
def test_enclosed_by_strips_equal_the_whole_image(seed: int) -> None:
    """The strip-wise sweep (huge maps) gives the whole-image sweep's count at every unknown
    level: components and added cells across strip boundaries, one-row strips, min_area 1."""
    rng = np.random.default_rng(70 + seed)
    grid = _random_map(rng, int(rng.integers(120, 300)))
    p = EnclosedParams(unknown_steps=int(rng.choice([16, 256])), min_area=[1, 3, 20][seed % 3])
    whole = enclosed_counts(grid, p)
    for rows in (1, 2, 13, int(rng.integers(14, 150))):
        assert enclosed_counts(grid, p, strip_rows=rows) == whole, rows


@pytest.mark.parametrize("ksize", [1, 3, 5, 7])
@pytest.mark.parametrize("block", [1, 2, 3, 4])
def test_harris_response_is_opencvs_to_float32_precision(ksize: int, block: int) -> None:
    rng = np.random.default_rng(ksize * 10 + block)
    img = np.zeros((70, 90), dtype=np.float32)
    img[15:55, 12:78] = (rng.random((40, 66)) < 0.3) * rng.random((40, 66)) * 60
    ref = cv2.cornerHarris(img, block, ksize, 0.04)
    got = harris_response(img, block, ksize, 0.04)
    assert got.dtype == np.float32 and got.shape == ref.shape
    scale = float(np.abs(ref).max())
    assert np.abs(got - ref).max() <= 1e-5 * scale
    assert math.isclose(float(got.max()), float(ref.max()), rel_tol=1e-5)


def test_the_shared_histogram_and_threads_change_nothing() -> None:
    grid = _random_map(np.random.default_rng(42), 260)
    notes: list[str] = []
    expected = {
        "occupied_proportion": occupied_proportion(grid, None, notes),
        "corners": corners.count_corners(grid, None, notes),
        "enclosed_areas": count_enclosed_areas(grid, None, notes),
    }
    got = compute_map_metrics(grid)
    assert {k: got[k] for k in expected} == expected
    assert got["notes"] == notes


@pytest.mark.parametrize("mode", ["scale", "trinary"])
def test_the_loader_reads_what_a_plain_lookup_reads(tmp_path: Path, mode: str) -> None:
    grid = _random_map(np.random.default_rng(5), 150)
    write_map(grid, tmp_path / "m.yaml", mode=mode)
    got = load_map(tmp_path / "m.yaml")
    assert got.data.flags["C_CONTIGUOUS"] and got.data.dtype == np.int8
    if mode == "scale":
        assert np.array_equal(got.data, grid.data)  # scale mode is lossless
    img = cv2.imread(str(tmp_path / "m.pgm"), cv2.IMREAD_UNCHANGED)
    bare = load_map(tmp_path / "m.pgm")
    lut = np.rint(100.0 * (1.0 - np.arange(256) / 255.0)).astype(np.int8)
    lut[205] = -1
    assert np.array_equal(bare.data, lut[img][::-1])
