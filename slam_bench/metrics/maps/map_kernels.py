"""The map metrics' numba kernels, in one module: the source of both the JIT kernels and the
ahead-of-time module that build_kernels.py compiles from it (kernels.py chooses).

Each kernel is documented where it is used: summary_rows in summary.py, label_stats in
labels.py, drop_unkept and harris_response in harris.py, sweep and sweep_graph in enclosed.py.
The AOT module exports the public functions here with the signatures in SIGNATURES (the types
their callers pass: they convert to them first, since an AOT function refuses any other).
Every kernel releases the GIL (the JIT's nogil; build_kernels sets it for pycc), so Python
threads share the work: harris.py runs harris_chunks and summary.py summary_rows in one thread
a core, and the corners and the enclosed areas run side by side. pycc compiles no `parallel`,
so only the JIT also shares drop_unkept's rows.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from slam_bench.metrics.maps.labels import BOTTOM, LEFT, RIGHT, TOP

__all__ = [
    "SIGNATURES",
    "drop_unkept",
    "harris_chunks",
    "label_stats",
    "summary_rows",
    "sweep",
    "sweep_graph",
]

SIGNATURES = {
    "summary_rows": "i8[::1](u1[:, ::1], i8, i8)",
    "label_stats": "Tuple((i8[::1], u1[::1]))(i4[:, ::1], i8)",
    "drop_unkept": "void(f4[:, ::1], i4[:, ::1], u1[::1])",
    "harris_chunks": "void(f4[:, ::1], f8[::1], f8[::1], i8, f8, f8, f4[:, ::1], i8, i8, i8)",
    "sweep": "i8[::1](i4[:, ::1], i8[::1], i8[::1], b1[::1], i8, i8[::1], i8[::1], i8[::1],"
    " i8[::1], i8)",
    "sweep_graph": "i8[::1](i8[::1], i8[::1], b1[::1], i8, i8[:, ::1], i8[::1], i8[::1], i8, i8,"
    " i8[::1], i8[:, ::1], i8[::1], i8)",
}


@njit(cache=True, nogil=True)
def _add_runs(row: np.ndarray, counts: np.ndarray) -> None:
    """counts[v] += the cells of value v in a non-empty row, counted run by run: a map row (or
    its labels) is long runs of one value, and one addition a run does not make every cell
    wait on the one before (1.7 ns a cell on the benchmark maps, 3.1 with four interleaved
    counters per value)."""
    value = row[0]
    run = 0
    for x in range(row.shape[0]):
        v = row[x]
        if v == value:
            run += 1
        else:
            counts[value] += run
            value = v
            run = 1
    counts[value] += run


@njit(cache=True, nogil=True)
def _first(row: np.ndarray, limit: int, start: int, stop: int, step: int) -> int:
    """Index of the first value below `limit` from start towards stop (exclusive), else -1."""
    for x in range(start, stop, step):
        if row[x] < limit:
            return x
    return -1


@njit(cache=True, nogil=True)
def summary_rows(cells: np.ndarray, r0: int, r1: int) -> np.ndarray:
    h, w = cells.shape
    hist = np.zeros(256, dtype=np.int64)
    unknown = 0
    box = np.array([w, h, -1, -1, w, h, -1, -1], dtype=np.int64)  # known, then free: x0 y0 x1 y1
    for y in range(r0, r1):
        row = cells[y]
        first = _first(row, 101, 0, w, 1)  # known: <= 100 percent
        if first < 0:
            unknown += w  # a row of unknown cells: nothing to count value by value
            continue
        last = _first(row, 101, w - 1, first - 1, -1)
        # only the known span is counted by value: the cells either side of it are unknown
        _add_runs(row[first : last + 1], hist)
        unknown += w - (last + 1 - first)
        box[0] = min(box[0], first)
        box[1] = min(box[1], y)
        box[2] = max(box[2], last)
        box[3] = y
        free_first = _first(row, 100, first, last + 1, 1)  # some freeness: < 100 percent
        if free_first >= 0:
            box[4] = min(box[4], free_first)
            box[5] = min(box[5], y)
            box[6] = max(box[6], _first(row, 100, last, free_first - 1, -1))
            box[7] = y
    out = np.zeros(264, dtype=np.int64)
    out[:101] = hist[:101]
    out[101] = unknown + hist[101:].sum()  # unknown cells inside the known spans too
    out[256:] = box
    return out


@njit(cache=True, nogil=True)
def label_stats(labels: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    h, w = labels.shape
    area = np.zeros(n, dtype=np.int64)
    edges = np.zeros(n, dtype=np.uint8)
    if w > 0:
        for y in range(h):  # labels come in long runs of one component
            _add_runs(labels[y], area)
    if h > 0 and w > 0:
        for x in range(w):
            edges[labels[0, x]] |= TOP
            edges[labels[h - 1, x]] |= BOTTOM
        for y in range(h):
            edges[labels[y, 0]] |= LEFT
            edges[labels[y, w - 1]] |= RIGHT
    return area, edges


@njit(cache=True, nogil=True, parallel=True)
def drop_unkept(s: np.ndarray, labels: np.ndarray, keep: np.ndarray) -> None:
    """s[~keep[labels]] = 0, in place (one pass; only the dropped cells are written)."""
    h, w = s.shape
    for y in prange(h):
        for x in range(w):
            if s[y, x] != 0.0 and not keep[labels[y, x]]:
                s[y, x] = 0.0


@njit(cache=True, nogil=True)
def _box_row(
    dx: np.ndarray,
    dy: np.ndarray,
    block: int,
    ab: int,
    pad: int,
    w: int,
    k: float,
    col_a: np.ndarray,
    col_b: np.ndarray,
    col_c: np.ndarray,
    orow: np.ndarray,
) -> None:
    """One output row: window sums of Dx², DxDy, Dy² (column sums, then along x), then R."""
    col_a[:] = 0.0
    col_b[:] = 0.0
    col_c[:] = 0.0
    for r in range(block):
        dxr = dx[r]
        dyr = dy[r]
        for x in range(pad - ab, pad + w + block):
            u = dxr[x]
            v = dyr[x]
            col_a[x] += u * u
            col_b[x] += u * v
            col_c[x] += v * v
    for x in range(w):
        a = 0.0
        b = 0.0
        c = 0.0
        for j in range(block):
            xx = pad + x + j - ab
            a += col_a[xx]
            b += col_b[xx]
            c += col_c[xx]
        orow[x] = a * c - b * b - k * (a + c) * (a + c)


@njit(cache=True, nogil=True)
def harris_chunks(
    s: np.ndarray,
    kd: np.ndarray,
    ks: np.ndarray,
    block: int,
    scale: float,
    k: float,
    out: np.ndarray,
    first_chunk: int,
    last_chunk: int,
    n_chunks: int,
) -> None:
    """The response rows of chunks first_chunk..last_chunk-1 of n_chunks into out (harris.py
    runs the chunks in threads: the rows of one chunk need no other's)."""
    h, w = s.shape
    nd, ns = kd.size, ks.size
    ad, as_ = nd // 2, ns // 2
    av = max(ad, as_)  # vertical reach of the two Sobel passes
    ab = block // 2
    pad = av + block  # zero columns either side: no bounds test in the x loops
    sobel3 = (
        nd == 3
        and ns == 3
        and kd[0] == -1.0
        and kd[1] == 0.0
        and kd[2] == 1.0
        and ks[0] == 1.0
        and ks[1] == 2.0
        and ks[2] == 1.0
    )
    for chunk in range(first_chunk, last_chunk):
        y0 = h * chunk // n_chunks
        y1 = h * (chunk + 1) // n_chunks
        # Dx, Dy of the rows a block of output rows needs, kept in a ring of `block` rows
        dx = np.zeros((block, w + 2 * pad), dtype=np.float64)
        dy = np.zeros((block, w + 2 * pad), dtype=np.float64)
        zero = np.zeros(w + 2 * pad, dtype=np.float32)
        rowx = np.zeros(w + 2 * pad, dtype=np.float64)  # s smoothed along y (for Dx)
        rowy = np.zeros(w + 2 * pad, dtype=np.float64)  # s differentiated along y (for Dy)
        col_a = np.zeros(w + 2 * pad, dtype=np.float64)
        col_b = np.zeros(w + 2 * pad, dtype=np.float64)
        col_c = np.zeros(w + 2 * pad, dtype=np.float64)
        first = y0 - ab
        for yy in range(first, y1 - ab + block - 1):
            slot = (yy - first) % block
            dxs = dx[slot]
            dys = dy[slot]
            if sobel3:  # the default aperture, taps written out so the loop vectorises
                up = s[yy - 1] if 0 <= yy - 1 < h else zero[:w]
                mid = s[yy] if 0 <= yy < h else zero[:w]
                dn = s[yy + 1] if 0 <= yy + 1 < h else zero[:w]
                for x in range(1, w - 1):
                    dxs[pad + x] = (
                        (up[x + 1] - up[x - 1])
                        + 2.0 * (mid[x + 1] - mid[x - 1])
                        + (dn[x + 1] - dn[x - 1])
                    ) * scale
                    dys[pad + x] = (
                        (dn[x - 1] - up[x - 1]) + 2.0 * (dn[x] - up[x]) + (dn[x + 1] - up[x + 1])
                    ) * scale
                for x in (0, w - 1):  # the edge columns, with zeros beyond
                    ul = up[x - 1] if x >= 1 else 0.0
                    ur = up[x + 1] if x + 1 < w else 0.0
                    ml = mid[x - 1] if x >= 1 else 0.0
                    mr = mid[x + 1] if x + 1 < w else 0.0
                    dl = dn[x - 1] if x >= 1 else 0.0
                    dr = dn[x + 1] if x + 1 < w else 0.0
                    dxs[pad + x] = ((ur - ul) + 2.0 * (mr - ml) + (dr - dl)) * scale
                    dys[pad + x] = ((dl - ul) + 2.0 * (dn[x] - up[x]) + (dr - ur)) * scale
            else:
                rowx[:] = 0.0
                rowy[:] = 0.0
                for i in range(2 * av + 1):
                    y = yy + i - av
                    if y < 0 or y >= h:
                        continue
                    ci = i - av + as_
                    di = i - av + ad
                    wsm = ks[ci] if 0 <= ci < ns else 0.0
                    wdr = kd[di] if 0 <= di < nd else 0.0
                    srow = s[y]
                    for x in range(w):
                        v = float(srow[x])
                        rowx[pad + x] += wsm * v
                        rowy[pad + x] += wdr * v
                for x in range(pad, pad + w):  # along x: derivative for Dx, smoothing for Dy
                    gx = 0.0
                    for j in range(nd):
                        gx += kd[j] * rowx[x + j - ad]
                    gy = 0.0
                    for j in range(ns):
                        gy += ks[j] * rowy[x + j - as_]
                    dxs[x] = gx * scale
                    dys[x] = gy * scale
            y = yy - block + 1 + ab  # the output row whose window ends at row yy
            if y < y0 or y >= y1:
                continue
            if block == 3:  # the default window, written out (3x less time than the loops)
                d0, d1, d2 = dx[0], dx[1], dx[2]
                e0, e1, e2 = dy[0], dy[1], dy[2]
                orow = out[y]
                for x in range(pad, pad + w):
                    a = 0.0
                    b = 0.0
                    c = 0.0
                    for xx in range(x - 1, x + 2):
                        u0, u1, u2 = d0[xx], d1[xx], d2[xx]
                        v0, v1, v2 = e0[xx], e1[xx], e2[xx]
                        a += u0 * u0 + u1 * u1 + u2 * u2
                        b += u0 * v0 + u1 * v1 + u2 * v2
                        c += v0 * v0 + v1 * v1 + v2 * v2
                    orow[x - pad] = a * c - b * b - k * (a + c) * (a + c)
            else:
                _box_row(dx, dy, block, ab, pad, w, k, col_a, col_b, col_c, out[y])


@njit(cache=True, nogil=True)
def _find(parent: np.ndarray, a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True, nogil=True)
def _union(
    parent: np.ndarray, area: np.ndarray, is_open: np.ndarray, a: int, b: int, min_area: int
) -> int:
    """Join the sets of a and b; the change in the count of closed sets of min_area cells."""
    a = _find(parent, a)
    b = _find(parent, b)
    if a == b:
        return 0
    change = 0
    if not is_open[a] and area[a] >= min_area:
        change -= 1
    if not is_open[b] and area[b] >= min_area:
        change -= 1
    if area[a] < area[b]:
        a, b = b, a
    parent[b] = a
    area[a] += area[b]
    is_open[a] = is_open[a] or is_open[b]
    if not is_open[a] and area[a] >= min_area:
        change += 1
    return change


@njit(cache=True, nogil=True)
def _add_cell(
    area: np.ndarray, is_open: np.ndarray, node: int, y: int, x: int, h: int, w: int, min_area: int
) -> int:
    """A free cell as a set of its own (open where it touches the image's edge); the change in
    the count of closed sets of min_area cells."""
    area[node] = 1
    is_open[node] = y == 0 or x == 0 or y == h - 1 or x == w - 1
    return 1 if not is_open[node] and min_area <= 1 else 0


@njit(cache=True, nogil=True)
def sweep(
    labels: np.ndarray,
    parent: np.ndarray,
    area: np.ndarray,
    is_open: np.ndarray,
    n_base: int,
    rows: np.ndarray,
    cols: np.ndarray,
    pct: np.ndarray,
    cutoffs: np.ndarray,
    min_area: int,
) -> np.ndarray:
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
            closed += _add_cell(area, is_open, node, y, x, h, w, min_area)
            labels[y, x] = node
            for k in range(4):
                yy = y + (1 if k == 0 else -1 if k == 1 else 0)
                xx = x + (1 if k == 2 else -1 if k == 3 else 0)
                if yy < 0 or yy >= h or xx < 0 or xx >= w or labels[yy, xx] == 0:
                    continue
                closed += _union(parent, area, is_open, node, labels[yy, xx], min_area)
            i += 1
        out[j] = closed
    return out


@njit(cache=True, nogil=True)
def sweep_graph(
    parent: np.ndarray,
    area: np.ndarray,
    is_open: np.ndarray,
    n_base: int,
    pairs: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    h: int,
    w: int,
    pct: np.ndarray,
    neighbours: np.ndarray,
    cutoffs: np.ndarray,
    min_area: int,
) -> np.ndarray:
    """_sweep on a graph instead of a label image, for maps worked in strips: nodes 1..n_base-1
    are the strips' base components (joined first along `pairs`, the strip boundaries), then
    the added cells in cutoff order; neighbours[i] holds cell i's four neighbours as a base
    node (> 0), -(1 + the index of an added cell) (< 0), or 0 (never free on this side)."""
    for k in range(pairs.shape[0]):
        _union(parent, area, is_open, pairs[k, 0], pairs[k, 1], min_area)
    closed = 0
    for r in range(1, n_base):
        if parent[r] == r and not is_open[r] and area[r] >= min_area:
            closed += 1
    out = np.empty(cutoffs.size, dtype=np.int64)
    added = np.zeros(rows.size, dtype=np.bool_)
    i = 0
    for j in range(cutoffs.size):
        while i < rows.size and pct[i] < cutoffs[j]:
            y, x = rows[i], cols[i]
            node = n_base + i
            closed += _add_cell(area, is_open, node, y, x, h, w, min_area)
            added[i] = True
            for k in range(4):
                v = neighbours[i, k]
                if v == 0:
                    continue
                if v > 0:
                    other = v
                else:
                    if not added[-v - 1]:
                        continue
                    other = n_base + (-v - 1)
                closed += _union(parent, area, is_open, node, other, min_area)
            i += 1
        out[j] = closed
    return out
