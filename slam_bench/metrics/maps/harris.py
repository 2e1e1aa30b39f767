"""Harris corner response (the cv2.cornerHarris definition), compiled (map_kernels.py), for the
corners metric; drop_unkept clears the removed small groups in place (no masked copy of the
image).

cv2.cornerHarris(src, blockSize, ksize, k) is: Dx, Dy = Sobel derivatives of order 1 (aperture
ksize, scaled by 1 / (2^(ksize-1) blockSize)); A, B, C = sums of Dx², DxDy, Dy² over the
blockSize x blockSize window (anchor at blockSize // 2); R = AC - B² - k (A + C)². Here the
same, with the image taken as 0 beyond its edge (the corners metric pads its image with zeros
wider than every operator reaches, so OpenCV's reflected border sees zeros as well) and the
sums in float64 (OpenCV sums in float64 too and rounds the products to float32 first; the
last-bit differences this leaves cannot move a count unless a response sits within float32
rounding of the threshold; test/metrics/test_map_metrics_fast.py compares the counts with the plain
OpenCV pipeline on random maps and parameter sets). On the 4000 x 4000 benchmark map it takes
about half the CPU of cv2.cornerHarris plus the masking it needed, and its rows are
independent, so chunks of rows run in one thread a core (the kernels release the GIL).
"""

from __future__ import annotations

import cv2
import numpy as np

from slam_bench.metrics.maps.kernels import kernels
from slam_bench.metrics.maps.parallel import in_parts

__all__ = ["drop_unkept", "harris_response"]

CHUNK_ROWS = 32  # rows of a chunk at least: each recomputes `block` rows of derivatives
MAX_CHUNKS = 64


def _sobel_taps(ksize: int) -> tuple[np.ndarray, np.ndarray]:
    """(derivative, smoothing) 1-D taps of OpenCV's Sobel of order 1 with aperture ksize."""
    deriv, smooth = cv2.getDerivKernels(1, 0, ksize, normalize=False, ktype=cv2.CV_64F)
    return np.ascontiguousarray(deriv.ravel()), np.ascontiguousarray(smooth.ravel())


def harris_response(
    s: np.ndarray,
    block_size: int,
    ksize: int,
    k: float,
    labels: np.ndarray | None = None,
    keep: np.ndarray | None = None,
) -> np.ndarray:
    """float32 R of cv2.cornerHarris(s', block_size, ksize, k), where s' is s with the cells
    whose label is not kept set to 0 (labels int32 as s, keep uint8 per label; no labels:
    all of s)."""
    s = np.ascontiguousarray(s, dtype=np.float32)
    if labels is not None and keep is not None:
        s = s.copy()
        drop_unkept(s, labels, keep)
    kd, ks = _sobel_taps(ksize)
    scale = 1.0 / (float(1 << (ksize - 1)) * block_size)
    out = np.zeros(s.shape, dtype=np.float32)
    n_chunks = max(1, min(MAX_CHUNKS, s.shape[0] // CHUNK_ROWS))
    run = kernels().harris_chunks
    in_parts(
        lambda a, b: run(s, kd, ks, int(block_size), scale, float(k), out, a, b, n_chunks), n_chunks
    )
    return out


def drop_unkept(s: np.ndarray, labels: np.ndarray, keep: np.ndarray) -> None:
    """Set the cells of s whose label is not kept to 0, in place (s float32, C order)."""
    kernels().drop_unkept(
        s, np.ascontiguousarray(labels, dtype=np.int32), np.ascontiguousarray(keep, dtype=np.uint8)
    )
