"""Per-component area and border contact of a label image, in one numba pass.

Why: cv2.connectedComponentsWithStats costs three times cv2.connectedComponents on the
benchmark maps (its bounding boxes and centroids), and the map metrics need only each
component's area and whether it touches the image's edge; this pass gives both exactly (the
same area as CC_STAT_AREA, touching an edge as left == 0, top == 0, right == w, bottom == h)."""
from __future__ import annotations

import numpy as np
from numba import njit

TOP, BOTTOM, LEFT, RIGHT = 1, 2, 4, 8  # bits of the edges a component touches


@njit(cache=True, nogil=True)
def _stats(labels: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    h, w = labels.shape
    area = np.zeros(n, dtype=np.int64)
    edges = np.zeros(n, dtype=np.uint8)
    for y in range(h):  # counted by runs: labels come in long runs of one component
        row = labels[y]
        run_label = row[0] if w > 0 else 0
        run = 0
        for x in range(w):
            v = row[x]
            if v == run_label:
                run += 1
            else:
                area[run_label] += run
                run_label = v
                run = 1
        if w > 0:
            area[run_label] += run
    if h > 0 and w > 0:
        for x in range(w):
            edges[labels[0, x]] |= TOP
            edges[labels[h - 1, x]] |= BOTTOM
        for y in range(h):
            edges[labels[y, 0]] |= LEFT
            edges[labels[y, w - 1]] |= RIGHT
    return area, edges


def label_stats(labels: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(area int64, edges uint8: TOP | BOTTOM | LEFT | RIGHT bits) of labels 0..n-1 of an
    int32 label image (label 0, the background, included)."""
    return _stats(np.ascontiguousarray(labels, dtype=np.int32), int(n))
