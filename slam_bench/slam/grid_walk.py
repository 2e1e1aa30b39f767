"""The start of a walk through grid cells along a ray (Amanatides & Woo 1987), for every kernel
that traces rays: the log-odds mapper, tinySLAM's hole profile, vinySLAM's belief update and
gmapping's map casting. Each kernel does its own work per cell; the set-up is the same, so it is
written once here and inlined by numba into each caller (no call per ray).
"""

from __future__ import annotations

import math

from numba import njit

NO_CROSSING = 1e30  # a ray parallel to an axis never crosses that axis's cell borders


@njit(cache=True, inline="always")
def walk_start(
    x0: float, y0: float, x1: float, y1: float, dx: float, dy: float
) -> tuple[int, int, int, int, int, int, float, float, float, float, int]:
    """From (x0, y0) to (x1, y1), in cells, with direction (dx, dy) in any scale.

    Returns (ix, iy, ex, ey, step_x, step_y, t_delta_x, t_delta_y, t_max_x, t_max_y, n_steps):
    the start and end cells, the step signs, the ray parameter per cell crossed on each axis,
    the parameter of the first crossing on each axis, and the number of cell steps."""
    ix = int(math.floor(x0))
    iy = int(math.floor(y0))
    ex = int(math.floor(x1))
    ey = int(math.floor(y1))
    step_x = 1 if dx > 0 else -1
    step_y = 1 if dy > 0 else -1
    if dx != 0.0:
        t_delta_x = abs(1.0 / dx)
        t_max_x = ((ix + 1.0 - x0) if dx > 0 else (x0 - ix)) * t_delta_x
    else:
        t_delta_x = NO_CROSSING
        t_max_x = NO_CROSSING
    if dy != 0.0:
        t_delta_y = abs(1.0 / dy)
        t_max_y = ((iy + 1.0 - y0) if dy > 0 else (y0 - iy)) * t_delta_y
    else:
        t_delta_y = NO_CROSSING
        t_max_y = NO_CROSSING
    n_steps = abs(ex - ix) + abs(ey - iy)
    return ix, iy, ex, ey, step_x, step_y, t_delta_x, t_delta_y, t_max_x, t_max_y, n_steps
