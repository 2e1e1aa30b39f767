"""gmapping_slam's core on scans simulated from known maps: loop closing with the default
particle count, selective resampling by N_eff, copy-on-write map tiles, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from loop_world import odometry, simulate, tour
from room_scans import simulate as room_scan

from slam_bench.core.types import Pose2D
from slam_bench.errors import ConfigError
from slam_bench.slam.gmapping_slam import DEFAULTS, GmappingSlam
from slam_bench.slam.shared_tiles import SharedTileMaps


def _run_loop(core: GmappingSlam) -> tuple[list[Pose2D], np.ndarray, list[Pose2D]]:
    truth = tour()
    odom = odometry(truth)
    est = [core.process(simulate(p, stamp=0.1 * k), o) for k, (p, o) in enumerate(zip(truth, odom))]
    return est, truth, odom


@pytest.fixture(scope="module")
def loop_run():
    core = GmappingSlam(seed=0)
    est, truth, odom = _run_loop(core)
    return core, est, truth, odom


def test_closes_a_loop_that_odometry_gets_wrong(loop_run) -> None:
    core, est, truth, odom = loop_run
    assert core.n == DEFAULTS["particles"] == 30
    end = truth[-1]
    odom_err = math.hypot(odom[-1].x - end[0], odom[-1].y - end[1])
    assert odom_err > 0.5, odom_err
    slam_err = math.hypot(est[-1].x - end[0], est[-1].y - end[1])
    assert slam_err < 0.1, (slam_err, odom_err)
    # and all along the loop, not only at its end
    errs = [math.hypot(e.x - t[0], e.y - t[1]) for e, t in zip(est, truth)]
    assert max(errs) < 0.2, max(errs)


def test_large_motion_between_scans_beats_odometry_threefold() -> None:
    """Every 10th scan of the tour only (1 m or 1 rad between scans, as ~1 Hz logs):
    the error stays at most a third of the odometry's (RMS over the scans)."""
    truth = tour()
    odom = odometry(truth)
    idx = np.arange(0, len(truth), 10)
    core = GmappingSlam(seed=1)
    est = [core.process(simulate(truth[i], stamp=float(i)), odom[i]) for i in idx]
    slam = np.sqrt(
        np.mean([(e.x - truth[i][0]) ** 2 + (e.y - truth[i][1]) ** 2 for e, i in zip(est, idx)])
    )
    dead = np.sqrt(
        np.mean([(odom[i].x - truth[i][0]) ** 2 + (odom[i].y - truth[i][1]) ** 2 for i in idx])
    )
    assert core.updates >= 0.9 * len(idx)  # nearly every scan moved enough for an update
    assert slam < dead / 3, (slam, dead)


def test_updates_only_after_linear_or_angular_motion(loop_run) -> None:
    core, _, truth, _ = loop_run
    path = float(np.sum(np.hypot(*np.diff(truth[:, :2], axis=0).T)))
    turned = float(np.sum(np.abs(np.diff(np.unwrap(truth[:, 2])))))
    # about one update per linearUpdate metre or angularUpdate radian, far fewer than scans
    assert core.updates < len(truth) / 4
    assert core.updates <= path / 1.0 * 1.04 + turned / 0.5 * 1.03 + 2


def test_published_map_has_the_corridor(loop_run) -> None:
    core = loop_run[0]
    grid = core.occupancy_grid()

    def at(x: float, y: float) -> int:
        return int(
            grid.data[
                int((y - grid.origin_y) / grid.resolution),
                int((x - grid.origin_x) / grid.resolution),
            ]
        )

    assert at(0.0, -5.0) == 0  # corridor: free
    assert at(0.0, -6.01) == 100  # outer wall
    assert at(0.0, 0.0) == -1  # inside the block: never seen


def test_resampling_follows_neff() -> None:
    core = GmappingSlam(seed=3, particles=10)
    core.process(room_scan((0.0, 0.0, 0.0)), Pose2D(0.0, 0.0, 0.0))
    n = core.n
    gain = core.params.ogain * n  # GMapping's smoothing of the log weights
    # equal weights: N_eff = N, no resampling
    core.log_w[:] = 0.0
    assert not core.resample_if_needed()
    assert core.neff == pytest.approx(n)
    # log weights that give N_eff just above the threshold (0.5 N): still none
    core.log_w[:] = 0.0
    core.log_w[: n // 2 + 1] = 50.0 * gain
    assert not core.resample_if_needed()
    assert core.neff >= 0.5 * n and core.resamples == 0
    # one particle far ahead: N_eff ~ 1 < 0.5 N, resampled onto it, weights reset
    core.log_w[:] = 0.0
    core.log_w[7] = 50.0 * gain
    core.poses[7] = [1.0, 2.0, 0.3]
    assert core.resample_if_needed()
    assert core.neff == pytest.approx(1.0, abs=1e-6)
    assert core.resamples == 1
    assert np.allclose(core.poses, [1.0, 2.0, 0.3])
    assert np.all(core.log_w == 0.0)


def test_a_particle_copy_does_not_copy_untouched_tiles() -> None:
    maps = SharedTileMaps(3, 0.05, 0.0, 0.0, 40.0)
    a, b = np.array([[1.0, 1.0]]), np.array([[-9.0, 7.0]])  # two points in different tiles
    assert maps.add_hits(0, np.vstack([a, b])) == 2
    ta, tb = maps.tile_index_of(*a[0]), maps.tile_index_of(*b[0])
    maps.resample(np.array([0, 0, 0]))  # three copies of map 0
    assert maps.tiles_in_use == 2  # nothing was copied
    assert maps.shares_tile(0, 1, *ta) and maps.shares_tile(0, 2, *tb)
    # map 1 writes in tile a: it gets its own copy of a, b stays shared
    assert maps.add_hits(1, a) == 1
    assert not maps.shares_tile(0, 1, *ta)
    assert maps.shares_tile(0, 1, *tb) and maps.shares_tile(1, 2, *tb)
    assert maps.tiles_in_use == 3
    assert maps.hit_count(1, *a[0]) == 2 and maps.hit_count(0, *a[0]) == 1
    # the copy carried the old content; a second write to its own tile copies nothing
    assert maps.add_hits(1, a) == 0 and maps.hit_count(1, *a[0]) == 3
    # resampled away: map 0's lineage dropped, unreferenced tiles return to the pool
    maps.resample(np.array([1, 1, 1]))
    assert maps.tiles_in_use == 2


def test_filter_particles_share_most_of_their_maps(loop_run) -> None:
    core = loop_run[0]
    assert core.maps is not None
    per_particle = sum(core.maps.tiles_of(i) for i in range(core.n))
    # each update rewrites the tiles its scan hits, yet fewer than half are held apart
    assert core.maps.tiles_in_use < per_particle / 2, (core.maps.tiles_in_use, per_particle)


def test_deterministic_for_a_seed_and_seeds_differ() -> None:
    truth = tour()[:160]
    odom = odometry(truth)

    def run(seed: int) -> np.ndarray:
        core = GmappingSlam(seed=seed, particles=8)
        return np.array(
            [
                [p.x, p.y, p.yaw]
                for p in (
                    core.process(simulate(t, stamp=0.1 * k), o)
                    for k, (t, o) in enumerate(zip(truth, odom))
                )
            ]
        )

    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_laser_pose_is_applied() -> None:
    lp = (0.3, 0.1, 0.2)
    core = GmappingSlam(laser_pose=list(lp), particles=4)
    laser = (
        0.5 + math.cos(0.1) * lp[0] - math.sin(0.1) * lp[1],
        0.2 + math.sin(0.1) * lp[0] + math.cos(0.1) * lp[1],
        0.1 + lp[2],
    )
    core.process(room_scan(laser), Pose2D(0.5, 0.2, 0.1))
    grid = core.occupancy_grid()
    # the room's wall at y = -3 is where it is in the world, not shifted by the laser offset
    col = int((0.5 - grid.origin_x) / grid.resolution)
    rows = np.flatnonzero(grid.data[:, col] == 100)
    ys = grid.origin_y + (rows + 0.5) * grid.resolution
    assert np.min(np.abs(ys + 3.0)) < 0.05


def test_unknown_parameter_is_an_error() -> None:
    with pytest.raises(ConfigError, match="particels"):
        GmappingSlam(particels=3)
