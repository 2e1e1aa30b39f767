"""The ground-truth floor plan as a map_server map: trinary PGM + YAML.

Occupied 0 (walls, and clutter filled solid: the laser cannot see inside it, but it is not
free), free 254 inside the building, unknown 205 outside. Top image row = highest y. Written
by hand (P5, fixed YAML text) so identical plans give identical bytes.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from slam_bench.datasets.synthetic.floorplan import FloorPlan

RESOLUTION = 0.05
MARGIN = 1.0
OCCUPIED, FREE, UNKNOWN = 0, 254, 205
_SHIFT = 4  # OpenCV sub-pixel bits


def render(
    plan: FloorPlan, resolution: float = RESOLUTION
) -> tuple[np.ndarray, tuple[float, float]]:
    """(uint8 image, (origin_x, origin_y)); origin = world pose of the lower-left corner."""
    ox, oy = -MARGIN, -MARGIN
    cols = int(math.ceil((plan.width + 2 * MARGIN) / resolution))
    rows = int(math.ceil((plan.height + 2 * MARGIN) / resolution))
    img = np.full((rows, cols), UNKNOWN, dtype=np.uint8)

    def px(xy: np.ndarray) -> np.ndarray:
        """World (x, y) -> OpenCV fixed-point (u, v); pixel centres at integer u, v."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        u = (xy[:, 0] - ox) / resolution - 0.5
        v = rows - 0.5 - (xy[:, 1] - oy) / resolution
        return np.round(np.stack([u, v], axis=-1) * (1 << _SHIFT)).astype(np.int32)

    building = np.array([[0, 0], [plan.width, 0], [plan.width, plan.height], [0, plan.height]])
    cv2.fillPoly(img, [px(building)], FREE, lineType=cv2.LINE_8, shift=_SHIFT)
    for x1, y1, x2, y2 in plan.walls:
        a, b = px(np.array([[x1, y1], [x2, y2]]))
        cv2.line(
            img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), OCCUPIED, 1, cv2.LINE_8, _SHIFT
        )
    for poly in plan.obstacles:
        cv2.fillPoly(img, [px(poly)], OCCUPIED, lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.polylines(img, [px(poly)], True, OCCUPIED, 1, cv2.LINE_8, _SHIFT)
    return img, (ox, oy)


def pgm_bytes(img: np.ndarray) -> bytes:
    rows, cols = img.shape
    header = f"P5\n{cols} {rows}\n255\n".encode("ascii")
    return header + np.ascontiguousarray(img, np.uint8).tobytes()


def yaml_text(image_name: str, origin: tuple[float, float], resolution: float = RESOLUTION) -> str:
    return (
        f"image: {image_name}\n"
        "mode: trinary\n"
        f"resolution: {resolution:g}\n"
        f"origin: [{origin[0]:.6f}, {origin[1]:.6f}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
    )
