"""The published map: every submap drawn at its optimised pose (cartographer_ros assembles
its /map from submap slices the same way). Submaps are combined by adding their log-odds,
each warped (bilinear) into its own window of the global grid; a cell is known when any
submap observed it. Each range data is in two submaps, so the sum weighs all alike."""

from __future__ import annotations

import math

import cv2
import numpy as np

from slam_bench.core.geometry import transform_points
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.slam.cartographer.submaps import MAX_PROBABILITY, MIN_PROBABILITY, Submap


def _logodds(prob: np.ndarray, known: np.ndarray) -> np.ndarray:
    p = np.clip(prob, MIN_PROBABILITY, MAX_PROBABILITY)
    out = np.log(p / (1.0 - p)).astype(np.float32)
    out[~known] = 0.0
    return out


def assemble(submaps: list[tuple[Submap, np.ndarray]], resolution: float) -> OccupancyGrid:
    """Global grid of submaps given with the global pose G of their local frame."""
    boxes = []
    for s, g in submaps:
        h, w = s.prob.shape
        ox, oy = s.origin
        ex, ey = ox + w * s.resolution, oy + h * s.resolution
        corners = np.array([[ox, oy], [ex, oy], [ox, ey], [ex, ey]])
        world = transform_points(g, corners)
        gx, gy = world[:, 0], world[:, 1]
        boxes.append((gx.min(), gy.min(), gx.max(), gy.max()))
    if not boxes:
        return OccupancyGrid(data=np.full((1, 1), -1, dtype=np.int8), resolution=resolution)
    b = np.array(boxes)
    gox = math.floor(b[:, 0].min() / resolution) * resolution
    goy = math.floor(b[:, 1].min() / resolution) * resolution
    width = int(math.ceil((b[:, 2].max() - gox) / resolution)) + 1
    height = int(math.ceil((b[:, 3].max() - goy) / resolution)) + 1
    total = np.zeros((height, width), dtype=np.float32)
    known = np.zeros((height, width), dtype=bool)
    for (s, g), box in zip(submaps, boxes):
        c0 = max(0, int((box[0] - gox) / resolution) - 1)
        r0 = max(0, int((box[1] - goy) / resolution) - 1)
        c1 = min(width, int((box[2] - gox) / resolution) + 2)
        r1 = min(height, int((box[3] - goy) / resolution) + 2)
        # destination cell (C, R) of the window -> global point -> submap local -> source cell
        dst_to_global = np.array(
            [
                [resolution, 0.0, gox + (c0 + 0.5) * resolution],
                [0.0, resolution, goy + (r0 + 0.5) * resolution],
                [0.0, 0.0, 1.0],
            ]
        )
        c, sn = math.cos(g[2]), math.sin(g[2])
        global_to_local = np.array(
            [[c, sn, -(c * g[0] + sn * g[1])], [-sn, c, sn * g[0] - c * g[1]], [0.0, 0.0, 1.0]]
        )
        ox, oy = s.origin
        local_to_src = np.array(
            [
                [1.0 / s.resolution, 0.0, -ox / s.resolution - 0.5],
                [0.0, 1.0 / s.resolution, -oy / s.resolution - 0.5],
                [0.0, 0.0, 1.0],
            ]
        )
        m = (local_to_src @ global_to_local @ dst_to_global)[:2]
        size = (c1 - c0, r1 - r0)
        kn = s.known_mask()
        lo = cv2.warpAffine(
            _logodds(s.prob, kn),
            m,
            size,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderValue=0.0,
        )
        kw = cv2.warpAffine(
            kn.astype(np.float32),
            m,
            size,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderValue=0.0,
        )
        total[r0:r1, c0:c1] += lo
        known[r0:r1, c0:c1] |= kw > 0.5
    p = 1.0 / (1.0 + np.exp(-total))
    data = np.floor(100.0 * p + 0.5).astype(np.int8)
    data[~known] = -1
    return OccupancyGrid(data=data, resolution=resolution, origin_x=gox, origin_y=goy)
