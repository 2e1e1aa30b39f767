"""The tour of the large floor (large_floor.py): the outer ring first, then every corridor.

It starts on the in-room loop of a room off the outer corridor, drives that loop, leaves through
the door and laps the whole outer ring (about 700 m) back past that door: the first loop
closure, and after it the map spans the whole building, so a longer tour only revisits (what
memory and storage measurements on long runs need: the same map size at two lengths). Then it
drives the corridor grid, always to the nearest corridor not yet driven (breadth-first, never
back the way it came: no U-turns), and once every corridor is driven, on at random (never
straight back): revisits and loop closures of every size. On the way it detours into rooms
(door, loop inside, same door out) as the office tour does, and into every hall it passes the
door of. Every turn is 90 degrees or none.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from slam_bench.datasets.synthetic.floorplan import FloorPlan
from slam_bench.datasets.synthetic.large_floor import outer_ring
from slam_bench.datasets.synthetic.tour import (
    Tour,
    _arrive,
    _extend,
    _length,
    _maybe_visit,
    _room_loop,
)

HALL_AREA = 400.0  # m^2: a room this large is a hall, visited whenever its door is passed


def plan_large_tour(plan: FloorPlan, length: float, rng: np.random.Generator) -> Tour:
    """Waypoints for at least `length` metres (plus a margin the caller truncates)."""
    ring = outer_ring()
    if rng.random() < 0.5:
        ring = ring[::-1]
    ring_edges = {frozenset((ring[k], ring[(k + 1) % len(ring)])) for k in range(len(ring))}
    starts = [
        i
        for i, r in enumerate(plan.rooms)
        if r.visitable and r.edge in ring_edges and _area(plan, i) < HALL_AREA
    ]
    start = int(rng.choice(starts))
    room = plan.rooms[start]
    d_out, d_in = room.doors()
    pts: list[np.ndarray] = []
    flags: list[bool] = []
    loop = _room_loop(room, rng)
    _extend(pts, flags, [0.5 * (d_in + loop[3]), *loop, d_in, d_out], True, first_point=True)

    assert room.edge is not None
    k = next(
        k for k in range(len(ring)) if frozenset((ring[k], ring[(k + 1) % len(ring)])) == room.edge
    )
    walk = [ring[k], ring[(k + 1) % len(ring)]]
    _extend(pts, flags, [plan.nodes[walk[-1]]], False)
    lap = [ring[(k + 1 + j) % len(ring)] for j in range(1, len(ring) + 1)]
    neighbours = _neighbours(plan)
    driven = {frozenset(walk)}
    visited = [start]
    halls = {i for i, r in enumerate(plan.rooms) if r.visitable and _area(plan, i) >= HALL_AREA}
    total = _length(pts)
    # corners cut by the path's fillets (~0.3 m each) shorten it: 5 % more than asked
    while total < 1.05 * length + 10.0:
        nxt = lap.pop(0) if lap else _next_node(walk, neighbours, driven, rng)
        u, v = walk[-1], nxt
        walk.append(v)
        edge = frozenset((u, v))
        first_time = edge not in driven
        driven.add(edge)
        room_idx = _hall_on(plan, edge, halls) if first_time else None
        if room_idx is None:
            room_idx = _maybe_visit(plan, u, v, visited, rng)
        _arrive(plan, pts, flags, v, room_idx, visited, rng)
        total = _length(pts)
    return Tour(np.array(pts), np.array(flags[1:], dtype=bool), visited)


def _area(plan: FloorPlan, i: int) -> float:
    r = plan.rooms[i]
    return (r.x1 - r.x0) * (r.y1 - r.y0)


def _neighbours(plan: FloorPlan) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {n: [] for n in plan.nodes}
    for a, b in plan.corridor_edges:
        out[a].append(b)
        out[b].append(a)
    return out


def _next_node(
    walk: list[str],
    neighbours: dict[str, list[str]],
    driven: set[frozenset[str]],
    rng: np.random.Generator,
) -> str:
    """The first step towards the nearest corridor not driven yet (never back along the last
    one); at random once all are driven."""
    here, back = walk[-1], walk[-2]
    options = [n for n in neighbours[here] if n != back]
    fresh = [n for n in options if frozenset((here, n)) not in driven]
    if fresh:
        return fresh[int(rng.integers(len(fresh)))]
    first: dict[str, str] = {n: n for n in options}
    queue = deque(options)
    seen = {here, *options}
    while queue:
        cur = queue.popleft()
        for n in neighbours[cur]:
            if frozenset((cur, n)) not in driven:
                return first[cur]
            if n not in seen:
                seen.add(n)
                first[n] = first[cur]
                queue.append(n)
    return options[int(rng.integers(len(options)))]


def _hall_on(plan: FloorPlan, edge: frozenset[str], halls: set[int]) -> int | None:
    return next((i for i in sorted(halls) if plan.rooms[i].edge == edge), None)
