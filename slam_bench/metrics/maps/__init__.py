"""The paper's map-quality metrics (docs/metrics.md §2.1-2.3) and map file I/O.

Public API: load_map, write_map, map_image, compute_map_metrics, occupied_proportion,
occupied_proportion_all_cells, count_corners, count_enclosed_areas, and the parameter
dataclasses OccupiedParams, CornerParams, EnclosedParams (defaults documented in params.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.errors import ConfigError
from slam_bench.metrics.maps.io import load_map, write_map
from slam_bench.metrics.maps.occupied import occupied_proportion, occupied_proportion_all_cells
from slam_bench.metrics.maps.params import (
    SECTIONS,
    CornerParams,
    EnclosedParams,
    OccupiedParams,
    as_dict,
    build,
)
from slam_bench.metrics.maps.render import map_image
from slam_bench.protocol import OCCUPIED_ALL_CELLS

__all__ = [
    "load_map",
    "write_map",
    "map_image",
    "compute_map_metrics",
    "occupied_proportion",
    "occupied_proportion_all_cells",
    "count_corners",
    "count_enclosed_areas",
    "OccupiedParams",
    "CornerParams",
    "EnclosedParams",
]


# Maps up to this many cells (a 7,000 x 7,000 grid) compute corners and enclosed areas at once.
PARALLEL_MAX_CELLS = 50_000_000


def compute_map_metrics(
    grid: OccupancyGrid, params: Mapping[str, Mapping[str, Any]] | None = None
) -> dict:
    """All three metrics (the occupied proportion in its two readings) with the parameters used
    and notes on degenerate maps.

    `params` has the same shape as the returned "parameters": {"occupied_proportion": {...},
    "corners": {...}, "enclosed_areas": {...}}, each section optional, each key optional.
    """
    if params is not None and not isinstance(params, Mapping):
        raise ConfigError(f"map metric parameters: expected a mapping, got {params!r}")
    for key in params or {}:
        if key not in SECTIONS:
            raise ConfigError(
                f"map metric parameters: unknown metric '{key}' (known: {', '.join(SECTIONS)})"
            )
    from slam_bench.metrics.maps.corners import count_corners
    from slam_bench.metrics.maps.enclosed import count_enclosed_areas

    params = params or {}
    occ_p = build(OccupiedParams, params.get("occupied_proportion"), "occupied_proportion")
    cor_p = build(CornerParams, params.get("corners"), "corners")
    enc_p = build(EnclosedParams, params.get("enclosed_areas"), "enclosed_areas")
    notes: list[str] = []
    corner_notes: list[str] = []
    enclosed_notes: list[str] = []
    from slam_bench.metrics.maps.summary import map_summary

    summary = map_summary(grid)  # one pass: the histogram and the boxes all three start from
    occupied = occupied_proportion(grid, occ_p, notes, histogram=summary.histogram)
    all_cells = occupied_proportion_all_cells(grid, occ_p, notes, histogram=summary.histogram)
    # Corners (OpenCV + numba) and enclosed areas (OpenCV + numba) release the GIL: on a map
    # of usual size one runs in a thread beside the other. A huge map runs them one after the
    # other, as side by side their working images (several bytes a cell each) would add up.
    # Notes keep the order of the metrics.
    if grid.data.size <= PARALLEL_MAX_CELLS:
        with ThreadPoolExecutor(max_workers=1) as pool:
            corners = pool.submit(count_corners, grid, cor_p, corner_notes, summary=summary)
            enclosed = count_enclosed_areas(grid, enc_p, enclosed_notes, summary=summary)
            n_corners = corners.result()
    else:
        n_corners = count_corners(grid, cor_p, corner_notes, summary=summary)
        enclosed = count_enclosed_areas(grid, enc_p, enclosed_notes, summary=summary)
    return {
        "occupied_proportion": occupied,
        OCCUPIED_ALL_CELLS: all_cells,
        "corners": n_corners,
        "enclosed_areas": enclosed,
        "parameters": {
            "occupied_proportion": as_dict(occ_p),
            "corners": as_dict(cor_p),
            "enclosed_areas": as_dict(enc_p),
        },
        "notes": notes + corner_notes + enclosed_notes,
    }


def __getattr__(name: str) -> Any:
    """count_corners / count_enclosed_areas load OpenCV kernels and numba on first use only:
    the recorder, which imports this package for write_map, never pays for them."""
    if name == "count_corners":
        from slam_bench.metrics.maps.corners import count_corners

        return count_corners
    if name == "count_enclosed_areas":
        from slam_bench.metrics.maps.enclosed import count_enclosed_areas

        return count_enclosed_areas
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
