"""Submaps: probability grids built from a fixed number of range data (Hess et al. Sec. IV).

Each submap is a grid in the local SLAM frame with hit/miss odds updates: a cell's odds are
multiplied by odds(p_hit) or odds(p_miss) at most once per insertion, clamped to [0.1, 0.9],
and an unknown cell takes p_hit or p_miss directly. In log-odds that is an addition, so the
project's LogOddsMapper (hits first, then misses, each cell once per scan) does the update.
Two submaps are active at a time (ActiveSubmaps2D): every range data goes into both; a new
submap starts when the newer one holds num_range_data, and the older is finished when it
holds 2 x num_range_data, so matching always sees a well-filled submap.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slam_bench.core.geometry import transform_points
from slam_bench.slam.mapper import LogOddsMapper

MIN_PROBABILITY = 0.1  # cartographer kMinProbability: also what unknown cells score
MAX_PROBABILITY = 0.9  # kMaxProbability


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@njit(cache=True, nogil=True)
def _refresh(
    logodds: np.ndarray, observed: np.ndarray, prob: np.ndarray, r0: int, r1: int, c0: int, c1: int
) -> None:
    for i in range(r0, r1):
        for j in range(c0, c1):
            if observed[i, j] >= 0:
                prob[i, j] = 1.0 / (1.0 + math.exp(-logodds[i, j]))
            else:
                prob[i, j] = MIN_PROBABILITY


class Submap:
    """A probability grid plus its pose: the translation of the first range data's origin
    in the local frame (cartographer's 2D submaps are not rotated).

    `prob` (float32, rows = y) is what the matchers read: the cell's probability, 0.1 where
    never observed; it is refreshed over the area each insertion touched.
    """

    def __init__(
        self, origin_xy: np.ndarray, resolution: float, hit: float, miss: float, submap_id: int
    ) -> None:
        self.id = submap_id
        self.local_pose = np.array([float(origin_xy[0]), float(origin_xy[1]), 0.0])
        self.grid = LogOddsMapper(
            resolution=resolution,
            l_occ=_logit(hit),
            l_free=_logit(miss),
            l_min=_logit(MIN_PROBABILITY),
            l_max=_logit(MAX_PROBABILITY),
            max_range=None,
            initial_size_m=20.0,
            grow_margin_m=5.0,
        )
        self.grid.origin_x += float(origin_xy[0])
        self.grid.origin_y += float(origin_xy[1])
        self.prob = np.full(self.grid.shape, MIN_PROBABILITY, dtype=np.float32)
        self.known: np.ndarray | None = None  # set once finished (the log-odds are dropped)
        self.num_range_data = 0
        self.finished = False
        self.node_ids: list[int] = []

    @property
    def resolution(self) -> float:
        return self.grid.resolution

    @property
    def origin(self) -> tuple[float, float]:
        return self.grid.origin_x, self.grid.origin_y

    def insert(self, laser_pose: np.ndarray, returns: np.ndarray, misses: np.ndarray) -> None:
        """Range data (laser frame) taken from `laser_pose` (local frame)."""
        ends = np.concatenate([returns, misses], axis=0)
        is_hit = np.concatenate(
            [np.ones(len(returns), dtype=np.bool_), np.zeros(len(misses), dtype=np.bool_)]
        )
        old_shape, old_origin = self.grid.shape, self.origin
        self.grid.integrate_points(laser_pose, ends, is_hit)
        self.num_range_data += 1
        g = self.grid
        if g.shape != old_shape:
            # grown by whole cells: move the old probabilities to their new place
            new = np.full(g.shape, MIN_PROBABILITY, dtype=np.float32)
            dc = int(round((old_origin[0] - g.origin_x) / g.resolution))
            dr = int(round((old_origin[1] - g.origin_y) / g.resolution))
            new[dr : dr + old_shape[0], dc : dc + old_shape[1]] = self.prob
            self.prob = new
        world = transform_points(laser_pose, ends)
        wx, wy = world[:, 0], world[:, 1]
        c0 = max(0, int((min(wx.min(), laser_pose[0]) - g.origin_x) / g.resolution) - 1)
        c1 = min(g.shape[1], int((max(wx.max(), laser_pose[0]) - g.origin_x) / g.resolution) + 2)
        r0 = max(0, int((min(wy.min(), laser_pose[1]) - g.origin_y) / g.resolution) - 1)
        r1 = min(g.shape[0], int((max(wy.max(), laser_pose[1]) - g.origin_y) / g.resolution) + 2)
        _refresh(g.logodds, g.observed_scan, self.prob, r0, r1, c0, c1)

    def finish(self) -> None:
        """No more insertions: keep what matching and the map need, drop the rest."""
        self.finished = True
        self.known = self.grid.observed_scan >= 0
        self.grid.observed_scan = np.zeros((1, 1), dtype=np.int32)
        self.grid.logodds = np.zeros((1, 1), dtype=np.float32)

    def known_mask(self) -> np.ndarray:
        return self.known if self.known is not None else self.grid.observed_scan >= 0


class ActiveSubmaps:
    """The two submaps being built; `matching()` is the one scans are matched against."""

    def __init__(self, num_range_data: int, resolution: float, hit: float, miss: float) -> None:
        self.num_range_data = int(num_range_data)
        self.resolution, self.hit, self.miss = float(resolution), float(hit), float(miss)
        self.submaps: list[Submap] = []
        self.next_id = 0

    def matching(self) -> Submap | None:
        return self.submaps[0] if self.submaps else None

    def insert(
        self, laser_pose: np.ndarray, returns: np.ndarray, misses: np.ndarray
    ) -> tuple[list[Submap], Submap | None, list[Submap]]:
        """Insert into both; return (the submaps inserted into, a submap finished by this
        insertion or None, submaps started by it)."""
        started: list[Submap] = []
        if not self.submaps or self.submaps[-1].num_range_data == self.num_range_data:
            started.append(self._add(laser_pose))
        inserted = list(self.submaps)
        for s in inserted:
            s.insert(laser_pose, returns, misses)
        finished = None
        if self.submaps[0].num_range_data == 2 * self.num_range_data:
            finished = self.submaps[0]
            finished.finish()  # stays the matching submap until the next one starts
        return inserted, finished, started

    def _add(self, laser_pose: np.ndarray) -> Submap:
        if len(self.submaps) >= 2:
            self.submaps.pop(0)  # finished at the previous insertion
        s = Submap(laser_pose[:2], self.resolution, self.hit, self.miss, self.next_id)
        self.next_id += 1
        self.submaps.append(s)
        return s
