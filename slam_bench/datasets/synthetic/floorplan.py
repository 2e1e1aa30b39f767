"""A seeded office floor: outer rooms around a corridor ring, a cross corridor, inner rooms.

Layout (map frame, metres, building from (0, 0) to (width, height)):

    +-----+--------------- north strip rooms ---------------+-----+
    |     |=================== corridor ring ================|     |
    | W   ||  inner rooms (N row)  ||x||  inner rooms (N row) ||  E  |
    | rooms|  inner rooms (S row)  ||x||  inner rooms (S row) || rooms|
    |     |==================================================|     |
    +-----+--------------- south strip rooms ---------------+-----+

The cross corridor (x) splits the ring into a west and an east loop, so a tour can close loops
of two sizes. Walls are zero-thickness segments (what a laser sees); rooms tile every area
that is not corridor, so corridor walls are simply the room walls facing it. Doors are gaps.
A room is *visitable* when a robot can drive a loop inside it with room to spare; only those
get a `d_out`/`d_in` (corridor-side and room-side points on the door axis).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

LOOP_INSET = 1.1  # distance of the in-room loop from the room walls, m
NODE_GAP = 1.7  # minimum distance of a door axis from a corridor junction, m
CORNER_GAP = 2.6  # minimum distance of a visitable door centre from the room's side walls, m


@dataclass
class Room:
    x0: float
    y0: float
    x1: float
    y1: float
    door_center: np.ndarray  # (2,) centre of the door gap
    door_normal: np.ndarray  # (2,) unit vector from the room out through the door
    door_width: float
    edge: frozenset[str] | None = None  # corridor graph edge the door faces
    d_out: np.ndarray | None = None  # door axis on the corridor centreline
    d_in: np.ndarray | None = None  # door axis, LOOP_INSET inside the room

    @property
    def visitable(self) -> bool:
        return self.d_out is not None

    def doors(self) -> tuple[np.ndarray, np.ndarray]:
        """(d_out, d_in) of a visitable room (a room without a door has none to give)."""
        if self.d_out is None or self.d_in is None:
            raise ValueError("room has no door")
        return self.d_out, self.d_in

    def loop_corners(self) -> np.ndarray:
        """(4, 2) corners of the in-room loop, counter-clockwise from the lower left."""
        m = LOOP_INSET
        return np.array(
            [
                [self.x0 + m, self.y0 + m],
                [self.x1 - m, self.y0 + m],
                [self.x1 - m, self.y1 - m],
                [self.x0 + m, self.y1 - m],
            ]
        )


RING_EDGES: list[tuple[str, str]] = [
    ("SW", "SC"),
    ("SC", "SE"),
    ("SE", "NE"),
    ("NE", "NC"),
    ("NC", "NW"),
    ("NW", "SW"),
]
CORRIDOR_EDGES = RING_EDGES + [("SC", "NC")]  # plus the cross corridor


@dataclass
class FloorPlan:
    width: float
    height: float
    corridor_width: float
    walls: np.ndarray  # (k, 4) x1 y1 x2 y2
    rooms: list[Room]
    nodes: dict[str, np.ndarray]  # corridor graph junctions
    obstacles: list[np.ndarray] = field(default_factory=list)  # clutter polygons (v, 2)
    # the corridor graph's edges (clutter keeps off their centrelines) and the edges whose
    # walls carry columns; the office floor's by default, large_floor.py gives its own
    corridor_edges: list[tuple[str, str]] = field(default_factory=lambda: list(CORRIDOR_EDGES))
    pillar_edges: list[tuple[str, str]] = field(default_factory=lambda: list(RING_EDGES))

    def segments(self) -> np.ndarray:
        """Every surface a laser can hit: walls plus the edges of the clutter polygons."""
        parts = [self.walls]
        for poly in self.obstacles:
            nxt = np.roll(poly, -1, axis=0)
            parts.append(np.hstack([poly, nxt]))
        return np.ascontiguousarray(np.vstack(parts), dtype=np.float64)


_NORMALS = {"S": (0.0, -1.0), "N": (0.0, 1.0), "W": (-1.0, 0.0), "E": (1.0, 0.0)}


def build_floorplan(rng: np.random.Generator) -> FloorPlan:
    """Walls, rooms and corridor graph for one seed (clutter is added separately)."""
    W = rng.uniform(38.0, 42.0)
    H = rng.uniform(24.0, 27.0)
    cw = rng.uniform(2.0, 2.4)
    d_s, d_n = rng.uniform(4.6, 6.0, size=2)
    d_w, d_e = rng.uniform(5.0, 6.5, size=2)
    xw, xe = d_w + cw / 2, W - d_e - cw / 2
    ys, yn = d_s + cw / 2, H - d_n - cw / 2
    ix0, ix1 = d_w + cw, W - d_e - cw
    iy0, iy1 = d_s + cw, H - d_n - cw
    xc = ix0 + cw / 2 + (ix1 - ix0 - cw) * rng.uniform(0.42, 0.58)
    ym = 0.5 * (iy0 + iy1) + rng.uniform(-0.4, 0.4)
    nodes = {
        "SW": np.array([xw, ys]),
        "SC": np.array([xc, ys]),
        "SE": np.array([xe, ys]),
        "NW": np.array([xw, yn]),
        "NC": np.array([xc, yn]),
        "NE": np.array([xe, yn]),
    }

    rooms: list[Room] = []
    # Corner rooms: reached only through the neighbouring strip room (a closed office).
    for cx0, cy0, cx1, cy1, door_x in (
        (0.0, 0.0, d_w, d_s, d_w),
        (W - d_e, 0.0, W, d_s, W - d_e),
        (0.0, H - d_n, d_w, H, d_w),
        (W - d_e, H - d_n, W, H, W - d_e),
    ):
        dy = rng.uniform(cy0 + 0.8, cy1 - 0.8)
        normal = np.array([1.0, 0.0]) if door_x == cx1 else np.array([-1.0, 0.0])
        rooms.append(Room(cx0, cy0, cx1, cy1, np.array([door_x, dy]), normal, 0.9))

    def strip(
        lo: float,
        hi: float,
        fixed: tuple[float, float],
        along_x: bool,
        side: str,
        corridor: float,
        node_keys: list[str],
        target: float,
        min_w: float,
    ) -> None:
        cuts = _partition(lo, hi, target, min_w, rng)
        for a, b in zip(cuts[:-1], cuts[1:]):
            if along_x:
                room = (a, fixed[0], b, fixed[1])
            else:
                room = (fixed[0], a, fixed[1], b)
            depth = fixed[1] - fixed[0]
            rooms.append(_corridor_room(room, side, a, b, depth, corridor, node_keys, nodes, rng))

    # Outer strips (doors face the ring) and the four inner rows.
    strip(d_w, W - d_e, (0.0, d_s), True, "N", ys, ["SW", "SC", "SE"], 6.5, 5.4)
    strip(d_w, W - d_e, (H - d_n, H), True, "S", yn, ["NW", "NC", "NE"], 6.5, 5.4)
    strip(d_s, H - d_n, (0.0, d_w), False, "E", xw, ["SW", "NW"], 7.0, 5.4)
    strip(d_s, H - d_n, (W - d_e, W), False, "W", xe, ["SE", "NE"], 7.0, 5.4)
    strip(ix0, xc - cw / 2, (iy0, ym), True, "S", ys, ["SW", "SC", "SE"], 5.5, 4.5)
    strip(ix0, xc - cw / 2, (ym, iy1), True, "N", yn, ["NW", "NC", "NE"], 5.5, 4.5)
    strip(xc + cw / 2, ix1, (iy0, ym), True, "S", ys, ["SW", "SC", "SE"], 5.5, 4.5)
    strip(xc + cw / 2, ix1, (ym, iy1), True, "N", yn, ["NW", "NC", "NE"], 5.5, 4.5)

    return FloorPlan(float(W), float(H), float(cw), _walls(rooms), rooms, nodes)


def _partition(
    lo: float, hi: float, target: float, min_w: float, rng: np.random.Generator
) -> list[float]:
    """Cut [lo, hi] into rooms about `target` wide, none narrower than `min_w` (if it fits)."""
    span = hi - lo
    n = max(1, int(span / target + 0.5))
    while n > 1 and span / n < min_w:
        n -= 1
    avg = span / n
    jitter = max(0.0, min(0.2 * avg, (avg - min_w) / 2))
    inner = [lo + i * avg + rng.uniform(-jitter, jitter) for i in range(1, n)]
    return [lo, *inner, hi]


def _corridor_room(
    box: tuple[float, float, float, float],
    side: str,
    a: float,
    b: float,
    depth: float,
    corridor: float,
    node_keys: list[str],
    nodes: dict[str, np.ndarray],
    rng: np.random.Generator,
) -> Room:
    """A room whose door (on `side`) opens onto the corridor centreline at `corridor`."""
    x0, y0, x1, y1 = (float(v) for v in box)
    along_x = side in ("N", "S")
    node_pos = sorted(float(nodes[k][0 if along_x else 1]) for k in node_keys)
    width = rng.uniform(1.5, 1.8)
    normal = np.array(_NORMALS[side])
    wall = {"S": y0, "N": y1, "W": x0, "E": x1}[side]

    centre = None
    if depth >= 2 * LOOP_INSET + 1.6:
        lo, hi = a + CORNER_GAP, b - CORNER_GAP
        for _ in range(40):
            if hi <= lo:
                break
            c = rng.uniform(lo, hi)
            if all(abs(c - p) >= NODE_GAP for p in node_pos):
                centre = c
                break
    visitable = centre is not None
    if centre is None:
        centre = rng.uniform(a + width / 2 + 0.3, b - width / 2 - 0.3)
    door = np.array([centre, wall]) if along_x else np.array([wall, centre])
    room = Room(x0, y0, x1, y1, door, normal, float(width))
    if visitable:
        room.d_out = np.array([centre, corridor]) if along_x else np.array([corridor, centre])
        room.d_in = door - normal * LOOP_INSET
        k = int(np.searchsorted(node_pos, centre))
        by_pos = {float(nodes[key][0 if along_x else 1]): key for key in node_keys}
        room.edge = frozenset((by_pos[node_pos[k - 1]], by_pos[node_pos[k]]))
    return room


def _walls(rooms: list[Room]) -> np.ndarray:
    """Room outlines merged per line, with the door gaps cut out: (k, 4) segments."""
    lines: dict[tuple[str, float], list[tuple[float, float]]] = defaultdict(list)
    gaps: dict[tuple[str, float], list[tuple[float, float]]] = defaultdict(list)
    for r in rooms:
        lines[("h", round(r.y0, 6))].append((r.x0, r.x1))
        lines[("h", round(r.y1, 6))].append((r.x0, r.x1))
        lines[("v", round(r.x0, 6))].append((r.y0, r.y1))
        lines[("v", round(r.x1, 6))].append((r.y0, r.y1))
        cx, cy = r.door_center
        half = r.door_width / 2
        if r.door_normal[0] == 0.0:
            gaps[("h", round(cy, 6))].append((cx - half, cx + half))
        else:
            gaps[("v", round(cx, 6))].append((cy - half, cy + half))
    segs: list[tuple[float, float, float, float]] = []
    for key in sorted(lines):
        orient, c = key
        for lo, hi in _subtract(_union(lines[key]), _union(gaps.get(key, []))):
            if hi - lo < 1e-6:
                continue
            segs.append((lo, c, hi, c) if orient == "h" else (c, lo, c, hi))
    return np.array(segs, dtype=np.float64)


def _union(iv: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for lo, hi in sorted(iv):
        if out and lo <= out[-1][1] + 1e-9:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(a, b) for a, b in out]


Interval = tuple[float, float]


def _subtract(iv: list[Interval], cut: list[Interval]) -> list[Interval]:
    out = []
    for lo, hi in iv:
        cur = lo
        for a, b in cut:
            if b <= cur or a >= hi:
                continue
            if a > cur:
                out.append((cur, a))
            cur = max(cur, b)
        if cur < hi:
            out.append((cur, hi))
    return out
