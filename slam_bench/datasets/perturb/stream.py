"""Apply a PerturbSpec to a sequence's event stream, with one RNG per perturbation per run.

Each perturbation draws from its own generator seeded from (seed, iteration, its name), so a run
is reproducible, iterations differ, and adding one perturbation does not change another's draws.
A level-0 spec returns the very iterator it was given: no RNG, no copy, the same bytes.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np

from slam_bench.core.types import LaserScan, OdomSample, Pose2D
from slam_bench.datasets.perturb import laser, timing
from slam_bench.datasets.perturb.odometry import OdometryPerturber
from slam_bench.datasets.perturb.spec import PerturbSpec


def rng_for(seed: int, iteration: int, kind: str) -> np.random.Generator:
    """The generator of perturbation `kind` in run (seed, iteration)."""
    return np.random.default_rng(
        np.random.SeedSequence([seed, iteration, zlib.crc32(kind.encode())])
    )


def laser_pose(spec: PerturbSpec, true_pose: Pose2D) -> Pose2D:
    """The laser pose the player publishes: the told one under a mount error, else the true one."""
    p = spec.get("mount_error")
    return (
        true_pose
        if p is None
        else laser.told_laser_pose(true_pose, p["dx"], p["dy"], p["dyaw_deg"])
    )


class _Perturber:
    def __init__(self, spec: PerturbSpec, seed: int, iteration: int) -> None:
        self.spec = spec
        self.rng = {k: rng_for(seed, iteration, k) for k in spec.active}
        odo = spec.get("odometry")
        self.odom = OdometryPerturber(self.rng["odometry"], **odo) if odo is not None else None
        jit, lat = spec.get("scan_jitter"), spec.get("scan_latency")
        self.restamp = (jit or lat) is not None
        self.jitter = jit["sigma_s"] if jit else 0.0
        self.latency = lat["seconds"] if lat else 0.0

    def scan(self, s: LaserScan) -> LaserScan | None:
        a, r = self.spec.active, self.rng
        if "scan_drop" in a and timing.dropped(r["scan_drop"], a["scan_drop"]["fraction"]):
            return None
        if "fov_crop" in a:
            s = laser.fov_crop(s, a["fov_crop"]["fov_deg"])
        if "max_range" in a:
            s = laser.max_range_clip(s, a["max_range"]["range_m"])
        if "sector_dropout" in a:
            p = a["sector_dropout"]
            s = laser.sector_dropout(s, r["sector_dropout"], int(p["sectors"]), p["width_deg"])
        if "beam_dropout" in a:
            s = laser.beam_dropout(s, r["beam_dropout"], a["beam_dropout"]["fraction"])
        if "spurious_returns" in a:
            s = laser.spurious_returns(s, r["spurious_returns"], a["spurious_returns"]["fraction"])
        if "range_noise" in a:
            p = a["range_noise"]
            s = laser.range_noise(s, r["range_noise"], p["sigma"], p["relative"])
        if self.restamp:
            s = timing.restamp(s, r.get("scan_jitter"), self.jitter, self.latency)
        return s


def perturb_events(
    events: Iterable[Any], spec: PerturbSpec, seed: int, iteration: int
) -> Iterable[Any]:
    """The events to publish: `events` itself when the spec is level 0."""
    if not spec:
        return events
    return _perturbed(iter(events), _Perturber(spec, seed, iteration))


def _perturbed(events: Iterator[Any], p: _Perturber) -> Iterator[Any]:
    for ev in events:
        if isinstance(ev, LaserScan):
            out = p.scan(ev)
            if out is not None:
                yield out
        elif isinstance(ev, OdomSample) and p.odom is not None:
            yield p.odom(ev)
        else:
            yield ev
