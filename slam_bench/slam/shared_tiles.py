"""Particle maps that share unchanged tiles (copy on write), as GMapping's shared grid does.

Every particle of a Rao-Blackwellized filter carries its own map, but after resampling many
particles descend from the same parent and their maps differ only where they integrated scans
since. As in openslam_gmapping's HierarchicalArray2D (patches of 2^5 x 2^5 cells behind
reference-counted pointers), a map here is a table of tile indices into one pool of tiles
with a reference count per tile: copying a particle copies its table (a few tens of KB) and
counts one more reference on each tile; a write to a tile that is shared first gives the
writer its own copy. Untouched tiles are never copied.

Cells hold what GMapping's matcher needs of a hits-only map (its particles' maps do not
integrate free space, `generateMap false`): the mean of the hit points that fell in the cell
(x, y, world metres) and their count. Cell (col, row) = floor((world - origin) / resolution);
tile = cell >> bits, the cell within it = cell & (2^bits - 1). Table entry -1 = no tile yet
(every cell unknown, i.e. no hit).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TILE_BITS = 5  # openslam_gmapping's patchMagnitude: 32 x 32 cells per tile
FIELDS = 3  # mean x, mean y, number of hits


@njit(cache=True)
def _register_hits(
    table: np.ndarray,
    pool: np.ndarray,
    refs: np.ndarray,
    free: np.ndarray,
    n_free: np.ndarray,
    bits: int,
    inv_res: float,
    ox: float,
    oy: float,
    pts: np.ndarray,
) -> int:
    """Add world points `pts` (n, 2) as hits to the map `table`; a tile that is missing or
    shared (refs > 1) is replaced by a fresh or copied one from the free stack first. The
    caller guarantees n_free[0] >= n (one tile per point at most) and that every point lies
    inside the table. Returns the number of tiles copied or created."""
    mask = (1 << bits) - 1
    made = 0
    for k in range(pts.shape[0]):
        px = pts[k, 0]
        py = pts[k, 1]
        cx = int(math.floor((px - ox) * inv_res))
        cy = int(math.floor((py - oy) * inv_res))
        ty = cy >> bits
        tx = cx >> bits
        t = table[ty, tx]
        if t < 0 or refs[t] > 1:
            n_free[0] -= 1
            new = free[n_free[0]]
            if t < 0:
                pool[new] = 0.0
            else:
                pool[new] = pool[t]
                refs[t] -= 1
            refs[new] = 1
            table[ty, tx] = new
            t = new
            made += 1
        j = cy & mask
        i = cx & mask
        n = pool[t, j, i, 2] + 1.0
        pool[t, j, i, 0] += (px - pool[t, j, i, 0]) / n
        pool[t, j, i, 1] += (py - pool[t, j, i, 1]) / n
        pool[t, j, i, 2] = n
    return made


@njit(cache=True)
def _count_refs(tables: np.ndarray, capacity: int) -> np.ndarray:
    refs = np.zeros(capacity, dtype=np.int32)
    flat = tables.ravel()
    for k in range(flat.shape[0]):
        if flat[k] >= 0:
            refs[flat[k]] += 1
    return refs


class SharedTileMaps:
    """`n` hits-only maps over one reference-counted tile pool.

    tables: int32 (n, tiles_y, tiles_x); pool: float32 (capacity, T, T, 3); refs: int32
    (capacity,); the free stack holds the indices of unreferenced tiles."""

    def __init__(
        self,
        n: int,
        resolution: float,
        center_x: float,
        center_y: float,
        size_m: float,
        bits: int = TILE_BITS,
        capacity: int = 256,
    ) -> None:
        self.bits = int(bits)
        self.tile = 1 << self.bits
        self.resolution = float(resolution)
        self.inv_res = 1.0 / self.resolution
        tiles = max(1, int(math.ceil(size_m * self.inv_res / self.tile)))
        self.tile_m = self.tile * self.resolution
        self.origin_x = center_x - 0.5 * tiles * self.tile_m
        self.origin_y = center_y - 0.5 * tiles * self.tile_m
        self.tables = np.full((n, tiles, tiles), -1, dtype=np.int32)
        self.pool = np.zeros((capacity, self.tile, self.tile, FIELDS), dtype=np.float32)
        self.refs = np.zeros(capacity, dtype=np.int32)
        self.free = np.arange(capacity - 1, -1, -1, dtype=np.int32)
        self.n_free = np.array([capacity], dtype=np.int64)

    # --- bookkeeping ------------------------------------------------------------------------
    @property
    def capacity(self) -> int:
        return int(self.pool.shape[0])

    @property
    def tiles_in_use(self) -> int:
        return self.capacity - int(self.n_free[0])

    def tiles_of(self, m: int) -> int:
        return int(np.count_nonzero(self.tables[m] >= 0))

    def _reserve(self, k: int) -> None:
        """At least k free tiles (the pool doubles, like a vector, when short)."""
        if int(self.n_free[0]) >= k:
            return
        old = self.capacity
        new = max(2 * old, old + k - int(self.n_free[0]))
        pool = np.zeros((new, self.tile, self.tile, FIELDS), dtype=np.float32)
        pool[:old] = self.pool
        self.pool = pool
        self.refs = np.concatenate([self.refs, np.zeros(new - old, dtype=np.int32)])
        self._rebuild_free()

    def _rebuild_free(self) -> None:
        unused = np.flatnonzero(self.refs == 0).astype(np.int32)[::-1]
        self.free = np.zeros(self.capacity, dtype=np.int32)
        self.free[: len(unused)] = unused
        self.n_free = np.array([len(unused)], dtype=np.int64)

    # --- the map operations the filter uses ----------------------------------------------
    def ensure_contains(self, xy: np.ndarray, margin_m: float = 10.0) -> None:
        """Grow every table by whole tiles (cells keep their world position) so that the
        world points xy (n, 2) lie inside, with `margin_m` to spare on a grown side."""
        if len(xy) == 0:
            return
        lo = np.floor((xy.min(axis=0) - [self.origin_x, self.origin_y]) / self.tile_m)
        hi = np.floor((xy.max(axis=0) - [self.origin_x, self.origin_y]) / self.tile_m)
        _, th, tw = self.tables.shape
        extra = int(math.ceil(margin_m / self.tile_m))
        left = int(-lo[0]) + extra if lo[0] < 0 else 0
        bottom = int(-lo[1]) + extra if lo[1] < 0 else 0
        right = int(hi[0] - tw + 1) + extra if hi[0] >= tw else 0
        top = int(hi[1] - th + 1) + extra if hi[1] >= th else 0
        if left or right or bottom or top:
            self.tables = np.pad(
                self.tables, ((0, 0), (bottom, top), (left, right)), constant_values=-1
            )
            self.origin_x -= left * self.tile_m
            self.origin_y -= bottom * self.tile_m

    def add_hits(self, m: int, pts: np.ndarray) -> int:
        """Integrate world hit points (n, 2) into map m; returns the tiles it had to copy or
        create (0 when all of them were its own already)."""
        pts = np.ascontiguousarray(pts, dtype=np.float64)
        if len(pts) == 0:
            return 0
        self.ensure_contains(pts)
        self._reserve(len(pts))
        return int(
            _register_hits(
                self.tables[m],
                self.pool,
                self.refs,
                self.free,
                self.n_free,
                self.bits,
                self.inv_res,
                self.origin_x,
                self.origin_y,
                pts,
            )
        )

    def resample(self, sources: np.ndarray) -> None:
        """Map k becomes a copy of map sources[k] for every k at once (the filter's
        resampling): tables are copied, tiles only gain or lose references."""
        self.tables = np.ascontiguousarray(self.tables[np.asarray(sources, dtype=np.int64)])
        self.refs = _count_refs(self.tables, self.capacity)
        self._rebuild_free()

    def shares_tile(self, a: int, b: int, ty: int, tx: int) -> bool:
        """True when maps a and b hold the very same tile at (ty, tx) (for tests)."""
        t = self.tables[a, ty, tx]
        return bool(t >= 0 and t == self.tables[b, ty, tx])

    def tile_index_of(self, x: float, y: float) -> tuple[int, int]:
        """(ty, tx) of the tile holding world point (x, y)."""
        return (
            int(math.floor((y - self.origin_y) / self.tile_m)),
            int(math.floor((x - self.origin_x) / self.tile_m)),
        )

    def hit_count(self, m: int, x: float, y: float) -> float:
        """Hits in the cell of world point (x, y) in map m (0 where no tile)."""
        cx = int(math.floor((x - self.origin_x) * self.inv_res))
        cy = int(math.floor((y - self.origin_y) * self.inv_res))
        t = self.tables[m, cy >> self.bits, cx >> self.bits]
        if t < 0:
            return 0.0
        mask = self.tile - 1
        return float(self.pool[t, cy & mask, cx & mask, 2])

    def nbytes(self) -> int:
        """Bytes held by the live tiles and all tables."""
        per_tile = self.tile * self.tile * FIELDS * 4
        return self.tiles_in_use * per_tile + int(self.tables.nbytes)
