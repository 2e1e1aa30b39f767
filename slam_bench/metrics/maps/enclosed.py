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

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps.kernels import kernels
from slam_bench.metrics.maps.labels import BOTTOM, LEFT, RIGHT, TOP, label_stats
from slam_bench.metrics.maps.occupied import occupancy_histogram
from slam_bench.metrics.maps.params import EnclosedParams, resolve
from slam_bench.metrics.maps.summary import MapSummary, map_summary

_FLT_EPSILON = float(np.finfo(np.float32).eps)
PARALLEL_MAX_CELLS = 50_000_000  # larger crops sweep one side at a time (memory, not speed)
STRIP_MIN_CELLS = 60_000_000  # larger crops are labelled in strips of about STRIP_CELLS
STRIP_CELLS = 24_000_000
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


def binarisations(
    grid: OccupancyGrid, params: EnclosedParams, *, histogram: tuple[np.ndarray, int] | None = None
) -> list[tuple[int, bool, int]]:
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


def _int64(a: np.ndarray | list[int]) -> np.ndarray:
    """C-ordered int64, the type the compiled sweeps take (the AOT build accepts no other)."""
    return np.ascontiguousarray(a, dtype=np.int64)


def _nonzero(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.nonzero of a uint8 mask (rows, cols in row-major order, int64), by cv2.findNonZero:
    the same cells in the same order, in a fraction of numpy's time."""
    points = cv2.findNonZero(mask)
    if points is None:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty.copy()
    xy = points.reshape(-1, 2)
    return xy[:, 1].astype(np.int64), xy[:, 0].astype(np.int64)


def _sweep_side(
    percent: np.ndarray, cutoffs: list[int], unknown_free: bool, min_area: int
) -> list[int]:
    """Closed-region counts for ascending cutoffs with unknown on one side."""
    k0, k1 = cutoffs[0], cutoffs[-1]
    lut = np.zeros(256, dtype=np.uint8)  # 1 = free in the smallest free set
    lut[:k0] = 1
    lut[101:] = 1 if unknown_free else 0
    free = cv2.LUT(percent, lut)
    n, labels = cv2.connectedComponents(free, connectivity=4, ltype=cv2.CV_32S)
    del free  # a huge map's peak memory is this side's labels: hold nothing else map-sized
    base_area, edges = label_stats(labels, n)
    rows, cols = _nonzero(cv2.inRange(percent, k0, k1 - 1))  # k0 <= percent < k1
    pct = percent[rows, cols]
    order = np.argsort(pct, kind="stable")
    rows, cols, pct = rows[order], cols[order], pct[order]
    del order
    total = n + rows.size
    parent = np.arange(total, dtype=np.int64)
    area = np.zeros(total, dtype=np.int64)
    area[:n] = base_area
    is_open = np.zeros(total, dtype=np.bool_)
    is_open[:n] = edges != 0
    counts = kernels().sweep(
        labels,
        parent,
        area,
        is_open,
        n,
        _int64(rows),
        _int64(cols),
        _int64(pct),
        _int64(cutoffs),
        int(min_area),
    )
    return counts.tolist()


def _sweep_side_strips(
    percent: np.ndarray, cutoffs: list[int], unknown_free: bool, min_area: int, strip_rows: int
) -> list[int]:
    """_sweep_side with the base components labelled a strip of rows at a time, so that no
    map-sized label image exists (4 bytes a cell): each strip's components get global node
    numbers, components that touch across a strip boundary are joined in the sweep, and each
    added cell keeps only its four neighbours' nodes. Counts equal _sweep_side's."""
    k0, k1 = cutoffs[0], cutoffs[-1]
    lut = np.zeros(256, dtype=np.uint8)  # 1 = free in the smallest free set
    lut[:k0] = 1
    lut[101:] = 1 if unknown_free else 0
    h, w = percent.shape
    areas: list[np.ndarray] = [np.zeros(1, dtype=np.int64)]  # node 0: none
    opens: list[np.ndarray] = [np.ones(1, dtype=np.bool_)]
    pairs: list[np.ndarray] = []
    cells: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # rows, cols, base neighbours
    offset = 1
    prev_last: np.ndarray | None = None  # global nodes of the previous strip's last row
    pending: tuple[np.ndarray, np.ndarray] | None = None  # its added cells' down neighbours
    for r0 in range(0, h, strip_rows):
        r1 = min(r0 + strip_rows, h)
        strip = np.ascontiguousarray(percent[r0:r1])
        n, labels = cv2.connectedComponents(cv2.LUT(strip, lut), connectivity=4, ltype=cv2.CV_32S)
        strip_area, edges = label_stats(labels, n)
        areas.append(strip_area[1:])
        sides = (LEFT | RIGHT) | (TOP if r0 == 0 else 0) | (BOTTOM if r1 == h else 0)
        opens.append((edges[1:] & sides) != 0)  # the map's edges, not the strip's
        nodes = labels  # strip labels as global node numbers (0 stays "not free")
        np.add(nodes, offset - 1, out=nodes, where=nodes > 0)
        del labels
        if prev_last is not None:
            both = (prev_last > 0) & (nodes[0] > 0)
            pairs.append(np.column_stack([prev_last[both], nodes[0][both]]))
        if pending is not None:  # the previous strip's last-row cells: their down neighbour
            index, x = pending
            cells[-1][2][index, 1] = nodes[0][x]
        ys, xs = _nonzero(cv2.inRange(strip, k0, k1 - 1))  # k0 <= percent < k1
        nb = np.zeros((ys.size, 4), dtype=np.int64)  # up, down, left, right: base nodes
        sh = r1 - r0
        inner = ys > 0
        nb[inner, 0] = nodes[ys[inner] - 1, xs[inner]]
        if prev_last is not None:
            nb[~inner, 0] = prev_last[xs[~inner]]
        inner = ys < sh - 1
        nb[inner, 1] = nodes[ys[inner] + 1, xs[inner]]
        pending = (np.flatnonzero(~inner), xs[~inner]) if r1 < h else None
        inner = xs > 0
        nb[inner, 2] = nodes[ys[inner], xs[inner] - 1]
        inner = xs < w - 1
        nb[inner, 3] = nodes[ys[inner], xs[inner] + 1]
        cells.append((ys + r0, xs, nb))
        prev_last = nodes[-1].copy()
        del nodes
        offset += n - 1
    rows = np.concatenate([c[0] for c in cells]).astype(np.int64)
    cols = np.concatenate([c[1] for c in cells]).astype(np.int64)
    nbs = np.concatenate([c[2] for c in cells])
    del cells
    pct = percent[rows, cols].astype(np.int64)
    order = np.argsort(pct, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    # neighbours that are added cells: by their row-major position (rows, cols are in that
    # order), as -(1 + their rank in the sweep); base nodes stay as they are
    lin = rows * w + cols
    for k, (dy, dx) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        y, x = rows + dy, cols + dx
        ok = (nbs[:, k] == 0) & (y >= 0) & (y < h) & (x >= 0) & (x < w)
        pos = np.searchsorted(lin, y[ok] * w + x[ok])
        pos = np.minimum(pos, lin.size - 1)
        hit = lin[pos] == y[ok] * w + x[ok]
        column = nbs[:, k]
        sel = np.flatnonzero(ok)[hit]
        column[sel] = -(1 + rank[pos[hit]])
    rows, cols, pct, nbs = rows[order], cols[order], pct[order], nbs[order]
    area = np.concatenate(areas)
    n_base = area.size
    total = n_base + rows.size
    area = np.concatenate([area, np.zeros(rows.size, dtype=np.int64)])
    is_open = np.concatenate([np.concatenate(opens), np.zeros(rows.size, dtype=np.bool_)])
    parent = np.arange(total, dtype=np.int64)
    pair_array = (np.concatenate(pairs) if pairs else np.zeros((0, 2), np.int64)).astype(np.int64)
    counts = kernels().sweep_graph(
        parent,
        area,
        is_open,
        n_base,
        _int64(pair_array),
        _int64(rows),
        _int64(cols),
        h,
        w,
        _int64(pct),
        _int64(nbs),
        _int64(cutoffs),
        int(min_area),
    )
    return counts.tolist()


def _crop(data: np.ndarray, known_box: tuple[int, int, int, int]) -> np.ndarray:
    """The known cells' bounding box plus one cell, as a view (OpenCV reads strided rows, so a
    huge map is not copied)."""
    x, y, w, h = known_box
    if w == 0 or h == 0:
        return data[0:0, 0:0]
    r0, r1 = max(y - 1, 0), min(y + h + 1, data.shape[0])
    c0, c1 = max(x - 1, 0), min(x + w + 1, data.shape[1])
    return data[r0:r1, c0:c1]


def enclosed_counts(
    grid: OccupancyGrid,
    params: EnclosedParams,
    *,
    summary: MapSummary | None = None,
    strip_rows: int | None = None,
) -> dict[int, int]:
    """Closed-region count at each unknown grey level that starts a distinct binarisation.

    The two sides of the unknown (occupied, free) are independent sweeps: the second runs in
    a thread beside the first (OpenCV and the numba sweep release the GIL). A crop of more than
    STRIP_MIN_CELLS cells (or any, with `strip_rows`) is labelled a strip of rows at a time.
    `summary`: the grid's map_summary, when the caller has it already."""
    summary = summary if summary is not None else map_summary(grid)
    data = np.ascontiguousarray(grid.data, dtype=np.int8)
    percent = _crop(data, summary.known_box).view(np.uint8)  # >100: unknown
    sweep = binarisations(grid, params, histogram=summary.histogram)
    if percent.size == 0:  # no known cell: nothing is free at any level, nothing is enclosed
        return dict(sorted((u, 0) for _, _, u in sweep))
    groups = [(side, sorted((k, u) for k, s, u in sweep if s == side)) for side in (False, True)]
    groups = [(side, group) for side, group in groups if group]
    if strip_rows is None and percent.size > STRIP_MIN_CELLS:
        strip_rows = max(64, STRIP_CELLS // max(percent.shape[1], 1))

    def side_counts(side: bool, group: list[tuple[int, int]]) -> dict[int, int]:
        cutoffs = [k for k, _ in group]
        counts = (
            _sweep_side(percent, cutoffs, side, params.min_area)
            if strip_rows is None
            else _sweep_side_strips(
                percent, cutoffs, side, params.min_area, max(1, int(strip_rows))
            )
        )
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


def count_enclosed_areas(
    grid: OccupancyGrid,
    params: EnclosedParams | dict | None = None,
    notes: list[str] | None = None,
    *,
    summary: MapSummary | None = None,
) -> int:
    """Max number of free regions bounded by occupied/unknown cells. More = lower quality.
    `summary`: the grid's map_summary, when the caller has it already."""
    p = resolve(EnclosedParams, params, "enclosed_areas")
    notes = notes if notes is not None else []
    summary = summary if summary is not None else map_summary(grid)
    if not summary.histogram[0].any():
        notes.append("enclosed_areas: the map has no known cell: reported 0")
        return 0
    best = max(enclosed_counts(grid, p, summary=summary).values())
    if best == 0 and summary.all_free:
        notes.append("enclosed_areas: every cell is free, nothing can enclose an area: reported 0")
    return best
