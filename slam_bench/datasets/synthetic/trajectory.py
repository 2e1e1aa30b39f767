"""How the robot moves along the tour: filleted corners, a speed profile, poses at any time.

Corners become circular arcs (radius FILLET_RADIUS, smaller where segments are short) so the
heading is continuous; speed is limited by the segment (corridor cruise or room speed), by the
turn rate on arcs (v <= omega_max * r), and by acceleration, with rest at both ends. The robot
always faces along the path (a differential-drive base does).

An optional weave (a sideways sine of the path, `weave_amplitude` m every `weave_wavelength` m)
turns the robot on straight stretches too: old logs recorded at ~1 Hz by a hand-driven robot
have a median heading change of ~17 degrees between scans, which 90-degree corners alone do not
give. The weave's curvature limits the speed like an arc does (v <= omega_max * curvature^-1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.core.geometry import wrap_angle

FILLET_RADIUS = 0.75
ACCELERATION = 0.3  # m/s^2, the default of SyntheticOptions.acceleration
STEP = 0.01  # dense sampling along the path, m


@dataclass
class GroundTruthPath:
    """Dense, time-parametrised path; `poses(t)` interpolates it (t from 0 = first sample)."""

    t: np.ndarray  # (n,) seconds, increasing
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray  # unwrapped
    length: float

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def poses(self, t: np.ndarray) -> np.ndarray:
        """(m, 3) x, y, yaw at times t (clamped to the path's ends)."""
        t = np.asarray(t, dtype=np.float64)
        return np.stack(
            [
                np.interp(t, self.t, self.x),
                np.interp(t, self.t, self.y),
                wrap_angle(np.interp(t, self.t, self.heading)),
            ],
            axis=-1,
        )


def build_path(
    points: np.ndarray,
    in_room: np.ndarray,
    length: float,
    cruise: float,
    room_speed: float,
    max_turn_rate: float,
    still_time: float,
    weave_amplitude: float = 0.0,
    weave_wavelength: float = 4.0,
    acceleration: float = ACCELERATION,
) -> GroundTruthPath:
    """Smooth the waypoint polyline, weave it (if asked), cut it at `length` metres and give it
    a timing."""
    xy, heading, vlim = _fillet(points, in_room, cruise, room_speed, max_turn_rate)
    if weave_amplitude > 0.0:
        xy, heading, vlim = _weave(
            xy, heading, vlim, weave_amplitude, weave_wavelength, max_turn_rate
        )
    ds = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    n = int(np.searchsorted(s, length, side="right"))
    xy, heading, vlim, s = xy[:n], heading[:n], vlim[:n], s[:n]
    ds = np.diff(s)
    v = _speed_profile(vlim, ds, acceleration)
    dt = 2.0 * ds / (v[1:] + v[:-1])
    t = still_time + np.concatenate([[0.0], np.cumsum(dt)])
    t = np.concatenate([[0.0], t, [t[-1] + still_time]])
    xy = np.vstack([xy[:1], xy, xy[-1:]])
    heading = np.concatenate([heading[:1], heading, heading[-1:]])
    keep = np.concatenate([[True], np.diff(t) > 0])  # still_time 0: drop duplicate stamps
    return GroundTruthPath(t[keep], xy[keep, 0], xy[keep, 1], heading[keep], float(s[-1]))


def _fillet(
    points: np.ndarray, in_room: np.ndarray, cruise: float, room_speed: float, max_turn_rate: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense (xy, unwrapped heading, speed limit) along the polyline with arcs at corners."""
    p = np.asarray(points, dtype=np.float64)
    seg = np.diff(p, axis=0)
    seg_len = np.hypot(*seg.T)
    u = seg / seg_len[:, None]
    speed = np.where(in_room, room_speed, cruise)
    xs: list[np.ndarray] = [p[:1]]
    hs: list[np.ndarray] = [np.array([np.arctan2(u[0, 1], u[0, 0])])]
    vs: list[np.ndarray] = [np.array([speed[0]])]
    cursor = p[0]
    for i in range(1, len(p) - 1):
        a, b = u[i - 1], u[i]
        cross = a[0] * b[1] - a[1] * b[0]
        theta = float(np.arctan2(abs(cross), float(a @ b)))
        h_in = float(np.arctan2(a[1], a[0]))
        if theta < 1e-9:
            continue
        tan_half = np.tan(theta / 2)
        tangent = min(FILLET_RADIUS * tan_half, 0.5 * seg_len[i - 1], 0.5 * seg_len[i])
        r = tangent / tan_half
        t_in = p[i] - a * tangent
        _line(xs, hs, vs, cursor, t_in, h_in, speed[i - 1])
        sign = 1.0 if cross > 0 else -1.0
        centre = t_in + sign * r * np.array([-np.sin(h_in), np.cos(h_in)])
        n = max(1, int(np.ceil(r * theta / STEP)))
        h = h_in + sign * theta * np.arange(1, n + 1) / n
        arc = centre + sign * r * np.stack([np.sin(h), -np.cos(h)], axis=-1)
        xs.append(arc)
        hs.append(h)
        vs.append(np.full(n, min(speed[i - 1], speed[i], max_turn_rate * r)))
        cursor = p[i] + b * tangent
    last = u[-1]
    _line(xs, hs, vs, cursor, p[-1], float(np.arctan2(last[1], last[0])), speed[-1])
    return np.vstack(xs), np.unwrap(np.concatenate(hs)), np.concatenate(vs)


def _weave(
    xy: np.ndarray,
    heading: np.ndarray,
    vlim: np.ndarray,
    amplitude: float,
    wavelength: float,
    max_turn_rate: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shift each dense sample sideways by amplitude * sin(2 pi s / wavelength) (s: distance
    along the unwoven path, so the weave starts at zero offset), face along the new path and
    cap the speed where its curvature needs more than max_turn_rate."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    offset = amplitude * np.sin(2.0 * np.pi * s / wavelength)
    normal = np.stack([-np.sin(heading), np.cos(heading)], axis=-1)
    woven = xy + offset[:, None] * normal
    d = np.diff(woven, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    h = np.unwrap(np.concatenate([h[:1], h]))
    ds = np.maximum(np.hypot(*d.T), 1e-9)
    curvature = np.abs(np.diff(h)) / ds
    # a sample's limit is its worse neighbouring step's (the steps on both sides of it)
    kappa = np.concatenate(
        [curvature[:1], np.maximum(curvature[:-1], curvature[1:]), curvature[-1:]]
    )
    v = np.minimum(vlim, max_turn_rate / np.maximum(kappa, 1e-9))
    return woven, h, v


def _line(xs: list, hs: list, vs: list, a: np.ndarray, b: np.ndarray, h: float, v: float) -> None:
    d = float(np.hypot(*(b - a)))
    if d < 1e-9:
        return
    n = max(1, int(np.ceil(d / STEP)))
    f = np.arange(1, n + 1)[:, None] / n
    xs.append(a + f * (b - a))
    hs.append(np.full(n, h))
    vs.append(np.full(n, v))


def _speed_profile(
    vlim: np.ndarray, ds: np.ndarray, acceleration: float = ACCELERATION
) -> np.ndarray:
    """Fastest speeds within the limits and +-acceleration, at rest at both ends."""
    v = vlim.astype(np.float64).copy()
    v[0] = 0.0
    v[-1] = 0.0
    two_a_ds = 2.0 * acceleration * ds
    for i in range(1, len(v)):
        v[i] = min(v[i], np.sqrt(v[i - 1] ** 2 + two_a_ds[i - 1]))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + two_a_ds[i]))
    return v
