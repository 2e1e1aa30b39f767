"""map_evolution.gif, built while the run goes: a small frame per chosen map update, kept in
memory, so the end of a run only assembles at most max_frames small images (ROS-free).

Reading the maps back at the end cost ~0.25 s of CPU per frame on a 4,900 x 3,600 map (PNG
decode, occupancy, image, resize): 150 frames took longer than the supervisor waits for the
recorder to flush on a loaded machine, and the recorder was killed before the GIF was written.
Here each chosen update is downscaled once, when it arrives (its long side to max_px), and the
chosen ones are thinned on a 2^k stride as the run grows (as results/map_budget.py thins the
files): update 0 and every update on the stride, never more than max_frames, plus the final map
at the end. The canvas is the union of what all updates know (a growing map does not jump, the
unknown margins of the grid are not drawn), unknown white, long side at most max_px.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps import map_image
from slam_bench.results.atomic import write_bytes

__all__ = ["MapEvolution", "known_extent"]

Box = tuple[float, float, float, float]


@dataclass
class _Frame:
    small: np.ndarray  # the update's image (top row = highest y), long side <= max_px
    origin_x: float
    origin_y: float
    width_m: float
    height_m: float


class MapEvolution:
    """The frames of map_evolution.gif and the extent every update knew."""

    def __init__(self, max_px: int, max_frames: int, frame_ms: int) -> None:
        self.max_px, self.max_frames, self.frame_ms = max_px, max(2, max_frames), frame_ms
        self.stride = 1
        self.frames: dict[int, _Frame] = {}
        self.box: Box | None = None  # union of the known extents of every update
        self.resolution: float | None = None  # finest of every update

    def add(self, index: int, grid: OccupancyGrid) -> None:
        """Account one map update; its frame is made only if it lies on the stride."""
        cells = _known_cells(grid)  # once: the extent and the frame both take it
        known = _extent(grid, cells)
        if known is not None:
            b = self.box
            self.box = (
                known
                if b is None
                else (
                    min(b[0], known[0]),
                    min(b[1], known[1]),
                    max(b[2], known[2]),
                    max(b[3], known[3]),
                )
            )
        self.resolution = min(self.resolution or grid.resolution, grid.resolution)
        if index % self.stride or known is None:
            return
        self.frames[index] = self._frame(grid, cells)
        while len(self.frames) > self.max_frames - 1:  # room for the final map
            self.stride *= 2
            self.frames = {i: f for i, f in self.frames.items() if i % self.stride == 0}

    def write(self, path: Path, final: OccupancyGrid, final_index: int) -> bool:
        """The GIF (False when no update knew anything: nothing to draw)."""
        if self.box is None or self.resolution is None:
            return False
        frames = dict(self.frames)
        cells = _known_cells(final)
        if _extent(final, cells) is not None:
            frames[final_index] = self._frame(final, cells)
        if not frames:
            return False
        x0, y0, x1, y1 = self.box
        res = self.resolution
        scale = min(1.0, self.max_px / max((x1 - x0) / res, (y1 - y0) / res, 1.0))
        px = res / scale  # metres per canvas pixel
        cw, ch = max(1, int(round((x1 - x0) / px))), max(1, int(round((y1 - y0) / px)))
        images = [
            Image.fromarray(self._place(frames[i], x0, y1, px, cw, ch)) for i in sorted(frames)
        ]
        durations = [self.frame_ms] * len(images)
        durations[-1] = max(self.frame_ms, 1500)  # hold the final map
        buf = io.BytesIO()
        images[0].save(
            buf,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=durations,
            loop=0,
            optimize=False,
        )
        write_bytes(path, buf.getvalue())
        return True

    def _frame(self, grid: OccupancyGrid, cells: tuple[int, int, int, int]) -> _Frame:
        """The known part of the grid (`cells`, _known_cells; the rest is white on the canvas
        anyway) as an image, its long side at most max_px: the canvas spans at least that
        part, so placing it later only ever scales it down."""
        r0, r1, c0, c1 = cells
        part = OccupancyGrid(data=grid.data[r0:r1, c0:c1], resolution=grid.resolution)
        img = map_image(part)
        rows, cols = r1 - r0, c1 - c0
        k = min(1.0, self.max_px / max(rows, cols))
        w, h = max(1, int(round(cols * k))), max(1, int(round(rows * k)))
        small = img if k == 1.0 else cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
        res = grid.resolution
        return _Frame(
            small, grid.origin_x + c0 * res, grid.origin_y + r0 * res, cols * res, rows * res
        )

    @staticmethod
    def _place(f: _Frame, x0: float, y1: float, px: float, cw: int, ch: int) -> np.ndarray:
        w, h = max(1, int(round(f.width_m / px))), max(1, int(round(f.height_m / px)))
        small = cv2.resize(f.small, (w, h), interpolation=cv2.INTER_AREA)
        left = int(round((f.origin_x - x0) / px))
        top = int(round((y1 - (f.origin_y + f.height_m)) / px))  # row 0 = max y
        canvas = np.full((ch, cw), 255, dtype=np.uint8)
        c0, r0 = max(0, left), max(0, top)
        c1, r1 = min(cw, left + w), min(ch, top + h)
        if c1 > c0 and r1 > r0:
            canvas[r0:r1, c0:c1] = small[r0 - top : r1 - top, c0 - left : c1 - left]
        return canvas


def known_extent(grid: OccupancyGrid) -> Box | None:
    """World box (x0, y0, x1, y1) of the cells that are not unknown; None if all are."""
    return _extent(grid, _known_cells(grid))


def _extent(grid: OccupancyGrid, cells: tuple[int, int, int, int]) -> Box | None:
    r0, r1, c0, c1 = cells
    if r1 == r0:
        return None
    r = grid.resolution
    return (
        grid.origin_x + c0 * r,
        grid.origin_y + r0 * r,
        grid.origin_x + c1 * r,
        grid.origin_y + r1 * r,
    )


def _known_cells(grid: OccupancyGrid) -> tuple[int, int, int, int]:
    """Rows r0:r1 and columns c0:c1 of the grid holding every known cell (all 0 if none)."""
    known = grid.data >= 0
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    if len(rows) == 0:
        return 0, 0, 0, 0
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
