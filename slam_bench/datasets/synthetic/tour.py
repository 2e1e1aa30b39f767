"""Which way the robot goes: a waypoint polyline through corridors and rooms that revisits.

The tour starts on the in-room loop of a room off the first corridor loop, drives that loop
once (passing its start again: the first revisit), leaves through the door, laps the first
corridor loop back past that door (loop closure), then alternates the outer ring and the other
loop, all in one rotational sense so no junction ever needs a U-turn. On some corridor edges
it detours into a room: door, loop inside, same door out. Every turn is 90 degrees or none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.datasets.synthetic.floorplan import FloorPlan, Room

VISIT_PROBABILITY = 0.35

_WEST = ["SW", "SC", "NC", "NW"]
_EAST = ["SC", "SE", "NE", "NC"]
_RING = ["SW", "SC", "SE", "NE", "NC", "NW"]


@dataclass
class Tour:
    points: np.ndarray  # (n, 2) waypoints
    in_room: np.ndarray  # (n - 1,) bool: segment i (points i -> i+1) is inside a room/door
    rooms_visited: list[int]  # indices into plan.rooms, in visit order (start room first)


def plan_tour(plan: FloorPlan, length: float, rng: np.random.Generator) -> Tour:
    """Waypoints for at least `length` metres (plus a margin the caller truncates)."""
    clockwise = bool(rng.random() < 0.5)
    cycles = {
        name: (seq[::-1] if clockwise else seq)
        for name, seq in (("west", _WEST), ("east", _EAST), ("ring", _RING))
    }
    first = "west" if rng.random() < 0.5 else "east"
    other = "east" if first == "west" else "west"

    candidates = [i for i, r in enumerate(plan.rooms) if r.visitable and _edge_in(r, cycles[first])]
    if not candidates:
        first, other = other, first
        candidates = [
            i for i, r in enumerate(plan.rooms) if r.visitable and _edge_in(r, cycles[first])
        ]
    if not candidates:
        raise RuntimeError("synthetic floor plan has no visitable room on a corridor loop")
    start = int(rng.choice(candidates))
    room = plan.rooms[start]
    d_out, d_in = room.doors()

    pts: list[np.ndarray] = []
    flags: list[bool] = []
    loop = _room_loop(room, rng)
    b_corner = loop[3]
    s_point = 0.5 * (d_in + b_corner)
    _extend(pts, flags, [s_point, *loop, d_in, d_out], True, first_point=True)

    cyc = cycles[first]
    a, b = _oriented_edge(room.edge, cyc)
    walk = [a, b]
    _extend(pts, flags, [plan.nodes[b]], False)
    plan_order = [first, "ring", other, "ring"]
    visited = [start]
    total = _length(pts)
    k = 0
    while total < length + 10.0:
        name = plan_order[k % len(plan_order)]
        k += 1
        for node in _lap(walk, cycles[name], cycles["ring"]):
            u, v = walk[-1], node
            if len(walk) >= 2 and walk[-2] == v:
                raise RuntimeError("synthetic tour would need a U-turn")  # design invariant
            walk.append(v)
            _arrive(plan, pts, flags, v, _maybe_visit(plan, u, v, visited, rng), visited, rng)
            total = _length(pts)
            if total >= length + 10.0:
                break
    return Tour(np.array(pts), np.array(flags[1:], dtype=bool), visited)


def _arrive(
    plan: FloorPlan,
    pts: list[np.ndarray],
    flags: list[bool],
    node: str,
    room_idx: int | None,
    visited: list[int],
    rng: np.random.Generator,
) -> None:
    """Drive on to corridor junction `node`, through room `room_idx` on the way if one is given
    (door, its in-room loop, the same door out)."""
    if room_idx is not None:
        r = plan.rooms[room_idx]
        r_out, r_in = r.doors()
        _extend(pts, flags, [r_out], False)
        _extend(pts, flags, [r_in, *_room_loop(r, rng), r_in, r_out], True)
        visited.append(room_idx)
    _extend(pts, flags, [plan.nodes[node]], False)


def _edge_in(room: Room, cycle: list[str]) -> bool:
    n = len(cycle)
    return any(room.edge == frozenset((cycle[i], cycle[(i + 1) % n])) for i in range(n))


def _oriented_edge(edge: frozenset[str] | None, cycle: list[str]) -> tuple[str, str]:
    n = len(cycle)
    for i in range(n):
        if edge == frozenset((cycle[i], cycle[(i + 1) % n])):
            return cycle[i], cycle[(i + 1) % n]
    raise RuntimeError("start room is not on the chosen loop")


def _lap(walk: list[str], cycle: list[str], ring: list[str]) -> list[str]:
    """Nodes of one full lap of `cycle` from the walk's end, reaching the cycle along the ring."""
    out: list[str] = []
    cur = walk[-1]
    while cur not in cycle:
        cur = ring[(ring.index(cur) + 1) % len(ring)]
        out.append(cur)
    i = cycle.index(cur)
    out.extend(cycle[(i + j) % len(cycle)] for j in range(1, len(cycle) + 1))
    return out


def _maybe_visit(
    plan: FloorPlan, u: str, v: str, visited: list[int], rng: np.random.Generator
) -> int | None:
    """Perhaps one room whose door lies on edge u -> v (not one of the last two visited)."""
    edge = frozenset((u, v))
    options = [
        i
        for i, r in enumerate(plan.rooms)
        if r.visitable and r.edge == edge and i not in visited[-2:]
    ]
    if not options or rng.random() >= VISIT_PROBABILITY:
        return None
    return int(rng.choice(options))


def _room_loop(room: Room, rng: np.random.Generator) -> list[np.ndarray]:
    """Corners A, X, Y, B of the in-room loop; A and B lie on the door-side edge."""
    q = room.loop_corners()
    n = room.door_normal
    # The door-side edge is the one whose midpoint lies furthest along the door normal.
    mids = [(q[j] + q[(j + 1) % 4]) / 2 for j in range(4)]
    j = int(np.argmax([m @ n for m in mids]))
    if rng.random() < 0.5:  # counter-clockwise from q[j+1]
        order = [(j + 1) % 4, (j + 2) % 4, (j + 3) % 4, j]
    else:  # clockwise from q[j]
        order = [j, (j - 1) % 4, (j - 2) % 4, (j + 1) % 4]
    return [q[i] for i in order]


def _extend(
    pts: list[np.ndarray],
    flags: list[bool],
    new: list[np.ndarray],
    in_room: bool,
    first_point: bool = False,
) -> None:
    """Append waypoints; flags[i] describes the segment that ends at pts[i]."""
    for p in new:
        p = np.asarray(p, dtype=np.float64)
        if pts and np.hypot(*(p - pts[-1])) < 1e-9:
            continue
        pts.append(p)
        flags.append(in_room)
    if first_point:
        flags[0] = in_room


def _length(pts: list[np.ndarray]) -> float:
    if len(pts) < 2:
        return 0.0
    arr = np.array(pts)
    return float(np.sum(np.hypot(*np.diff(arr, axis=0).T)))
