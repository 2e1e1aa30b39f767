"""How much to pad a grid so given cells fit: shared by every growing grid of the cores.
Growing by whole cells keeps every existing cell at the same world position."""

from __future__ import annotations

import numpy as np


def growth_padding(
    cells: np.ndarray, shape: tuple[int, int], margin: int
) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """np.pad widths ((bottom, top), (left, right)) so that all continuous cell coordinates
    `cells` (n, 2) = (col, row) fall inside, with `margin` cells to spare on a grown side;
    None when they already fit."""
    if len(cells) == 0:
        return None
    lo = np.floor(cells.min(axis=0)).astype(np.int64)
    hi = np.floor(cells.max(axis=0)).astype(np.int64)
    h, w = shape
    if lo[0] >= 0 and lo[1] >= 0 and hi[0] < w and hi[1] < h:
        return None
    left = int(-lo[0] + margin) if lo[0] < 0 else 0
    bottom = int(-lo[1] + margin) if lo[1] < 0 else 0
    right = int(hi[0] - w + 1 + margin) if hi[0] >= w else 0
    top = int(hi[1] - h + 1 + margin) if hi[1] >= h else 0
    return (bottom, top), (left, right)
