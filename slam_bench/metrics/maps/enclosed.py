"""Enclosed areas (docs/metrics.md §2.3): Otsu, closed free regions, max over unknown's grey.

The map image is grey = rint(255 * (1 - p)) (free white, occupied black). Unknown cells get
grey level u, swept from 0 (occupied) to 255 (free). For each u the whole image is binarised
with Otsu's threshold T(u) (pixels > T are free) and the closed regions are counted: the holes
that Suzuki-Abe border following (cv2.findContours, RETR_CCOMP) finds in the occupied cells.
The answer is the maximum over u. OpenCV takes the frame outside the image as free, so a free
region reaching the map edge is open and the region outside the map is never an enclosed area.

Suzuki & Abe pair 8-connected occupied cells with 4-connected free ones; each hole border
bounds exactly one 4-connected free component that does not reach the frame. The sweep counts
those components directly, because then the work can be shared between levels:
- Otsu depends only on the histogram, so T(u) for all u comes from the known cells' histogram
  plus the unknown count at bin u, with no image pass;
- the binarisation depends only on which cells are free: a known cell is free when its percent
  is below a cutoff K(T), an unknown one when u > T. For each of the two unknown sides, the free
  sets of the distinct cutoffs are nested, so the components are labelled once (OpenCV) at the
  smallest free set and the cells that become free as K grows are merged in by union-find.
`count_holes` (cv2.findContours) is the literal definition; the tests check the sweep equals it
at every level. The work is cropped to the known cells' bounding box plus one unknown cell, which
is exact: everything outside is unknown and connected to the frame.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import cv2
import numpy as np
from numba import njit

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps.occupied import occupancy_histogram
from slam_bench.metrics.maps.params import EnclosedParams, resolve

_FLT_EPSILON = float(np.finfo(np.float32).eps)
PARALLEL_MAX_CELLS = 50_000_000  # larger crops sweep one side at a time (memory, not speed)
GREY_OF_PERCENT = np.rint(255.0 * (1.0 - np.arange(101) / 100.0)).astype(np.int64)


def otsu_thresholds(hists: np.ndarray) -> np.ndarray:
    """Otsu's threshold of each row of (n, 256) histograms, as cv2.threshold(THRESH_OTSU).

    Same rule as OpenCV: maximise q1 q2 (mu1 - mu2)^2 over t, skip t where a class is
    (numerically) empty, keep the first maximum, 0 when none. Pixels > t are foreground.
    """
    h = np.atleast_2d(np.asarray(hists, dtype=np.float64))
    total = h.sum(axis=1, keepdims=True)
    p = h / np.where(total > 0, total, 1.0)
    i = np.arange(h.shape[1], dtype=np.float64)
    q1 = np.cumsum(p, axis=1)
    q2 = 1.0 - q1
    m1 = np.cumsum(i * p, axis=1)
    mu = m1[:, -1:]
    valid = (np.minimum(q1, q2) >= _FLT_EPSILON) & (np.maximum(q1, q2) <= 1.0 - _FLT_EPSILON)
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma = q1 * q2 * (m1 / q1 - (mu - m1) / q2) ** 2
    sigma = np.where(valid, sigma, -1.0)
    best = np.argmax(sigma, axis=1)
    return np.where(np.take_along_axis(sigma, best[:, None], 1)[:, 0] > 0, best, 0)


def unknown_levels(steps: int) -> np.ndarray:
    """Grey levels tried for unknown, 0 (occupied) .. 255 (free)."""
    return np.unique(np.rint(np.linspace(0.0, 255.0, steps)).astype(np.int64))


def binarisations(grid: OccupancyGrid, params: EnclosedParams, *,
                  histogram: tuple[np.ndarray, int] | None = None) -> list[tuple[int, bool, int]]:
    """Distinct (cutoff K, unknown_free, first u) of the sweep: known cells with percent < K
    are free, unknown cells are free when unknown_free. In order of u. `histogram`: the
    grid's occupancy_histogram, when the caller has it already."""
    known, n_unknown = histogram if histogram is not None else occupancy_histogram(grid)
    hist_known = np.zeros(256, dtype=np.int64)
    np.add.at(hist_known, GREY_OF_PERCENT, known)
    levels = unknown_levels(params.unknown_steps)
    hists = np.repeat(hist_known[None, :], levels.size, axis=0)
    hists[np.arange(levels.size), levels] += n_unknown
    thresholds = otsu_thresholds(hists)
    present = np.flatnonzero(known)
    seen: dict[tuple[int, bool], tuple[int, bool, int]] = {}
    for u, t in zip(levels.tolist(), thresholds.tolist()):
        cutoff = int(np.count_nonzero(GREY_OF_PERCENT > t))  # grey falls as percent rises
        # same binarisation <=> same present percents below the cutoff, same unknown side
        key = (int(np.count_nonzero(present < cutoff)), u > t)
        if key not in seen:
            seen[key] = (cutoff, u > t, u)
    return list(seen.values())


def count_holes(occupied: np.ndarray) -> int:
    """Suzuki-Abe hole borders (cv2.findContours, RETR_CCOMP) of a uint8 occupied mask.

    The literal definition of the closed regions at one binarisation (no minimum area); the
    tests check the sweep against it.
    """
    _, hierarchy = cv2.findContours(occupied, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return 0
    return int(np.count_nonzero(hierarchy[0, :, 3] >= 0))  # RETR_CCOMP: holes have a parent


@njit(cache=True, nogil=True)
def _find(parent: np.ndarray, a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True, nogil=True)
def _sweep(labels: np.ndarray, parent: np.ndarray, area: np.ndarray, is_open: np.ndarray,
           n_base: int, rows: np.ndarray, cols: np.ndarray, pct: np.ndarray,
           cutoffs: np.ndarray, min_area: int) -> np.ndarray:
    """Closed-region count after adding, in cutoff order, the cells with pct < each cutoff.

    labels: 4-connected labels of the smallest free set (0 = occupied), updated in place;
    parent/area/is_open: per node, base components first (node = label), then added cells.
    """
    h, w = labels.shape
    closed = 0
    for r in range(1, n_base):
        if not is_open[r] and area[r] >= min_area:
            closed += 1
    out = np.empty(cutoffs.size, dtype=np.int64)
    i = 0
    for j in range(cutoffs.size):
        while i < rows.size and pct[i] < cutoffs[j]:
            y, x = rows[i], cols[i]
            node = n_base + i
            area[node] = 1
            is_open[node] = y == 0 or x == 0 or y == h - 1 or x == w - 1
            if not is_open[node] and min_area <= 1:
                closed += 1
            labels[y, x] = node
            for k in range(4):
                yy = y + (1 if k == 0 else -1 if k == 1 else 0)
                xx = x + (1 if k == 2 else -1 if k == 3 else 0)
                if yy < 0 or yy >= h or xx < 0 or xx >= w or labels[yy, xx] == 0:
                    continue
                a = _find(parent, node)
                b = _find(parent, labels[yy, xx])
                if a == b:
                    continue
                if not is_open[a] and area[a] >= min_area:
                    closed -= 1
                if not is_open[b] and area[b] >= min_area:
                    closed -= 1
                if area[a] < area[b]:
                    a, b = b, a
                parent[b] = a
                area[a] += area[b]
                is_open[a] = is_open[a] or is_open[b]
                if not is_open[a] and area[a] >= min_area:
                    closed += 1
            i += 1
        out[j] = closed
    return out


def _sweep_side(percent: np.ndarray, cutoffs: list[int], unknown_free: bool,
                min_area: int) -> list[int]:
    """Closed-region counts for ascending cutoffs with unknown on one side."""
    k0, k1 = cutoffs[0], cutoffs[-1]
    lut = np.zeros(256, dtype=np.uint8)  # 1 = free in the smallest free set
    lut[:k0] = 1
    lut[101:] = 1 if unknown_free else 0
    free = cv2.LUT(percent, lut)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4,
                                                           ltype=cv2.CV_32S)
    h, w = percent.shape
    left, top = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    right = left + stats[:, cv2.CC_STAT_WIDTH]
    bottom = top + stats[:, cv2.CC_STAT_HEIGHT]
    rows, cols = np.nonzero(cv2.inRange(percent, k0, k1 - 1))  # k0 <= percent < k1
    pct = percent[rows, cols]
    order = np.argsort(pct, kind="stable")
    rows, cols, pct = rows[order], cols[order], pct[order]
    total = n + rows.size
    parent = np.arange(total, dtype=np.int64)
    area = np.zeros(total, dtype=np.int64)
    area[:n] = stats[:, cv2.CC_STAT_AREA]
    is_open = np.zeros(total, dtype=np.bool_)
    is_open[:n] = (left == 0) | (top == 0) | (right == w) | (bottom == h)
    counts = _sweep(labels, parent, area, is_open, n, rows.astype(np.int64),
                    cols.astype(np.int64), pct.astype(np.int64),
                    np.asarray(cutoffs, dtype=np.int64), int(min_area))
    return counts.tolist()


def _crop(data: np.ndarray) -> np.ndarray:
    known = ((data >= 0) & (data <= 100)).astype(np.uint8)
    x, y, w, h = cv2.boundingRect(known)
    r0, r1 = max(y - 1, 0), min(y + h + 1, data.shape[0])
    c0, c1 = max(x - 1, 0), min(x + w + 1, data.shape[1])
    return np.ascontiguousarray(data[r0:r1, c0:c1])


def enclosed_counts(grid: OccupancyGrid, params: EnclosedParams, *,
                    histogram: tuple[np.ndarray, int] | None = None) -> dict[int, int]:
    """Closed-region count at each unknown grey level that starts a distinct binarisation.

    The two sides of the unknown (occupied, free) are independent sweeps: the second runs in
    a thread beside the first (OpenCV and the numba sweep release the GIL)."""
    percent = _crop(np.asarray(grid.data, dtype=np.int8)).view(np.uint8)  # >100: unknown
    sweep = binarisations(grid, params, histogram=histogram)
    groups = [(side, sorted((k, u) for k, s, u in sweep if s == side)) for side in (False, True)]
    groups = [(side, group) for side, group in groups if group]

    def side_counts(side: bool, group: list[tuple[int, int]]) -> dict[int, int]:
        counts = _sweep_side(percent, [k for k, _ in group], side, params.min_area)
        return {u: c for (_, u), c in zip(group, counts)}

    result: dict[int, int] = {}
    if len(groups) == 2 and percent.size <= PARALLEL_MAX_CELLS:  # else one side at a time
        with ThreadPoolExecutor(max_workers=1) as pool:
            other = pool.submit(side_counts, *groups[1])
            result.update(side_counts(*groups[0]))
            result.update(other.result())
    else:
        for side, group in groups:
            result.update(side_counts(side, group))
    return dict(sorted(result.items()))


def count_enclosed_areas(grid: OccupancyGrid, params: EnclosedParams | dict | None = None,
                         notes: list[str] | None = None, *,
                         histogram: tuple[np.ndarray, int] | None = None) -> int:
    """Max number of free regions bounded by occupied/unknown cells. More = lower quality."""
    p = resolve(EnclosedParams, params, "enclosed_areas")
    notes = notes if notes is not None else []
    data = np.asarray(grid.data, dtype=np.int8)
    if not ((data >= 0) & (data <= 100)).any():
        notes.append("enclosed_areas: the map has no known cell: reported 0")
        return 0
    best = max(enclosed_counts(grid, p, histogram=histogram).values())
    if best == 0 and not (data != 0).any():
        notes.append("enclosed_areas: every cell is free, nothing can enclose an area:"
                     " reported 0")
    return best
