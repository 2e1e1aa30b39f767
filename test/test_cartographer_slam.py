"""cartographer_slam core: branch-and-bound equals exhaustive search, a known loop closes,
the sparse pose adjustment recovers a perturbed ground-truth graph (Huber keeps a wrong loop
closure from spoiling it), and local SLAM follows a path in a known room."""

from __future__ import annotations

import math

import numpy as np
import pytest
from room_scans import simulate

from slam_bench.core.geometry import compose, inverse, relative, wrap_angle
from slam_bench.core.types import Pose2D
from slam_bench.slam.cartographer import DEFAULTS, CartographerSlam
from slam_bench.slam.cartographer.branch_and_bound import (
    PrecomputationStack,
    branch_and_bound,
    discretize_scans,
    exhaustive,
)
from slam_bench.slam.cartographer.constraints import ConstraintBuilder
from slam_bench.slam.cartographer.optimizer import Residuals, optimize
from slam_bench.slam.cartographer.range_data import (
    adaptive_voxel_filter,
    range_data_from_scan,
    voxel_filter,
)
from slam_bench.slam.cartographer.submaps import Submap


def room_submap(poses: list[tuple[float, float, float]]) -> Submap:
    """A finished submap of the room from scans at known laser poses."""
    s = Submap(np.array(poses[0][:2]), 0.05, 0.55, 0.49, 0)
    for k, p in enumerate(poses):
        rd = range_data_from_scan(simulate(p, noise=0.01, seed=k), 0.0, 30.0, 5.0, 0.025)
        s.insert(np.array(p), rd.returns, rd.misses)
    s.finish()
    return s


@pytest.fixture(scope="module")
def submap() -> Submap:
    return room_submap([(0.1 * k, 0.05 * k, math.radians(2.0 * k)) for k in range(12)])


def scan_points(pose: tuple[float, float, float], n_min: int = 100, seed: int = 99) -> np.ndarray:
    rd = range_data_from_scan(simulate(pose, noise=0.01, seed=seed), 0.0, 30.0, 5.0, 0.025)
    return adaptive_voxel_filter(rd.returns, 0.9, n_min, 50.0)


@pytest.mark.parametrize("size", [0.001, 0.025, 0.3, 0.9, 7.0])
def test_voxel_filter_keeps_the_first_point_of_each_voxel(size: float) -> None:
    rng = np.random.default_rng(3)
    pts = rng.uniform(-30.0, 30.0, (1040, 2))
    pts[600:] = pts[:440] + rng.uniform(-0.01, 0.01, (440, 2))  # many points share voxels
    cells = [tuple(np.floor(p / size).astype(int)) for p in pts]
    first = sorted({c: i for i, c in reversed(list(enumerate(cells)))}.values())
    np.testing.assert_array_equal(voxel_filter(pts, size), pts[first])
    assert len(voxel_filter(pts[:0], size)) == 0
    far = np.array([[-1e6, -1e6], [1e6, 1e6], [1e6, 1e6 + 1e-3], [0.0, 0.0]])
    assert len(voxel_filter(far, 7e-4)) == 4  # beyond the kernel's int64 keys: still exact


@pytest.mark.parametrize("depth", [1, 3, 4])
@pytest.mark.parametrize("guess", [(0.3, -0.2, 0.05), (-0.4, 0.3, -0.08), (0.0, 0.0, 0.0)])
def test_branch_and_bound_equals_exhaustive(submap: Submap, depth: int, guess) -> None:
    truth = (1.0, 0.5, 0.2)
    pts = scan_points(truth)
    initial = compose(np.array(truth), np.array(guess))
    cols, rows, _ = discretize_scans(pts, initial, submap.origin, 0.05, math.radians(6.0))
    stack = PrecomputationStack(submap.prob, depth)
    w = 12  # cells: a 0.6 m window
    ref = exhaustive(stack.grids[0], stack.pad, cols, rows, w, w)
    got = branch_and_bound(stack.grids, stack.pad, cols, rows, w, w, -1)
    assert got[3] == ref[3]  # the same best score
    assert got[:3] == ref[:3]  # and the same candidate (the best is unique here)


def test_precomputed_grids_bound_every_block(submap: Submap) -> None:
    stack = PrecomputationStack(submap.prob, 4)
    g0, pad = stack.grids[0], stack.pad
    rng = np.random.default_rng(0)
    for _ in range(200):
        h = int(rng.integers(1, 4))
        r = int(rng.integers(-pad, submap.prob.shape[0]))
        c = int(rng.integers(-pad, submap.prob.shape[1]))
        block = g0[r + pad : r + pad + 2**h, c + pad : c + pad + 2**h]
        assert stack.grids[h][r + pad, c + pad] == block.max()


def test_known_loop_closes(submap: Submap) -> None:
    """A node 0.9 m and 12 deg away from where the drift put it is found by the loop-closure
    search and refined to within a cell of the truth."""
    truth = np.array([1.2, 0.8, 0.4])
    guess = compose(truth, np.array([0.6, -0.7, math.radians(-12.0)]))
    builder = ConstraintBuilder(dict(DEFAULTS))
    c = builder.compute(submap, 7, scan_points(tuple(truth)), guess)
    assert c is not None and c.loop
    found = compose(submap.local_pose, c.z)
    before = math.hypot(*(guess - truth)[:2])
    after = math.hypot(*(found - truth)[:2])
    assert before > 0.9 and after < 0.05, (before, after)
    assert abs(wrap_angle(found[2] - truth[2])) < math.radians(0.5)


def test_no_loop_closure_below_min_score(submap: Submap) -> None:
    """Points that fit nowhere (a random cloud) give no constraint."""
    pts = np.random.default_rng(3).uniform(-6.0, 6.0, (150, 2))
    builder = ConstraintBuilder(dict(DEFAULTS))
    assert builder.compute(submap, 0, pts, np.array([0.5, 0.5, 0.0])) is None


def _square_graph(rng: np.random.Generator):
    """Ground truth: 4 submaps and 40 nodes around a 10 m square loop."""
    nodes = []
    for k in range(40):
        side, t = divmod(k, 10)
        x, y = [(t, 0.0), (10.0, t), (10.0 - t, 10.0), (0.0, 10.0 - t)][side]
        nodes.append([x, y, wrap_angle(side * math.pi / 2)])
    nodes = np.array(nodes, dtype=float)
    subs = nodes[::10] + np.array([0.3, -0.2, 0.0])
    subs[:, 2] = 0.0
    return subs, nodes


def _residuals(subs, nodes, extra=()):
    ii, jj, zz, wt, wr, rob = [], [], [], [], [], []
    ns = len(subs)
    for k in range(len(nodes)):
        for s in {k // 10, (k // 10 + 1) % 4 if k % 10 >= 5 else k // 10}:
            ii.append(s), jj.append(ns + k), zz.append(relative(subs[s], nodes[k]))
            wt.append(5e2), wr.append(1.6e3), rob.append(False)
    for k in range(len(nodes) - 1):
        ii.append(ns + k), jj.append(ns + k + 1), zz.append(relative(nodes[k], nodes[k + 1]))
        wt.append(1e5), wr.append(1e5), rob.append(False)
    for s, k, z in extra:
        ii.append(s), jj.append(ns + k), zz.append(z)
        wt.append(1.1e4), wr.append(1e5), rob.append(True)
    return Residuals(
        np.array(ii),
        np.array(jj),
        np.array(zz),
        np.array(wt),
        np.array(wr),
        np.array(rob, dtype=bool),
    )


def test_optimizer_recovers_perturbed_ground_truth() -> None:
    rng = np.random.default_rng(1)
    subs, nodes = _square_graph(rng)
    truth = np.vstack([subs, nodes])
    res = _residuals(subs, nodes, [(0, 39, relative(subs[0], nodes[39]))])
    start = truth.copy()
    start[1:, :2] += rng.normal(0.0, 0.3, (len(truth) - 1, 2))
    start[1:, 2] += rng.normal(0.0, 0.05, len(truth) - 1)
    x, summary = optimize(start, res, huber_scale=10.0, max_iterations=50)
    assert summary.final_cost < 1e-6 * summary.initial_cost
    assert np.abs(x[:, :2] - truth[:, :2]).max() < 1e-4
    assert np.abs(wrap_angle(x[:, 2] - truth[:, 2])).max() < 1e-5


def test_arrowhead_solve_equals_the_sparse_solver() -> None:
    """The Schur-complement solve of a chain bordered by submaps gives SuperLU's answer, and
    declines what is not such a system; optimize() with the chain hint gives the same poses."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    from slam_bench.slam.cartographer.optimizer import solve_arrowhead

    rng = np.random.default_rng(3)
    nc, nb = 60, 9
    band = sp.diags([rng.normal(size=nc - k) for k in range(1, 6)], list(range(1, 6)))
    border = sp.random(nc, nb, density=0.3, random_state=4)
    upper = sp.bmat([[band, border], [None, sp.random(nb, nb, density=0.5, random_state=5)]])
    a = (upper + upper.T + sp.identity(nc + nb) * 40.0).tocsc()
    g = rng.normal(size=nc + nb)
    assert np.allclose(solve_arrowhead(a, g, nc), spsolve(a, g), atol=1e-12)
    assert (
        solve_arrowhead(a + sp.csc_matrix(([1.0, 1.0], ([0, 30], [30, 0])), shape=a.shape), g, nc)
        is None
    )  # off the band
    assert solve_arrowhead(-a, g, nc) is None  # not positive definite

    subs, nodes = _square_graph(rng)
    res = _residuals(subs, nodes, [(0, 39, relative(subs[0], nodes[39]))])
    # nodes first, submaps last, the first submap fixed: as the pose graph calls it
    order = np.r_[len(subs) : len(subs) + len(nodes), 0 : len(subs)]
    where = np.argsort(order)
    res2 = type(res)(
        i=where[res.i], j=where[res.j], z=res.z, w_t=res.w_t, w_r=res.w_r, robust=res.robust
    )
    start = np.vstack([nodes, subs]) + rng.normal(0.0, 0.1, (len(order), 3))
    plain, _ = optimize(start, res2, 10.0, 50, fixed=len(nodes))
    fast, _ = optimize(start, res2, 10.0, 50, fixed=len(nodes), chain=len(nodes))
    assert np.abs(fast - plain).max() < 1e-8


def test_huber_loss_limits_a_wrong_loop_closure() -> None:
    """One loop closure 1 m off among five right ones: with the Huber loss the nodes stay
    within a millimetre and the worst pose moves a fraction of what a squared loss allows."""
    rng = np.random.default_rng(2)
    subs, nodes = _square_graph(rng)
    truth = np.vstack([subs, nodes])
    good = [(0, k, relative(subs[0], nodes[k])) for k in (36, 37, 38, 39, 35)]
    bad = [(1, 3, compose(relative(subs[1], nodes[3]), np.array([1.0, 0.0, 0.0])))]
    res = _residuals(subs, nodes, good + bad)
    x, _ = optimize(truth, res, huber_scale=10.0, max_iterations=50)
    squared = Residuals(res.i, res.j, res.z, res.w_t, res.w_r, np.zeros_like(res.robust))
    xs, _ = optimize(truth, squared, huber_scale=10.0, max_iterations=50)
    err = np.abs(x[:, :2] - truth[:, :2])
    err_squared = np.abs(xs[:, :2] - truth[:, :2])
    assert err[len(subs) :].max() < 1e-3
    assert err.max() < 0.2 * err_squared.max(), (err.max(), err_squared.max())


def test_local_slam_follows_a_path_in_the_room() -> None:
    core = CartographerSlam(background_optimization=False)
    truth = [(0.03 * i, 0.01 * i, math.radians(0.8 * i)) for i in range(60)]
    for i, t in enumerate(truth):
        # odometry 2 % short and 10 % short in rotation (5 deg of 48): the correlative search
        # finds each step's turn, the least-squares fit the rest
        p = core.process(
            simulate(t, noise=0.01, seed=i, stamp=0.05 * i),
            Pose2D(0.98 * t[0], 0.98 * t[1], 0.9 * t[2]),
        )
    # cartographer's weights (translation 10 against occupied space 1) keep the translation
    # near the odometry's prediction; the rotation is the correlative search's
    assert math.hypot(p.x - truth[-1][0], p.y - truth[-1][1]) < 0.05
    assert abs(p.yaw - truth[-1][2]) < math.radians(0.5)
    assert len(core.graph.nodes) >= 10  # the motion filter let the moving scans in
    grid = core.occupancy_grid()
    assert (grid.data >= 0).sum() > 1000 and (grid.data > 60).sum() > 100
    core.finish()
    core.close()
    final = core.final_trajectory()  # one pose per scan, in the optimised graph
    assert len(final) == len(truth)
    assert math.hypot(final[-1].x - truth[-1][0], final[-1].y - truth[-1][1]) < 0.05
    g = core.map_to_odom()
    assert g is not None
    # map -> odom carries the last odometry to the last pose
    last_odom = np.array([0.98 * truth[-1][0], 0.98 * truth[-1][1], 0.9 * truth[-1][2]])
    pose = compose(np.array([g.x, g.y, g.yaw]), last_odom)
    assert math.hypot(pose[0] - truth[-1][0], pose[1] - truth[-1][1]) < 0.05
    assert inverse(pose).shape == (3,)


def test_worker_runs_newer_work_first_and_finish_waits_for_all() -> None:
    """The pose-graph worker takes new nodes' searches and optimisations before the searches
    of older nodes (pose_graph.py), drops nothing before wait() (but what a budget leaves),
    and close() drops the rest."""
    import threading
    import time

    from slam_bench.slam.cartographer.pose_graph import PoseGraph

    graph = PoseGraph({**DEFAULTS, "background_optimization": True})
    gate, order = threading.Event(), []
    graph._submit(gate.wait)  # keeps the worker busy while the others queue up
    while graph.backlog():  # until the worker has taken it
        time.sleep(0.001)
    graph._submit(lambda: order.append("older nodes"), urgent=False)
    graph._submit(lambda: order.append("new node"))
    graph._submit(lambda: order.append("optimisation"))
    assert graph.backlog() == 3
    gate.set()
    graph.wait()
    assert order == ["new node", "optimisation", "older nodes"]
    gate.clear()  # a budget: what has not started within it is dropped, the running ends
    graph._submit(gate.wait)
    graph._submit(lambda: order.append("past the budget"), urgent=False)
    while graph.backlog() > 1:  # until the worker has taken the gate
        time.sleep(0.001)
    threading.Timer(0.3, gate.set).start()
    graph.wait(budget_s=0.05)
    assert graph.stats.dropped_tasks == 1 and gate.is_set() and graph.backlog() == 0
    gate.clear()
    graph._submit(gate.wait)
    graph._submit(lambda: order.append("dropped"), urgent=False)
    threading.Timer(0.2, gate.set).start()
    graph.close()
    assert order == ["new node", "optimisation", "older nodes"] and graph.backlog() == 0


def test_unknown_parameter_is_an_error() -> None:
    from slam_bench.errors import ConfigError

    with pytest.raises(ConfigError, match="num_range_datas"):
        CartographerSlam(num_range_datas=3)


def test_config_file_states_the_core_defaults() -> None:
    """config/cartographer_slam.yaml documents the defaults: it must say what the core uses."""
    from pathlib import Path

    from slam_bench.core.safe_yaml import load_yaml
    from slam_bench.errors import ConfigError

    path = Path(__file__).resolve().parents[1] / "config" / "cartographer_slam.yaml"
    values = load_yaml(path.read_text(), str(path), ConfigError)["/**"]["ros__parameters"]
    for key, default in DEFAULTS.items():
        assert key in values, key
        assert type(values[key]) is type(default), key
        assert values[key] == pytest.approx(default), key
