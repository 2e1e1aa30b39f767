"""label_stats gives OpenCV's component areas and edge contact exactly (the map metrics use it
in place of cv2.connectedComponentsWithStats, which costs three times as much)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from slam_bench.metrics.maps.labels import BOTTOM, LEFT, RIGHT, TOP, label_stats


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("connectivity", [4, 8])
def test_areas_and_edges_equal_opencvs_stats(seed: int, connectivity: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(1, 120, 2))
    mask = (rng.random((h, w)) < rng.uniform(0.2, 0.8)).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(
        mask, connectivity=connectivity, ltype=cv2.CV_32S
    )
    area, edges = label_stats(labels, n)
    assert area.tolist() == stats[:, cv2.CC_STAT_AREA].tolist()
    left, top = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    assert ((edges & LEFT) != 0).tolist() == (left == 0).tolist()
    assert ((edges & TOP) != 0).tolist() == (top == 0).tolist()
    assert ((edges & RIGHT) != 0).tolist() == (left + stats[:, cv2.CC_STAT_WIDTH] == w).tolist()
    assert ((edges & BOTTOM) != 0).tolist() == (top + stats[:, cv2.CC_STAT_HEIGHT] == h).tolist()
