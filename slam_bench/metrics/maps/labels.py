"""Per-component area and border contact of a label image, in one compiled pass.

Why: cv2.connectedComponentsWithStats costs three times cv2.connectedComponents on the
benchmark maps (its bounding boxes and centroids), and the map metrics need only each
component's area and whether it touches the image's edge; this pass gives both exactly (the
same area as CC_STAT_AREA, touching an edge as left == 0, top == 0, right == w, bottom == h)."""

from __future__ import annotations

import numpy as np

from slam_bench.metrics.maps.kernels import kernels

TOP, BOTTOM, LEFT, RIGHT = 1, 2, 4, 8  # bits of the edges a component touches


def label_stats(labels: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(area int64, edges uint8: TOP | BOTTOM | LEFT | RIGHT bits) of labels 0..n-1 of an
    int32 label image (label 0, the background, included)."""
    return kernels().label_stats(np.ascontiguousarray(labels, dtype=np.int32), int(n))
