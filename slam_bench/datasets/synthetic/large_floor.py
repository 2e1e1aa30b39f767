"""A seeded large floor (`floor: large`): a grid of corridors around blocks of offices and halls.

Layout (map frame, metres, building from (0, 0) to about (205, 155)):

    +==================================================================+
    ||[offices]||[offices]||[  hall  ]||[offices]||[offices]||[offices]||
    +==================================================================+
    ||[offices]||[  hall  ]||[offices]||[offices]||[offices]||[  hall  ]||
    +==================================================================+   (5 rows of blocks)
      ...          (6 columns of blocks)

Corridors (=, ||) run the whole width and height of the building (long corridors of 150-200 m),
so every block is ringed by corridor (30 rings) and the building's outer corridor is one ring of
about 700 m. An office block is a ring of rooms facing its four corridors around a closed core;
a hall fills its block (about 32 x 29 m, columns inside) with one door. Walls, rooms and doors
follow the office floor (floorplan.py): zero-thickness segments, doors are gaps, visitable
rooms have a door axis and an in-room loop. The grid's junction nodes are named "i,j".
"""

from __future__ import annotations

import numpy as np

from slam_bench.datasets.synthetic.floorplan import (
    FloorPlan,
    Room,
    _corridor_room,
    _partition,
    _walls,
)

COLUMNS, ROWS = 6, 5  # blocks
HALLS = 4
ROOM_TARGET, ROOM_MIN = 6.5, 5.4  # office widths along the corridor, m
HALL_COLUMN_SPACING = 7.0  # m between the columns of a hall
HALL_COLUMN_MARGIN = 6.0  # m from the hall's walls to its outer columns


def node(i: int, j: int) -> str:
    return f"{i},{j}"


def build_large_floor(rng: np.random.Generator) -> FloorPlan:
    """Walls, rooms, corridor graph and hall columns for one seed (clutter is added after)."""
    cw = rng.uniform(2.0, 2.4)
    widths = rng.uniform(31.0, 34.0, size=COLUMNS)  # 6 x 31 + 7 x 2.0 >= 200 m
    heights = rng.uniform(28.0, 31.0, size=ROWS)  # 5 x 28 + 6 x 2.0 >= 150 m
    xs = cw / 2 + np.concatenate([[0.0], np.cumsum(widths + cw)])  # corridor centrelines
    ys = cw / 2 + np.concatenate([[0.0], np.cumsum(heights + cw)])
    width, height = float(xs[-1] + cw / 2), float(ys[-1] + cw / 2)
    nodes = {
        node(i, j): np.array([xs[i], ys[j]]) for i in range(COLUMNS + 1) for j in range(ROWS + 1)
    }
    halls = {int(k) for k in rng.choice(COLUMNS * ROWS, size=HALLS, replace=False)}

    rooms: list[Room] = []
    columns: list[np.ndarray] = []
    for bi in range(COLUMNS):
        for bj in range(ROWS):
            box = (xs[bi] + cw / 2, ys[bj] + cw / 2, xs[bi + 1] - cw / 2, ys[bj + 1] - cw / 2)
            if bi * ROWS + bj in halls:
                hall = _corridor_room(
                    box,
                    "S",
                    box[0],
                    box[2],
                    box[3] - box[1],
                    float(ys[bj]),
                    [node(bi, bj), node(bi + 1, bj)],
                    nodes,
                    rng,
                )
                rooms.append(hall)
                columns += _hall_columns(box)
            else:
                rooms += _office_block(box, bi, bj, xs, ys, nodes, rng)

    outline = np.array(
        [
            [0.0, 0.0, width, 0.0],
            [width, 0.0, width, height],
            [width, height, 0.0, height],
            [0.0, height, 0.0, 0.0],
        ]
    )
    edges = [(node(i, j), node(i + 1, j)) for j in range(ROWS + 1) for i in range(COLUMNS)]
    edges += [(node(i, j), node(i, j + 1)) for i in range(COLUMNS + 1) for j in range(ROWS)]
    return FloorPlan(
        width,
        height,
        float(cw),
        np.vstack([_walls(rooms), outline]),
        rooms,
        nodes,
        obstacles=columns,
        corridor_edges=edges,
        pillar_edges=edges,
    )


def outer_ring() -> list[str]:
    """The building's outer corridor, counter-clockwise from the south-west corner."""
    south = [node(i, 0) for i in range(COLUMNS)]
    east = [node(COLUMNS, j) for j in range(ROWS)]
    north = [node(i, ROWS) for i in range(COLUMNS, 0, -1)]
    west = [node(0, j) for j in range(ROWS, 0, -1)]
    return south + east + north + west


def _office_block(
    box: tuple[float, float, float, float],
    bi: int,
    bj: int,
    xs: np.ndarray,
    ys: np.ndarray,
    nodes: dict[str, np.ndarray],
    rng: np.random.Generator,
) -> list[Room]:
    """Rooms along the block's four sides, doors onto the corridor beside them."""
    x0, y0, x1, y1 = box
    d_s, d_n, d_w, d_e = rng.uniform(5.0, 6.5, size=4)
    out: list[Room] = []

    def strip(
        lo: float,
        hi: float,
        fixed: tuple[float, float],
        along_x: bool,
        side: str,
        corridor: float,
        keys: list[str],
    ) -> None:
        cuts = _partition(lo, hi, ROOM_TARGET, ROOM_MIN, rng)
        for a, b in zip(cuts[:-1], cuts[1:]):
            room = (a, fixed[0], b, fixed[1]) if along_x else (fixed[0], a, fixed[1], b)
            out.append(
                _corridor_room(room, side, a, b, fixed[1] - fixed[0], corridor, keys, nodes, rng)
            )

    strip(x0, x1, (y0, y0 + d_s), True, "S", float(ys[bj]), [node(bi, bj), node(bi + 1, bj)])
    strip(
        x0,
        x1,
        (y1 - d_n, y1),
        True,
        "N",
        float(ys[bj + 1]),
        [node(bi, bj + 1), node(bi + 1, bj + 1)],
    )
    strip(
        y0 + d_s,
        y1 - d_n,
        (x0, x0 + d_w),
        False,
        "W",
        float(xs[bi]),
        [node(bi, bj), node(bi, bj + 1)],
    )
    strip(
        y0 + d_s,
        y1 - d_n,
        (x1 - d_e, x1),
        False,
        "E",
        float(xs[bi + 1]),
        [node(bi + 1, bj), node(bi + 1, bj + 1)],
    )
    return out


def _hall_columns(box: tuple[float, float, float, float]) -> list[np.ndarray]:
    """Square columns (0.5 m) on a regular grid inside the hall, clear of its in-room loop."""
    x0, y0, x1, y1 = box
    cols: list[np.ndarray] = []
    m, step, s = HALL_COLUMN_MARGIN, HALL_COLUMN_SPACING, 0.25
    for cx in np.arange(x0 + m, x1 - m + 1e-9, step):
        for cy in np.arange(y0 + m, y1 - m + 1e-9, step):
            cols.append(
                np.array([[cx - s, cy - s], [cx + s, cy - s], [cx + s, cy + s], [cx - s, cy + s]])
            )
    return cols
