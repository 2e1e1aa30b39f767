"""Harris corner response (the cv2.cornerHarris definition) in numba, for the corners metric;
drop_unkept clears the removed small groups in place (no masked copy of the image).

cv2.cornerHarris(src, blockSize, ksize, k) is: Dx, Dy = Sobel derivatives of order 1 (aperture
ksize, scaled by 1 / (2^(ksize-1) blockSize)); A, B, C = sums of Dx², DxDy, Dy² over the
blockSize x blockSize window (anchor at blockSize // 2); R = AC - B² - k (A + C)². Here the
same, with the image taken as 0 beyond its edge (the corners metric pads its image with zeros
wider than every operator reaches, so OpenCV's reflected border sees zeros as well) and the
sums in float64 (OpenCV sums in float64 too and rounds the products to float32 first; the
last-bit differences this leaves cannot move a count unless a response sits within float32
rounding of the threshold; test/test_map_metrics_fast.py compares the counts with the plain
OpenCV pipeline on random maps and parameter sets). On the 4000 x 4000 benchmark map it takes
about half the CPU of cv2.cornerHarris plus the masking it needed, and its rows are
independent, so prange shares them between the cores.
"""
from __future__ import annotations

import cv2
import numpy as np
from numba import njit, prange

__all__ = ["drop_unkept", "harris_response"]


def _kernels(ksize: int) -> tuple[np.ndarray, np.ndarray]:
    """(derivative, smoothing) 1-D taps of OpenCV's Sobel of order 1 with aperture ksize."""
    deriv, smooth = cv2.getDerivKernels(1, 0, ksize, normalize=False, ktype=cv2.CV_64F)
    return np.ascontiguousarray(deriv.ravel()), np.ascontiguousarray(smooth.ravel())


@njit(cache=True, nogil=True, parallel=True)
def _drop_unkept(s: np.ndarray, labels: np.ndarray, keep: np.ndarray) -> None:
    """s[~keep[labels]] = 0, in place (one pass; only the dropped cells are written)."""
    h, w = s.shape
    for y in prange(h):
        for x in range(w):
            if s[y, x] != 0.0 and not keep[labels[y, x]]:
                s[y, x] = 0.0


@njit(cache=True, nogil=True)
def _box_row(dx: np.ndarray, dy: np.ndarray, block: int, ab: int, pad: int, w: int, k: float,
             col_a: np.ndarray, col_b: np.ndarray, col_c: np.ndarray, orow: np.ndarray) -> None:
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


@njit(cache=True, nogil=True, parallel=True)
def _response(s: np.ndarray, kd: np.ndarray, ks: np.ndarray, block: int, scale: float,
              k: float) -> np.ndarray:
    h, w = s.shape
    nd, ns = kd.size, ks.size
    ad, as_ = nd // 2, ns // 2
    av = max(ad, as_)  # vertical reach of the two Sobel passes
    ab = block // 2
    pad = av + block  # zero columns either side: no bounds test in the x loops
    sobel3 = nd == 3 and ns == 3 and kd[0] == -1.0 and kd[1] == 0.0 and kd[2] == 1.0 \
        and ks[0] == 1.0 and ks[1] == 2.0 and ks[2] == 1.0
    out = np.zeros((h, w), dtype=np.float32)
    n_chunks = max(1, min(64, h // 32))
    for chunk in prange(n_chunks):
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
                    dxs[pad + x] = ((up[x + 1] - up[x - 1]) + 2.0 * (mid[x + 1] - mid[x - 1])
                                    + (dn[x + 1] - dn[x - 1])) * scale
                    dys[pad + x] = ((dn[x - 1] - up[x - 1]) + 2.0 * (dn[x] - up[x])
                                    + (dn[x + 1] - up[x + 1])) * scale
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
    return out


def harris_response(s: np.ndarray, block_size: int, ksize: int, k: float,
                    labels: np.ndarray | None = None,
                    keep: np.ndarray | None = None) -> np.ndarray:
    """float32 R of cv2.cornerHarris(s', block_size, ksize, k), where s' is s with the cells
    whose label is not kept set to 0 (labels int32 as s, keep uint8 per label; no labels:
    all of s)."""
    s = np.ascontiguousarray(s, dtype=np.float32)
    if labels is not None and keep is not None:
        s = s.copy()
        drop_unkept(s, labels, keep)
    kd, ks = _kernels(ksize)
    scale = 1.0 / (float(1 << (ksize - 1)) * block_size)
    return _response(s, kd, ks, int(block_size), scale, float(k))


def drop_unkept(s: np.ndarray, labels: np.ndarray, keep: np.ndarray) -> None:
    """Set the cells of s whose label is not kept to 0, in place (s float32, C order)."""
    _drop_unkept(s, np.ascontiguousarray(labels, dtype=np.int32),
                 np.ascontiguousarray(keep, dtype=np.uint8))
