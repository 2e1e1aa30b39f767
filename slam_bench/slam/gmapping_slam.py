"""A GMapping-family Rao-Blackwellized particle filter (Grisetti, Stachniss, Burgard, "Improved
techniques for grid mapping with Rao-Blackwellized particle filters", IEEE T-RO 2007) as a
SlamCore. Defaults are openslam_gmapping's / the slam_gmapping wrapper's documented ones.

What it follows:
- N particles (`particles` 30), each a pose, a trajectory (a node tree shared between
  particles, as GMapping's TNode tree) and a hits-only map of mean hit points per 5 cm cell
  (`delta`), held in copy-on-write tiles shared between particles (slam/shared_tiles.py,
  GMapping's 32 x 32-cell patches).
- Between filter updates every particle is moved by a draw of GMapping's motion model for
  each odometry increment (srr, srt, str, stt, in openslam_gmapping's convention: the
  translation sigma grows with srr * translation + str * rotation, the heading sigma with
  stt * rotation + srt * translation; the ROS wiki's prose swaps the two mixed terms).
- A filter update runs after the robot travelled `linearUpdate` (1.0 m) or turned
  `angularUpdate` (0.5 rad) in total, or `temporalUpdate` s passed (off when < 0), and on the
  first scan. For each particle the improved proposal: GMapping's scan matcher (hill
  climbing over +-lstep / +-astep moves, halving `iterations` times, on the endpoint score
  with `sigma`, `kernelSize`) finds the mode; poses on GMapping's llsample*/lasample* grid
  around the mode are weighted by the observation likelihood (`lsigma`, no-fit beams at
  -0.5 / lsigma) times the motion model's Gaussian; the new pose is drawn from their
  Gaussian and the particle's log weight grows by log eta (paper eq. 9-12). A match whose
  score is not above `minimumScore` keeps the motion-model pose and adds its likelihood.
- Weights are normalised with GMapping's smoothing exp((l - l_max) / (ogain * N)); when
  N_eff = 1 / sum w^2 < resampleThreshold * N (0.5) the particles are resampled
  (low-variance / systematic resampling, GMapping's uniform_resampler) and their weights
  reset; resampled copies share their parent's map tiles until they write.
- The published map is GMapping's: the best particle's (highest accumulated log
  likelihood) trajectory re-cast with every update scan, free space included; cells with
  hits / visits > occ_thresh (0.25) occupied, visited cells free, the rest unknown. The
  pose published for each scan is the best particle's pose at the last update composed with
  the odometry since.
- Deterministic for a seed: every random draw comes from numpy's Generator seeded by `seed`.

Departures (each a parameter or a measured reason; the figures: docs/slam/gmapping.md):
- `lsigma` is 2 * 0.075^2 = 0.01125: slam_gmapping documents 0.075 as a standard deviation
  and it is used as one here, -d^2 / (2 lsigma_doc^2); openslam_gmapping's code divides d^2
  by 0.075 itself, which leaves the weights of particles a few cm apart nearly equal, so the
  best particle was often not the closest one. `sigma` (the matcher's score) stays the code's
  0.05: read as a standard deviation too it narrows the matcher's basin.
- The matcher's free-cell test (a fitted cell must have a free cell delta * sqrt(2) before it
  along the beam) is `free_check`, on: openslam_gmapping converts that offset to cells with
  world2map as if it were a point, so its lookup lands about half the map away, on unknown
  cells, and the test passes in practice; here it is done as described. Off is better on
  intel-raw-part (grazing beams lose their fit on the wall cells next to their end), but
  without it beams fit the far side of pillars and large motion drifts, so the test stays on.
  Score and likelihood use the same free point.
- Particles are base poses (GMapping's are laser poses); the laser pose is applied to the
  beams, which changes nothing but the frame in which motion noise is drawn.
- The proposal's motion Gaussian accumulates the per-scan noise variances of the draws since
  the last update, plus GMapping's conditioning floors (0.01 m^2, 0.001 rad^2).
- `lskip` (GMapping: matching uses every (lskip+1)-th beam) defaults to -1 = auto, beams
  about 1 deg apart (lskip 3 on the synthetic 1,040-beam laser, 0 on a 180-beam SICK, where
  slam_gmapping's default 0 was made): every beam of a dense laser costs several times the
  matching time, past the per-update budget. Registration always uses every beam.
- Without odometry (sequences that have none) every scan is a filter update with zero motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from slam_bench.core.geometry import as_array, as_pose, compose, relative, transform_points
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.errors import ConfigError
from slam_bench.slam import gmapping_kernels as gk
from slam_bench.slam.base import SlamCore
from slam_bench.slam.core_params import CoreParams, build_params, defaults_of
from slam_bench.slam.grid_growth import growth_padding
from slam_bench.slam.scan_points import beam_directions
from slam_bench.slam.shared_tiles import SharedTileMaps


class GmappingParams(CoreParams):
    """gmapping_slam's parameters, slam_gmapping's defaults (config/gmapping_slam.yaml)."""

    particles: int = 30  # slam_gmapping particles
    delta: float = 0.05  # m per cell, slam_gmapping delta
    maxRange: float = 0.0  # m; 0 = the scan's range_max - 0.01 (slam_gmapping)
    maxUrange: float = 0.0  # m; 0 = maxRange (slam_gmapping)
    sigma: float = 0.05  # m^2, the matcher's score exp(-d^2 / sigma) (slam_gmapping, as its code)
    kernelSize: int = 1  # cells searched around each end point (slam_gmapping)
    lstep: float = 0.05  # m, initial linear step of the matcher (slam_gmapping)
    astep: float = 0.05  # rad, initial angular step (slam_gmapping)
    iterations: int = 5  # step halvings of the matcher (slam_gmapping)
    lsigma: float = 0.01125  # m^2, the likelihood's -d^2 / lsigma: 2 * 0.075^2, likewise
    ogain: float = 3.0  # likelihood smoothing gain (slam_gmapping)
    # match every (lskip+1)-th beam; slam_gmapping 0; -1 = beams about 1 deg apart (ours)
    lskip: int = -1
    minimumScore: float = 0.0  # a match must score above this (slam_gmapping)
    srr: float = 0.1  # motion model (slam_gmapping)
    srt: float = 0.2
    str: float = 0.1
    stt: float = 0.2
    linearUpdate: float = 1.0  # m (slam_gmapping)
    angularUpdate: float = 0.5  # rad (slam_gmapping)
    temporalUpdate: float = -1.0  # s, < 0 = off (slam_gmapping)
    resampleThreshold: float = 0.5  # resample when N_eff < this * N (slam_gmapping)
    xmin: float = -100.0  # m, initial map extent around the first pose (slam_gmapping)
    ymin: float = -100.0
    xmax: float = 100.0
    ymax: float = 100.0
    occ_thresh: float = 0.25  # published map: occupied above this hit ratio (slam_gmapping)
    llsamplerange: float = 0.01  # m, proposal sampling (slam_gmapping)
    llsamplestep: float = 0.01
    lasamplerange: float = 0.005  # rad
    lasamplestep: float = 0.005
    # a fitted cell needs a free cell before it along the beam (the paper's matcher; in
    # effect off in openslam_gmapping, see the docstring)
    free_check: bool = True
    proposal_draw: bool = True  # draw from the proposal's Gaussian (paper); false = its mean
    max_rounds: int = 200  # guard on matcher rounds (ours; GMapping has none)
    min_range: float = 0.0  # m, beams shorter than this are ignored
    seed: int = 0


DEFAULTS: dict[str, Any] = defaults_of(GmappingParams)

# GMapping's MotionModelConditioning{Linear,Angular}Covariance
_VAR_FLOOR = np.array([0.01, 0.01, 0.001])


@dataclass(frozen=True)
class _Reading:
    """One update scan as the published map re-casts it: ray ends in the base frame and
    whether each ends in a hit (else it was cut at maxUrange and only clears)."""

    ends: np.ndarray
    is_hit: np.ndarray
    stamp: float


class GmappingSlam(SlamCore):
    """SlamCore: process(scan, odom) -> base pose in the map frame."""

    def __init__(self, params: dict[str, Any] | None = None, **kwargs: Any) -> None:
        p = build_params(GmappingParams, "gmapping_slam", params, kwargs)
        self.params = p
        self.n = p.particles
        if self.n < 1:
            raise ConfigError(f"gmapping_slam: particles must be >= 1, got {self.n}")
        self.delta = p.delta
        self.laser_pose = as_array(p.laser_pose)
        self.rng = np.random.default_rng(p.seed)
        self.maps: SharedTileMaps | None = None
        self.poses = np.zeros((self.n, 3))
        self.prev_poses = np.zeros((self.n, 3))  # at the last update
        self.log_w = np.zeros(self.n)  # since the last resampling
        self.log_w_sum = np.zeros(self.n)  # of the lineage (GMapping's weightSum)
        self.neff = float(self.n)
        self.resamples = 0
        self.updates = 0
        self.tiles_made_last = 0
        # trajectory tree: one node per particle per update, shared ancestry
        self.node_parent: list[int] = []
        self.node_pose: list[np.ndarray] = []
        self.node_reading: list[int] = []
        self.nodes = np.full(self.n, -1, dtype=np.int64)
        self.readings: list[_Reading] = []
        self.best = 0
        self.best_pose: np.ndarray | None = None
        self.odom_at_update: np.ndarray | None = None
        self.last_odom: np.ndarray | None = None
        self.last_update_t = -math.inf
        self.moved_lin = 0.0
        self.moved_ang = 0.0
        self.odo_var = np.zeros(3)
        self._map_cache: _PublishedMap | None = None

    # --- SlamCore ---------------------------------------------------------------------------
    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        odom_a = as_array(odom) if odom is not None else None
        if self.maps is None:
            self._start(scan, odom_a)
        else:
            if odom_a is not None and self.last_odom is not None:
                self._move(relative(self.last_odom, odom_a))
            due = (
                odom_a is None
                or self.moved_lin >= self.params.linearUpdate
                or self.moved_ang >= self.params.angularUpdate
                or (
                    self.params.temporalUpdate >= 0.0
                    and scan.stamp - self.last_update_t > self.params.temporalUpdate
                )
            )
            if due:
                self._update(scan, odom_a)
        if odom_a is not None:
            self.last_odom = odom_a
        assert self.best_pose is not None
        if odom_a is None or self.odom_at_update is None:
            return as_pose(self.best_pose)
        return as_pose(compose(self.best_pose, relative(self.odom_at_update, odom_a)))

    def occupancy_grid(self) -> OccupancyGrid:
        chain = self._chain(int(self.nodes[self.best])) if self.maps is not None else []
        if self._map_cache is None:
            self._map_cache = _PublishedMap(self.delta)
        return self._map_cache.build(
            chain,
            self.node_pose,
            self.node_reading,
            self.readings,
            self.laser_pose,
            self.params.occ_thresh,
        )

    # --- the filter -------------------------------------------------------------------------
    def _start(self, scan: LaserScan, odom_a: np.ndarray | None) -> None:
        p = self.params
        pose0 = odom_a.copy() if odom_a is not None else np.zeros(3)
        cx = pose0[0] + 0.5 * (p.xmin + p.xmax)
        cy = pose0[1] + 0.5 * (p.ymin + p.ymax)
        size = max(p.xmax - p.xmin, p.ymax - p.ymin)
        self.maps = SharedTileMaps(self.n, self.delta, cx, cy, size)
        self.poses[:] = pose0
        beams = self._beams(scan)
        # every particle starts from the same map: register once, share it N ways
        self.tiles_made_last = self.maps.add_hits(0, transform_points(pose0, beams.register))
        self.maps.resample(np.zeros(self.n, dtype=np.int64))
        # one throw-away match on the first scan: compiles the matcher's kernels here (the
        # node's warm-up scans move too little for a filter update), not in a later update
        self._match(0, beams, np.zeros(3), np.full(3, 1.0), np.zeros(3), False)
        self._add_nodes(beams, scan.stamp)
        self._finish_update(scan, odom_a)

    def _move(self, d: np.ndarray) -> None:
        """Every particle by one draw of the motion model for the odometry increment d
        (openslam_gmapping's drawFromMotion, per odometry reading)."""
        p = self.params
        srr, srt, s_tr, stt = p.srr, p.srt, p.str, p.stt
        ax, ay, at = abs(d[0]), abs(d[1]), abs(d[2])
        sxy = 0.3 * srr
        sig = np.array(
            [
                srr * ax + s_tr * at + sxy * ay,
                srr * ay + s_tr * at + sxy * ax,
                stt * at + srt * math.hypot(d[0], d[1]),
            ]
        )
        z = self.rng.standard_normal((self.n, 3))
        self.poses = compose(self.poses, d[None, :] + z * sig[None, :])
        self.odo_var += sig * sig
        self.moved_lin += math.hypot(d[0], d[1])
        self.moved_ang += abs(float(d[2]))

    def _update(self, scan: LaserScan, odom_a: np.ndarray | None) -> None:
        maps = self.maps
        assert maps is not None
        p = self.params
        beams = self._beams(scan)
        odo = (
            relative(self.odom_at_update, odom_a)
            if odom_a is not None and self.odom_at_update is not None
            else np.zeros(3)
        )
        var = self.odo_var + _VAR_FLOOR
        z = self.rng.standard_normal((self.n, 3))
        gains = np.zeros(self.n)
        for i in range(self.n):
            pose, gains[i] = self._match(i, beams, odo, var, z[i], p.proposal_draw)
            self.poses[i] = pose
        self.log_w += gains
        self.log_w_sum += gains
        self.resample_if_needed()
        made = 0
        for i in range(self.n):
            made += maps.add_hits(i, transform_points(self.poses[i], beams.register))
        self.tiles_made_last = made
        self._add_nodes(beams, scan.stamp)
        self._finish_update(scan, odom_a)

    def _match(
        self, i: int, beams: _Beams, odo: np.ndarray, var: np.ndarray, z: np.ndarray, draw: bool
    ) -> tuple[np.ndarray, float]:
        """The improved proposal for particle i: the matcher's mode from its current pose,
        then the Gaussian of the samples around it (a draw from it, or its mean). Returns
        the new pose and the log weight factor."""
        maps = self.maps
        assert maps is not None
        p = self.params
        table = maps.tables[i]
        grid = (
            table,
            maps.pool,
            maps.bits,
            maps.inv_res,
            maps.origin_x,
            maps.origin_y,
            beams.match_hits,
            beams.match_frees,
        )
        kernel, sigma, lsigma = p.kernelSize, p.sigma, p.lsigma
        fc = p.free_check
        pose = self.poses[i]
        x, y, th, score, _ = gk.hill_climb(
            *grid,
            float(pose[0]),
            float(pose[1]),
            float(pose[2]),
            kernel,
            sigma,
            lsigma,
            p.lstep,
            p.astep,
            p.iterations,
            p.max_rounds,
            fc,
        )
        if score <= p.minimumScore or not len(beams.match_hits):
            # a failed match keeps the motion model's pose and weighs it as it is
            lik = gk.beam_fit(
                *grid, float(pose[0]), float(pose[1]), float(pose[2]), kernel, sigma, lsigma, fc
            )[1]
            return pose.copy(), float(lik)
        mean, cov, log_eta = gk.proposal(
            *grid,
            np.array([x, y, th]),
            self.prev_poses[i],
            odo,
            var,
            kernel,
            sigma,
            lsigma,
            p.llsamplerange,
            p.llsamplestep,
            p.lasamplerange,
            p.lasamplestep,
            fc,
        )
        new = mean + (_cholesky(cov) @ z if draw else 0.0)
        new[2] = math.atan2(math.sin(new[2]), math.cos(new[2]))
        return new, float(log_eta)

    def normalized_weights(self) -> np.ndarray:
        """GMapping's normalisation: exp((l - l_max) / (ogain * N)), summing to 1."""
        gain = 1.0 / (self.params.ogain * self.n)
        w = np.exp(gain * (self.log_w - self.log_w.max()))
        return w / w.sum()

    def resample_if_needed(self) -> bool:
        """Selective resampling: only when N_eff < resampleThreshold * N. Returns whether it
        resampled."""
        w = self.normalized_weights()
        self.neff = float(1.0 / np.sum(w * w))
        if self.neff >= self.params.resampleThreshold * self.n:
            return False
        # low-variance resampling: one uniform offset, N equally spaced pointers
        pointers = (self.rng.random() + np.arange(self.n)) / self.n
        idx = np.minimum(np.searchsorted(np.cumsum(w), pointers, side="right"), self.n - 1)
        assert self.maps is not None
        self.maps.resample(idx)
        self.poses = self.poses[idx].copy()
        self.prev_poses = self.prev_poses[idx].copy()
        self.log_w_sum = self.log_w_sum[idx].copy()
        self.nodes = self.nodes[idx].copy()
        self.log_w[:] = 0.0
        self.resamples += 1
        return True

    def _add_nodes(self, beams: _Beams, stamp: float) -> None:
        self.readings.append(_Reading(beams.cast_ends, beams.cast_hit, stamp))
        rid = len(self.readings) - 1
        new = np.empty(self.n, dtype=np.int64)
        for i in range(self.n):
            self.node_parent.append(int(self.nodes[i]))
            self.node_pose.append(self.poses[i].copy())
            self.node_reading.append(rid)
            new[i] = len(self.node_pose) - 1
        self.nodes = new

    def _finish_update(self, scan: LaserScan, odom_a: np.ndarray | None) -> None:
        self.best = int(np.argmax(self.log_w_sum))
        self.best_pose = self.poses[self.best].copy()
        self.prev_poses = self.poses.copy()
        self.odom_at_update = odom_a
        self.last_update_t = scan.stamp
        self.moved_lin = self.moved_ang = 0.0
        self.odo_var = np.zeros(3)
        self.updates += 1

    def best_trajectory(self) -> tuple[np.ndarray, np.ndarray]:
        """(stamps, poses (n, 3)) of the best particle's update poses, oldest first: the
        trajectory its map was built from (after a loop closure, the corrected one)."""
        chain = self._chain(int(self.nodes[self.best]))
        stamps = np.array([self.readings[self.node_reading[k]].stamp for k in chain])
        return stamps, np.array([self.node_pose[k] for k in chain]).reshape(-1, 3)

    def _chain(self, node: int) -> list[int]:
        out = []
        while node >= 0:
            out.append(node)
            node = self.node_parent[node]
        return out[::-1]

    # --- beams --------------------------------------------------------------------------------
    def _beams(self, scan: LaserScan) -> _Beams:
        p = self.params
        max_range = p.maxRange or float(scan.range_max) - 0.01
        usable = p.maxUrange or max_range
        r = np.asarray(scan.ranges, dtype=np.float64)
        with np.errstate(invalid="ignore"):
            valid = (
                np.isfinite(r)
                & (r > 0.0)
                & (r >= scan.range_min)
                & (r >= p.min_range)
                & (r < max_range)
            )
            hit = valid & (r < usable)
        step = p.lskip + 1
        if step <= 0:  # auto: about one beam per degree, as the 180-beam lasers gmapping knew
            step = max(1, round(math.radians(1.0) / max(abs(scan.angle_increment), 1e-9)))
        sel = hit & (np.arange(len(r)) % step == step - 1)
        dirs = beam_directions(scan)
        lp = self.laser_pose

        def base(pts: np.ndarray) -> np.ndarray:
            return transform_points(lp, pts)

        free_back = self.delta * math.sqrt(2.0)
        cast = np.minimum(r[valid], usable)
        return _Beams(
            match_hits=base(dirs[sel] * r[sel, None]),
            match_frees=base(dirs[sel] * (r[sel, None] - free_back)),
            register=base(dirs[hit] * r[hit, None]),
            cast_ends=base(dirs[valid] * cast[:, None]).astype(np.float32),
            cast_hit=hit[valid].copy(),
        )


@dataclass(frozen=True)
class _Beams:
    match_hits: np.ndarray  # (n, 2) base frame, every (lskip+1)-th usable hit
    match_frees: np.ndarray  # the points delta * sqrt(2) before them
    register: np.ndarray  # every usable hit
    cast_ends: np.ndarray  # every valid beam, cut at maxUrange
    cast_hit: np.ndarray


def _cholesky(cov: np.ndarray) -> np.ndarray:
    """A factor L with L L^T = cov; cov from a few samples can be singular (all weight on
    one pose), which gives L = 0 there (the draw is the mean)."""
    w, v = np.linalg.eigh(0.5 * (cov + cov.T))
    return np.asarray(v * np.sqrt(np.clip(w, 0.0, None)))


class _PublishedMap:
    """The best particle's trajectory cast into hit / visit counts. Kept between calls:
    when the new best trajectory extends the one already cast (the usual case), only the
    new scans are cast; otherwise it is cast afresh."""

    def __init__(self, delta: float) -> None:
        self.delta = delta
        self.inv_res = 1.0 / delta
        self.chain: list[int] = []
        self.hits = np.zeros((1, 1), dtype=np.int32)
        self.visits = np.zeros((1, 1), dtype=np.int32)
        self.ox = self.oy = 0.0
        self.fresh = True

    def build(
        self,
        chain: list[int],
        poses: list[np.ndarray],
        reading_of: list[int],
        readings: list[_Reading],
        laser_pose: np.ndarray,
        occ_thresh: float,
    ) -> OccupancyGrid:
        k = len(self.chain)
        if self.fresh or chain[:k] != self.chain:
            self.hits = np.zeros((1, 1), dtype=np.int32)
            self.visits = np.zeros((1, 1), dtype=np.int32)
            self.fresh = True
            k = 0
        for node in chain[k:]:
            pose = poses[node]
            rd = readings[reading_of[node]]
            ends = transform_points(pose, rd.ends.astype(np.float64))
            sensor = compose(pose, laser_pose)
            self._ensure(np.vstack([ends, sensor[None, :2]]))
            gk.cast_counts(
                self.hits,
                self.visits,
                self.inv_res,
                self.ox,
                self.oy,
                float(sensor[0]),
                float(sensor[1]),
                ends,
                rd.is_hit,
            )
        self.chain = list(chain)
        return OccupancyGrid(
            data=gk.counts_to_percent(self.hits, self.visits, occ_thresh),
            resolution=self.delta,
            origin_x=self.ox,
            origin_y=self.oy,
        )

    def _ensure(self, xy: np.ndarray) -> None:
        if self.fresh:
            lo = xy.min(axis=0) - 5.0
            hi = xy.max(axis=0) + 5.0
            w = int(math.ceil((hi[0] - lo[0]) * self.inv_res)) + 1
            h = int(math.ceil((hi[1] - lo[1]) * self.inv_res)) + 1
            self.hits = np.zeros((h, w), dtype=np.int32)
            self.visits = np.zeros((h, w), dtype=np.int32)
            self.ox, self.oy = float(lo[0]), float(lo[1])
            self.fresh = False
            return
        cells = np.column_stack(
            [(xy[:, 0] - self.ox) * self.inv_res, (xy[:, 1] - self.oy) * self.inv_res]
        )
        pad = growth_padding(cells, self.visits.shape, int(5.0 * self.inv_res))
        if pad is None:
            return
        self.hits = np.pad(self.hits, pad)
        self.visits = np.pad(self.visits, pad)
        self.ox -= pad[1][0] * self.delta
        self.oy -= pad[0][0] * self.delta
