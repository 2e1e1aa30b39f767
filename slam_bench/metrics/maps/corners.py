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
from slam_bench.metrics.maps.labels import label_stats
from slam_bench.metrics.maps.params import CornerParams, resolve
from slam_bench.metrics.maps.summary import MapSummary, map_summary

_FREENESS_LUT = np.zeros(256, dtype=np.uint8)  # int8 cell (as uint8) -> 100 * (1 - p)
_FREENESS_LUT[:101] = 100 - np.arange(101)
AMPLITUDE = 100.0  # freeness of a free cell, in the units the filters see


def freeness_image(data: np.ndarray) -> np.ndarray:
    """uint8 100 * (1 - p) for known cells, 0 for unknown (the paper's remap, in percent)."""
    return cv2.LUT(np.ascontiguousarray(data, dtype=np.int8).view(np.uint8), _FREENESS_LUT)


# Maps above this many (padded, cropped) cells are worked in strips of about STRIP_CELLS.
STRIP_MIN_CELLS = 60_000_000
STRIP_CELLS = 24_000_000


def _margin(p: CornerParams) -> int:
    return (
        int(math.ceil(4 * p.gaussian_sigma))
        + 1
        + p.laplacian_ksize // 2
        + p.harris_block_size
        + p.harris_ksize // 2
        + p.merge_distance // 2
        + 3
    )


def _log_magnitude(f: np.ndarray, p: CornerParams) -> np.ndarray:
    """|Laplacian of Gaussian| of a zero-padded image (converted to float32 here, so that the
    caller holds no float copy: on a large map each float image is 4 bytes a cell)."""
    blurred = cv2.GaussianBlur(f.astype(np.float32, copy=False), (0, 0), p.gaussian_sigma)
    lap = cv2.Laplacian(blurred, cv2.CV_32F, ksize=p.laplacian_ksize)
    del blurred
    return np.abs(lap, out=lap)


def _structure_groups(
    s: np.ndarray, threshold: float, min_area: int
) -> tuple[np.ndarray, np.ndarray]:
    """(labels, keep): the 8-connected groups of cells > threshold, and per label whether it is
    kept (at least min_area cells; label 0, the rest, never). The cleaned structure is s where
    keep[labels], which harris_response reads without making it."""
    mask = (s > np.float32(threshold)).view(np.uint8)  # s is float32: compare as float32
    n, labels = cv2.connectedComponents(mask, connectivity=8, ltype=cv2.CV_32S)
    keep = (label_stats(labels, n)[0] >= min_area).astype(np.uint8)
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
    square[m : m + side, m : m + side] = AMPLITUDE
    s = _log_magnitude(square, p)
    edge_peak = float(s[m + side // 2].max())
    if edge_peak <= 0:
        return 1.0, 1.0
    corner_peak = float(_harris(s, p, p.structure_threshold * edge_peak).max())
    return edge_peak, corner_peak if corner_peak > 0 else 1.0


def _corner_like(
    f: np.ndarray, p: CornerParams, edge_peak: float, corner_peak: float
) -> np.ndarray:
    """uint8 mask of the corner-like cells of a zero-padded freeness image, dilated by the
    merge distance: what step 4 counts the blobs of."""
    s = _log_magnitude(f, p)
    response = _harris(s, p, p.structure_threshold * edge_peak)
    del s
    # float32 response against the threshold as float32, as numpy compared them before
    corner_like: np.ndarray = (response > np.float32(p.harris_threshold * corner_peak)).view(
        np.uint8
    )
    if p.merge_distance > 0:
        d = p.merge_distance + 1
        corner_like = cv2.dilate(corner_like, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d, d)))
    return corner_like


def _strip_reach(p: CornerParams) -> int:
    """Rows beyond a strip that its corner-like mask depends on: the LoG and Harris apertures,
    the dilation, and the small-group removal (a group is cut at the strip's edge, but one that
    reaches that far from the strip has at least min_component_area cells, so it is kept, as
    in the whole image)."""
    return _margin(p) + max(p.min_component_area, 1) + 1


def _count_blobs_by_strips(
    data: np.ndarray,
    box: tuple[int, int, int, int],
    p: CornerParams,
    edge_peak: float,
    corner_peak: float,
    strip_rows: int,
) -> int:
    """Step 4's blob count over the padded freeness image, a strip of rows at a time, without
    the whole image or its float copies: each strip is computed with `_strip_reach` rows of
    context either side (so its mask is the whole image's, cell for cell), its blobs are
    labelled, and blobs that touch across a strip boundary (8-connected) are joined."""
    x, y, w, h = box
    m = _margin(p)
    reach = _strip_reach(p)
    height = h + 2 * m  # rows of the padded image; padded row r is data row y - m + r
    parent: dict[int, int] = {}

    def find(a: int) -> int:
        while parent.get(a, a) != a:
            a = parent[a]
        return a

    n_blobs = 0
    offset = 0
    last_row: np.ndarray | None = None  # global labels of the previous strip's last row
    for r0 in range(0, height, strip_rows):
        r1 = min(r0 + strip_rows, height)
        a0, a1 = max(r0 - reach, 0), min(r1 + reach, height)
        d0, d1 = max(y - m + a0, y), min(y - m + a1, y + h)  # data rows inside the crop
        f = freeness_image(data[d0:d1, x : x + w]) if d1 > d0 else np.zeros((0, w), np.uint8)
        top = (d0 - (y - m)) - a0 if d1 > d0 else a1 - a0
        bottom = (a1 - a0) - top - f.shape[0]
        f = cv2.copyMakeBorder(f, top, bottom, m, m, cv2.BORDER_CONSTANT, value=0)
        core = np.ascontiguousarray(_corner_like(f, p, edge_peak, corner_peak)[r0 - a0 : r1 - a0])
        del f
        n, labels = cv2.connectedComponents(core, connectivity=8, ltype=cv2.CV_32S)
        n_blobs += n - 1
        first = np.where(labels[0] > 0, labels[0] + offset, 0)
        if last_row is not None:  # join blobs across the boundary (8-neighbours)
            for shift in (-1, 0, 1):
                up = last_row[max(shift, 0) : len(last_row) + min(shift, 0)]
                dn = first[max(-shift, 0) : len(first) + min(-shift, 0)]
                both = (up > 0) & (dn > 0)
                for a, b in set(zip(up[both].tolist(), dn[both].tolist())):
                    ra, rb = find(a), find(b)
                    if ra != rb:
                        parent[rb] = ra
                        n_blobs -= 1
        last_row = np.where(labels[-1] > 0, labels[-1] + offset, 0)
        offset += n
    return n_blobs


def count_corners(
    grid: OccupancyGrid,
    params: CornerParams | dict | None = None,
    notes: list[str] | None = None,
    *,
    strip_rows: int | None = None,
    summary: MapSummary | None = None,
) -> int:
    """Structural corners of the free space. More = doubled or bent walls, lower quality.

    A map of more than STRIP_MIN_CELLS cells (or any, with `strip_rows`) is worked a strip of
    rows at a time, with the same count: its float images would otherwise take 4 bytes a cell
    each, several at once (6.5 GB peak on a 20,000 x 20,000 map). `summary`: the grid's
    map_summary, when the caller has it already."""
    p = resolve(CornerParams, params, "corners")
    notes = notes if notes is not None else []
    data = np.asarray(grid.data)
    summary = summary if summary is not None else map_summary(grid)
    x, y, w, h = summary.free_box  # of the cells with some freeness
    if w == 0 or h == 0:
        notes.append("corners: the map has no free cell, so no structure: reported 0")
        return 0
    m = _margin(p)
    edge_peak, corner_peak = _references(p)
    if strip_rows is None and (h + 2 * m) * (w + 2 * m) > STRIP_MIN_CELLS:
        strip_rows = max(256, STRIP_CELLS // (w + 2 * m))
    if strip_rows is not None:
        n = _count_blobs_by_strips(
            data, (x, y, w, h), p, edge_peak, corner_peak, max(1, int(strip_rows))
        )
    else:
        f = cv2.copyMakeBorder(
            freeness_image(data[y : y + h, x : x + w]), m, m, m, m, cv2.BORDER_CONSTANT, value=0
        )
        corner_like = _corner_like(f, p, edge_peak, corner_peak)
        del f
        n = int(cv2.connectedComponents(corner_like, connectivity=8, ltype=cv2.CV_32S)[0]) - 1
    if summary.all_free:
        notes.append(
            f"corners: every cell is free; the only structure is the grid's own"
            f" outline (beyond it is unknown): reported {n}"
        )
    return n
