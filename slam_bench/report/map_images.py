"""Map images for the report: unknown drawn white as the paper does, and every map of one
sequence drawn at the same metres per pixel so sizes and drift compare at a glance."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.errors import InputError
from slam_bench.metrics.maps import map_image
from slam_bench.metrics.maps.io import load_map
from slam_bench.results.atomic import write_bytes

THUMB_MAX_PX = 260  # the largest map of a row is this many pixels on its long side
CROP_MARGIN_M = 1.0  # around the known cells: SLAM grids are preallocated far larger


@dataclass(frozen=True)
class MapInfo:
    grid: OccupancyGrid

    @property
    def extent_m(self) -> tuple[float, float]:
        return self.grid.width * self.grid.resolution, self.grid.height * self.grid.resolution


def read_map(yaml_path: Path) -> MapInfo:
    """The map behind a map_server YAML; InputError (one line) if missing or malformed."""
    return MapInfo(load_map(yaml_path))


def crop_known(grid: OccupancyGrid, margin_m: float = CROP_MARGIN_M) -> OccupancyGrid:
    """The part of the grid that holds known cells (plus a margin), origin moved to match.

    A SLAM's grid is often mostly unknown canvas; drawn whole, the map is a speck. The origin
    shift assumes origin yaw 0, which every map here has."""
    known = grid.data >= 0
    if not known.any():
        return grid
    rows = np.flatnonzero(known.any(axis=1))
    cols = np.flatnonzero(known.any(axis=0))
    m = int(math.ceil(margin_m / grid.resolution))
    r0, r1 = max(0, rows[0] - m), min(grid.height, rows[-1] + 1 + m)
    c0, c1 = max(0, cols[0] - m), min(grid.width, cols[-1] + 1 + m)
    return OccupancyGrid(
        data=np.ascontiguousarray(grid.data[r0:r1, c0:c1]),
        resolution=grid.resolution,
        origin_x=grid.origin_x + c0 * grid.resolution,
        origin_y=grid.origin_y + r0 * grid.resolution,
        origin_yaw=grid.origin_yaw,
        stamp=grid.stamp,
    )


def grid_image(grid: OccupancyGrid) -> np.ndarray:
    """uint8 grey image, top row = highest y, unknown white (the paper's rendering)."""
    return np.ascontiguousarray(map_image(grid, unknown_white=True))


def row_scale(maps: list[MapInfo], max_px: int = THUMB_MAX_PX) -> float:
    """Metres per pixel shared by a row of thumbnails: the largest map fits in max_px."""
    longest = max((max(m.extent_m) for m in maps), default=0.0)
    return longest / max_px if longest > 0 else 1.0


def scaled_image(grid: OccupancyGrid, m_per_px: float) -> np.ndarray:
    """The map at m_per_px; when shrinking, each pixel keeps its darkest cell so thin walls
    (the very thing that shows a failure) do not fade into grey."""
    img = grid_image(grid)
    factor = grid.resolution / m_per_px  # output pixels per cell
    out_w = max(1, int(round(grid.width * factor)))
    out_h = max(1, int(round(grid.height * factor)))
    if factor < 1.0:
        k = int(math.ceil(1.0 / factor))
        h, w = img.shape
        padded = np.full((int(math.ceil(h / k)) * k, int(math.ceil(w / k)) * k), 255, np.uint8)
        padded[:h, :w] = img
        img = padded.reshape(padded.shape[0] // k, k, padded.shape[1] // k, k).min(axis=(1, 3))
    return np.asarray(Image.fromarray(img).resize((out_w, out_h), Image.Resampling.NEAREST))


def save_png(img: np.ndarray, path: Path) -> tuple[int, int]:
    """Write a PNG atomically; returns (width, height)."""
    import io

    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG", optimize=True)
    write_bytes(path, buf.getvalue())
    return int(img.shape[1]), int(img.shape[0])


def try_read_map(yaml_path: Path | None) -> tuple[MapInfo | None, str | None]:
    """(map, None) or (None, why not): a broken run map is shown as such, never a crash."""
    if yaml_path is None:
        return None, "no final map"
    try:
        return read_map(yaml_path), None
    except InputError as exc:
        return None, str(exc)
    except (OSError, ValueError) as exc:  # an image the map reader could not decode
        return None, f"{yaml_path}: unreadable map ({exc})"
