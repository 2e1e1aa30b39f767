"""Scan beams as points: the one place the range convention of core/types.py is applied
for the SLAM cores, so every core treats no-return and invalid beams the same way."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.core.types import LaserScan


@dataclass(frozen=True)
class Beams:
    """Beams of one scan in the laser frame.

    hits: (n, 2) end points of valid returns, in metres.
    no_return_dirs: (m, 2) unit directions of beams with no return (inf or >= range_max);
    beams that are NaN or shorter than range_min are errors and appear in neither.
    """

    hits: np.ndarray
    hit_ranges: np.ndarray
    no_return_dirs: np.ndarray

    def rays(self, max_range: float | None) -> Rays:
        """The rays a mapper integrates: one per hit, plus one per no-return beam capped at
        `max_range` (clearing, marking nothing occupied); None = no-return beams clear nothing."""
        if max_range is None or not len(self.no_return_dirs):
            return Rays(self.hits, self.hit_ranges, np.ones(len(self.hits), dtype=np.bool_))
        m = len(self.no_return_dirs)
        return Rays(
            np.concatenate([self.hits, self.no_return_dirs * max_range], axis=0),
            np.concatenate([self.hit_ranges, np.full(m, float(max_range))]),
            np.concatenate([np.ones(len(self.hits), dtype=np.bool_), np.zeros(m, dtype=np.bool_)]),
        )


@dataclass(frozen=True)
class Rays:
    """Ray ends in the laser frame (n, 2), their lengths, and True where a ray ends in a hit."""

    ends: np.ndarray
    lengths: np.ndarray
    is_hit: np.ndarray


def beam_directions(scan: LaserScan) -> np.ndarray:
    """(n, 2) unit direction of every beam in the laser frame, in scan order: for a core with
    range rules of its own (gmapping's maxRange / maxUrange) that still wants the beams'
    geometry from here."""
    a = scan.angles().astype(np.float64)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def split_beams(scan: LaserScan, min_range: float = 0.0, max_range: float | None = None) -> Beams:
    """Valid returns within [max(range_min, min_range), min(range_max, max_range)) as hits;
    no-return beams as directions. A valid return beyond `max_range` counts as no return
    (the core clears up to its cap but does not trust the far hit)."""
    r = np.asarray(scan.ranges, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(r) & (r >= scan.range_min) & (r < scan.range_max) & (r > 0.0)
        no_return = (np.isposinf(r)) | (np.isfinite(r) & (r >= scan.range_max))
        if max_range is not None:
            far = valid & (r >= max_range)
            valid &= ~far
            no_return |= far
        valid &= r >= min_range
    dirs_all = beam_directions(scan)
    c, s = dirs_all[:, 0], dirs_all[:, 1]
    hits = np.stack([r[valid] * c[valid], r[valid] * s[valid]], axis=1)
    dirs = np.stack([c[no_return], s[no_return]], axis=1)
    return Beams(hits=hits, hit_ranges=r[valid], no_return_dirs=dirs)
