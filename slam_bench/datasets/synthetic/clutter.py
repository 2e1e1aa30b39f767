"""Boxes, pillars, tables and shelves in the rooms, placed where no tour can ever drive.

Clutter must not depend on the tour length (the floor plan of seed N is one plan), so it keeps
clear of every path the tour *could* take: all corridor centrelines and the door axis and
in-room loop of every visitable room. Keeping 1 m from those polylines leaves > 0.6 m to the
filleted path actually driven (a fillet cuts a corner by at most 0.31 m).
"""

from __future__ import annotations

import numpy as np

from slam_bench.datasets.synthetic.floorplan import FloorPlan, Room

RESERVED_CLEARANCE = 0.9
PILLAR_CLEARANCE = 0.65  # columns along corridor walls: cw/2 - 0.3 >= 0.7 from the centreline
DOOR_CLEARANCE = 0.5
WALL_GAP = 0.05


def add_clutter(plan: FloorPlan, rng: np.random.Generator) -> None:
    """Fill `plan.obstacles`: 1-4 convex polygons per room, and columns along the corridors."""
    reserved_all = _reserved_points(plan)
    doors = [(r.door_center, r.door_width) for r in plan.rooms]
    door_pts = np.array([c for c, _ in doors])
    door_half = np.array([w / 2 for _, w in doors])
    placed = _Placed()
    # a door can only refuse clutter within door_half + DOOR_CLEARANCE of it
    door_reach = float(door_half.max(initial=0.0)) + DOOR_CLEARANCE + 0.1
    # sorted by x, so a room's points are found by bisection (their order does not matter:
    # they are only ever tested for the nearest)
    by_x = reserved_all[np.argsort(reserved_all[:, 0], kind="stable")]
    for room in plan.rooms:
        m = RESERVED_CLEARANCE
        span = by_x[
            np.searchsorted(by_x[:, 0], room.x0 - m, side="right") : np.searchsorted(
                by_x[:, 0], room.x1 + m, side="left"
            )
        ]
        reserved = span[(span[:, 1] > room.y0 - m) & (span[:, 1] < room.y1 + m)]
        box = np.array([room.x0, room.y0]), np.array([room.x1, room.y1])
        doors_near = _in_box(door_pts, box[0] - door_reach, box[1] + door_reach)
        for _ in range(int(rng.integers(1, 5))):
            for _attempt in range(30):
                poly = _candidate(room, rng)
                if _fits(poly, room, reserved, door_pts[doors_near], door_half[doors_near], placed):
                    centre = poly.mean(axis=0)
                    placed.add(centre, float(np.max(np.hypot(*(poly - centre).T))))
                    plan.obstacles.append(poly)
                    break
    _corridor_pillars(plan, reserved_all, doors, rng)


def _corridor_pillars(
    plan: FloorPlan,
    reserved: np.ndarray,
    doors: list[tuple[np.ndarray, float]],
    rng: np.random.Generator,
) -> None:
    """Columns standing against the ring corridor walls every 5-8 m (Stata has many).

    Each candidate is tested against the reserved points near it only (a box PILLAR_CLEARANCE
    wider than the column, out of those near its corridor): the same answer as testing all of
    them, fast on a large floor."""
    door_pts = np.array([c for c, _ in doors])
    door_half = np.array([w / 2 for _, w in doors])
    half = plan.corridor_width / 2
    reach = half + 0.3 + PILLAR_CLEARANCE + 0.5  # a column is at most 0.3 m deep
    for a, b in plan.pillar_edges:
        p, q = plan.nodes[a], plan.nodes[b]
        along = reserved[_in_box(reserved, np.minimum(p, q) - reach, np.maximum(p, q) + reach)]
        length = float(np.hypot(*(q - p)))
        d = (q - p) / length
        n = np.array([-d[1], d[0]])
        for side in (1.0, -1.0):
            s = rng.uniform(2.0, 5.0)
            while s < length - 2.0:
                width, depth = rng.uniform(0.4, 0.6), rng.uniform(0.2, 0.3)
                wall = p + d * s + side * n * half
                poly = np.array(
                    [
                        wall - d * width / 2,
                        wall + d * width / 2,
                        wall + d * width / 2 - side * n * depth,
                        wall - d * width / 2 - side * n * depth,
                    ]
                )
                lo, hi = poly.min(axis=0) - PILLAR_CLEARANCE, poly.max(axis=0) + PILLAR_CLEARANCE
                near = along[_in_box(along, lo, hi)]
                if not np.any(_distance(poly, door_pts) < door_half + DOOR_CLEARANCE) and (
                    len(near) == 0 or _distance(poly, near).min() >= PILLAR_CLEARANCE
                ):
                    plan.obstacles.append(poly)
                s += rng.uniform(5.0, 8.0)


def _in_box(pts: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Mask of the points inside the axis-aligned box [lo, hi]."""
    return np.all((pts >= lo) & (pts <= hi), axis=1)


def _candidate(room: Room, rng: np.random.Generator) -> np.ndarray:
    kind = rng.choice(["box", "pillar", "table", "shelf"], p=[0.4, 0.15, 0.25, 0.2])
    x0, y0, x1, y1 = room.x0 + WALL_GAP, room.y0 + WALL_GAP, room.x1 - WALL_GAP, room.y1 - WALL_GAP
    if kind == "shelf":
        length, depth = rng.uniform(1.0, 2.5), 0.4
        side = int(rng.integers(0, 4))
        if side in (0, 1):  # along the bottom / top wall
            x = rng.uniform(x0, max(x0, x1 - length))
            y = y0 if side == 0 else y1 - depth
            return _rect(x, y, length, depth)
        y = rng.uniform(y0, max(y0, y1 - length))
        x = x0 if side == 2 else x1 - depth
        return _rect(x, y, depth, length)
    if kind == "table":
        w, h = rng.uniform(1.2, 1.8), rng.uniform(0.7, 0.9)
        if rng.random() < 0.5:
            w, h = h, w
        return _rect(rng.uniform(x0, x1 - w), rng.uniform(y0, y1 - h), w, h)
    if kind == "pillar":
        s = rng.uniform(0.4, 0.6)
        return _rect(rng.uniform(x0, x1 - s), rng.uniform(y0, y1 - s), s, s)
    w, h = rng.uniform(0.4, 1.0), rng.uniform(0.4, 1.0)
    c = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
    a = rng.uniform(0.0, np.pi / 2)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
    return c + local @ rot.T


def _rect(x: float, y: float, w: float, h: float) -> np.ndarray:
    return np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]], dtype=np.float64)


class _Placed:
    """Centres and bounding radii of the clutter placed so far, as arrays (one vectorised
    test per candidate: the large floor places ~1,000 and tests ~25,000 candidates)."""

    def __init__(self) -> None:
        self.centres = np.empty((0, 2))
        self.radii = np.empty(0)

    def add(self, centre: np.ndarray, radius: float) -> None:
        self.centres = np.vstack([self.centres, centre[None, :]])
        self.radii = np.append(self.radii, radius)

    def clear_of(self, centre: np.ndarray, radius: float) -> bool:
        gaps = np.hypot(centre[0] - self.centres[:, 0], centre[1] - self.centres[:, 1])
        return bool(np.all(gaps > radius + self.radii + 0.3))


def _fits(
    poly: np.ndarray,
    room: Room,
    reserved: np.ndarray,
    door_pts: np.ndarray,
    door_half: np.ndarray,
    placed: _Placed,
) -> bool:
    if (
        poly[:, 0].min() < room.x0 + WALL_GAP - 1e-9
        or poly[:, 0].max() > room.x1 - WALL_GAP + 1e-9
        or poly[:, 1].min() < room.y0 + WALL_GAP - 1e-9
        or poly[:, 1].max() > room.y1 - WALL_GAP + 1e-9
    ):
        return False
    centre = poly.mean(axis=0)
    radius = float(np.max(np.hypot(*(poly - centre).T)))
    if not placed.clear_of(centre, radius):
        return False
    if np.any(_distance(poly, door_pts) < door_half + DOOR_CLEARANCE):
        return False
    # only the reserved points near the polygon can be too near it (exact, and fast in halls)
    near = reserved[
        _in_box(
            reserved, poly.min(axis=0) - RESERVED_CLEARANCE, poly.max(axis=0) + RESERVED_CLEARANCE
        )
    ]
    return not (len(near) and _distance(poly, near).min() < RESERVED_CLEARANCE)


def _distance(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance of each point to the polygon's boundary."""
    a = poly[None, :, :]
    b = np.roll(poly, -1, axis=0)[None, :, :]
    p = pts[:, None, :]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.sum(ab * ab, axis=2), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.min(np.hypot(*(p - closest).transpose(2, 0, 1)), axis=1)


def _reserved_points(plan: FloorPlan, step: float = 0.05) -> np.ndarray:
    polylines = [np.array([plan.nodes[a], plan.nodes[b]]) for a, b in plan.corridor_edges]
    for room in plan.rooms:
        if room.visitable:
            corners = room.loop_corners()
            polylines.append(np.vstack(room.doors()))
            polylines.append(np.vstack([corners, corners[:1]]))
    pts = []
    for line in polylines:
        for p, q in zip(line[:-1], line[1:]):
            n = max(2, int(np.ceil(np.hypot(*(q - p)) / step)) + 1)
            pts.append(p + np.linspace(0.0, 1.0, n)[:, None] * (q - p))
    return np.vstack(pts)
