"""Number of corners (docs/metrics.md §2.2): LoG structure, specks removed, Harris, each once.

Pipeline on the "freeness" image (1 - p for known cells, 0 for unknown, so free space is
bright and walls and unknown alike are dark; the structure is the boundary of free space):
1. Gaussian blur (sigma) + Laplacian: |LoG|.
2. cells below `structure_threshold` x the |LoG| of a sharp free/occupied edge are dropped;
   8-connected groups smaller than `min_component_area` removed (small obstacles, noise).
3. cv2.cornerHarris on what is left; a cell is corner-like when its response exceeds
   `harris_threshold` x the response at a clean right angle.
4. corner-like cells within `merge_distance` are joined (dilation) and each joined blob is
   one corner, so a corner is counted once, never per pixel; the background is not a blob.
Beyond the grid everything is unknown (0). The work is cropped to the free cells' bounding box
and zero-padded by the operators' reach, which is exact: all-zero input gives zero response.
"""
from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps.harris import drop_unkept, harris_response
from slam_bench.metrics.maps.params import CornerParams, resolve

_FREENESS_LUT = np.zeros(256, dtype=np.uint8)  # int8 cell (as uint8) -> 100 * (1 - p)
_FREENESS_LUT[:101] = 100 - np.arange(101)
AMPLITUDE = 100.0  # freeness of a free cell, in the units the filters see


def freeness_image(data: np.ndarray) -> np.ndarray:
    """uint8 100 * (1 - p) for known cells, 0 for unknown (the paper's remap, in percent)."""
    return cv2.LUT(np.ascontiguousarray(data, dtype=np.int8).view(np.uint8), _FREENESS_LUT)


def _margin(p: CornerParams) -> int:
    return (int(math.ceil(4 * p.gaussian_sigma)) + 1 + p.laplacian_ksize // 2
            + p.harris_block_size + p.harris_ksize // 2 + p.merge_distance // 2 + 3)


def _log_magnitude(f: np.ndarray, p: CornerParams) -> np.ndarray:
    """|Laplacian of Gaussian| of a zero-padded image (converted to float32 here, so that the
    caller holds no float copy: on a large map each float image is 4 bytes a cell)."""
    blurred = cv2.GaussianBlur(f.astype(np.float32, copy=False), (0, 0), p.gaussian_sigma)
    lap = cv2.Laplacian(blurred, cv2.CV_32F, ksize=p.laplacian_ksize)
    del blurred
    return np.abs(lap, out=lap)


def _structure_groups(s: np.ndarray, threshold: float,
                      min_area: int) -> tuple[np.ndarray, np.ndarray]:
    """(labels, keep): the 8-connected groups of cells > threshold, and per label whether it is
    kept (at least min_area cells; label 0, the rest, never). The cleaned structure is s where
    keep[labels], which harris_response reads without making it."""
    mask = (s > np.float32(threshold)).view(np.uint8)  # s is float32: compare as float32
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8,
                                                           ltype=cv2.CV_32S)
    keep = (stats[:, cv2.CC_STAT_AREA] >= min_area).astype(np.uint8)
    keep[0] = 0  # label 0 is the background
    return labels, keep


def _harris(s: np.ndarray, p: CornerParams, threshold: float) -> np.ndarray:
    """Harris response of the cleaned structure of the |LoG| image s (cleaned in place)."""
    labels, keep = _structure_groups(s, threshold, p.min_component_area)
    drop_unkept(s, labels, keep)
    return harris_response(s, p.harris_block_size, p.harris_ksize, p.harris_k)


@lru_cache(maxsize=32)
def _references(p: CornerParams) -> tuple[float, float]:
    """(|LoG| peak of a sharp straight edge, Harris response at a clean right angle).

    Measured on a free square in unknown, with the same operators, so both thresholds mean
    the same thing whatever sigma and apertures are.
    """
    side = 40 + int(12 * p.gaussian_sigma)
    m = _margin(p) + 4
    square = np.zeros((side + 2 * m, side + 2 * m), dtype=np.float32)
    square[m:m + side, m:m + side] = AMPLITUDE
    s = _log_magnitude(square, p)
    edge_peak = float(s[m + side // 2].max())
    if edge_peak <= 0:
        return 1.0, 1.0
    corner_peak = float(_harris(s, p, p.structure_threshold * edge_peak).max())
    return edge_peak, corner_peak if corner_peak > 0 else 1.0


def count_corners(grid: OccupancyGrid, params: CornerParams | dict | None = None,
                  notes: list[str] | None = None) -> int:
    """Structural corners of the free space. More = doubled or bent walls, lower quality."""
    p = resolve(CornerParams, params, "corners")
    notes = notes if notes is not None else []
    f = freeness_image(grid.data)
    x, y, w, h = cv2.boundingRect(f)  # of the cells with some freeness
    if w == 0 or h == 0:
        notes.append("corners: the map has no free cell, so no structure: reported 0")
        return 0
    m = _margin(p)
    f = cv2.copyMakeBorder(f[y:y + h, x:x + w], m, m, m, m, cv2.BORDER_CONSTANT, value=0)
    edge_peak, corner_peak = _references(p)
    s = _log_magnitude(f, p)
    del f
    response = _harris(s, p, p.structure_threshold * edge_peak)
    del s
    # float32 response against the threshold as float32, as numpy compared them before
    corner_like: np.ndarray = (
        response > np.float32(p.harris_threshold * corner_peak)).view(np.uint8)
    if p.merge_distance > 0:
        d = p.merge_distance + 1
        corner_like = cv2.dilate(corner_like,
                                 cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d, d)))
    n = int(cv2.connectedComponents(corner_like, connectivity=8, ltype=cv2.CV_32S)[0]) - 1
    if not np.asarray(grid.data).any():
        notes.append(f"corners: every cell is free; the only structure is the grid's own"
                     f" outline (beyond it is unknown): reported {n}")
    return n
