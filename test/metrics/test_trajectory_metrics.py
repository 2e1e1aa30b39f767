"""Trajectory metrics: known answers by construction, evo cross-checks, the Intel relations."""

from __future__ import annotations

import numpy as np
import pytest

# evo is pinned in requirements-test.txt: without it the cross-checks fail (an install error),
# rather than a module-level importorskip skipping every test of this file.
from evo.core import metrics as evo_metrics
from evo.core import sync as evo_sync
from evo.core import trajectory as evo_traj

from slam_bench.core.geometry import compose, relative, wrap_angle
from slam_bench.core.types import Relation, Trajectory
from slam_bench.errors import InputError
from slam_bench.metrics.trajectory import (
    associate,
    ate,
    fit_se2,
    interpolate,
    relation_errors,
    rpe,
)


def _traj(stamps, poses) -> Trajectory:
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    return Trajectory(np.asarray(stamps, dtype=float), p[:, :2], p[:, 2])


def _poses(t: Trajectory) -> np.ndarray:
    return np.column_stack([t.xy, t.yaw])


def _random_walk(n: int, seed: int = 0, dt: float = 0.1) -> Trajectory:
    """A wandering planar path with turning yaw; stamps every dt from 100 s."""
    rng = np.random.default_rng(seed)
    steps = np.column_stack(
        [rng.uniform(0.05, 0.3, n), rng.normal(0, 0.02, n), rng.normal(0, 0.2, n)]
    )
    poses = np.zeros((n, 3))
    for k in range(1, n):
        poses[k] = compose(poses[k - 1], steps[k])
    return _traj(100.0 + dt * np.arange(n), poses)


# --- association --------------------------------------------------------------------------


def test_interpolation_at_midpoints_is_linear():
    est = _traj([0.0, 1.0, 2.0], [[0, 0, 0], [2, 4, 0.4], [4, 4, 0.2]])
    poses, ok = interpolate(est, np.array([0.5, 1.5, 0.25]), max_gap_s=1.0)
    assert ok.all()
    np.testing.assert_allclose(poses, [[1, 2, 0.2], [3, 4, 0.3], [0.5, 1, 0.1]], atol=1e-12)


def test_interpolation_takes_the_short_arc_across_pi():
    est = _traj([0.0, 1.0], [[0, 0, 3.0], [0, 0, -3.0]])
    poses, ok = interpolate(est, np.array([0.5, 0.25]), max_gap_s=1.0)
    assert ok.all()
    # halfway between +3.0 and -3.0 the short way is ±pi, never 0
    assert abs(wrap_angle(poses[0, 2] - np.pi)) < 1e-12
    assert abs(wrap_angle(poses[1, 2] - (3.0 + 0.25 * (2 * np.pi - 6.0)))) < 1e-12


def test_interpolation_sorts_an_unsorted_estimate():
    est = _traj([2.0, 0.0, 1.0], [[4, 0, 0], [0, 0, 0], [2, 0, 0]])
    poses, ok = interpolate(est, np.array([0.5, 1.5]), max_gap_s=1.0)
    assert ok.all()
    np.testing.assert_allclose(poses[:, 0], [1.0, 3.0])


def test_stamps_outside_span_or_in_gaps_are_unmatched_and_counted():
    est = _traj([0.0, 0.4, 0.8, 5.0, 5.2], np.zeros((5, 3)))
    ref = _traj([-1.0, 0.2, 0.8, 2.0, 5.1, 9.0, 5.0 + 5e-7], np.zeros((7, 3)))
    a = associate(est, ref, max_gap_s=0.5)
    np.testing.assert_allclose(a.stamps, [0.2, 0.8, 5.0 + 5e-7, 5.1])
    assert a.n_matched == 4 and a.n_unmatched == 3  # -1 (before), 2.0 (gap 4.2 s), 9 (after)
    # max_gap_s = 0 keeps only stamps an estimate pose carries (to 1 µs)
    a0 = associate(est, ref, max_gap_s=0.0)
    np.testing.assert_allclose(a0.stamps, [0.8, 5.0 + 5e-7])


# --- ATE ----------------------------------------------------------------------------------


def test_ate_is_zero_after_se2_alignment_of_a_moved_copy():
    ref = _random_walk(300, seed=1)
    moved = np.array([12.0, -7.0, 2.5])
    est = _traj(ref.stamps, compose(moved, _poses(ref)))
    r = ate(est, ref, alignment="se2")
    assert r.rmse < 1e-9 and r.max < 1e-9
    assert r.n_matched == 300 and r.n_unmatched == 0
    np.testing.assert_allclose(compose(r.transform, moved), [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(_poses(r.aligned), _poses(ref), atol=1e-9)


def test_ate_without_alignment_has_the_known_value():
    # a circle of radius 3 rotated by 0.5 rad about its centre: every point moves 2 r sin(θ/2)
    ang = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    ref = _traj(np.arange(200.0), np.column_stack([3 * np.cos(ang), 3 * np.sin(ang), ang]))
    est = _traj(ref.stamps, compose(np.array([0.0, 0.0, 0.5]), _poses(ref)))
    expected = 2 * 3 * np.sin(0.25)
    r = ate(est, ref, alignment="none")
    for v in (r.rmse, r.mean, r.median, r.max):
        assert v == pytest.approx(expected, abs=1e-12)
    assert r.std == pytest.approx(0.0, abs=1e-12)
    assert ate(est, ref, alignment="se2").rmse < 1e-9
    # a pure shift of (3, 4) gives exactly 5 m
    shifted = _traj(ref.stamps, _poses(ref) + [3.0, 4.0, 0.0])
    assert ate(shifted, ref, alignment="none").rmse == pytest.approx(5.0)


def test_ate_interpolates_an_estimate_at_other_stamps():
    # estimate at 10 Hz along x at 1 m/s; reference at odd stamps in between, shifted 0.2 m in y
    est = _traj(
        np.arange(0, 10.01, 0.1), np.column_stack([np.arange(101) * 0.1, np.zeros((101, 2))])
    )
    t = np.arange(0.05, 9.9, 0.37)
    ref = _traj(t, np.column_stack([t, np.full_like(t, 0.2), np.zeros_like(t)]))
    r = ate(est, ref, alignment="none")
    assert r.n_matched == len(t)
    assert r.rmse == pytest.approx(0.2, abs=1e-9)


def test_fit_se2_recovers_the_transform_from_noisy_points():
    rng = np.random.default_rng(3)
    src = rng.uniform(-10, 10, (500, 2))
    truth = np.array([1.5, -2.0, -2.2])
    dst = compose(truth, np.column_stack([src, np.zeros(500)]))[:, :2] + rng.normal(
        0, 0.01, (500, 2)
    )
    np.testing.assert_allclose(fit_se2(src, dst), truth, atol=5e-3)


def test_ate_with_too_few_matches_is_an_input_error():
    est = _traj([0.0, 1.0], np.zeros((2, 3)))
    ref = _traj([0.0, 1.0, 50.0], np.zeros((3, 3)))
    with pytest.raises(InputError, match="only 2 of 3"):
        ate(est, ref)


# --- RPE ----------------------------------------------------------------------------------


def _straight(n: int, step: float) -> Trajectory:
    return _traj(np.arange(float(n)), np.column_stack([step * np.arange(n), np.zeros((n, 2))]))


def test_rpe_translation_of_a_scaled_path_is_the_known_value():
    ref, est = _straight(21, 1.0), _straight(21, 1.1)
    r1 = rpe(est, ref, delta=1, delta_unit="frames")
    assert r1.n_pairs == 20
    assert r1.translation.mean == pytest.approx(0.1) and r1.translation.std < 1e-12
    assert r1.rotation.max == 0.0
    r2 = rpe(est, ref, delta=2.0, delta_unit="m")  # 2 m along the reference = 2 frames
    assert r2.n_pairs == 19 and r2.translation.rmse == pytest.approx(0.2)
    r3 = rpe(est, ref, delta=5.0, delta_unit="m", all_pairs=False)
    np.testing.assert_array_equal(r3.pairs, [[0, 5], [5, 10], [10, 15], [15, 20]])
    assert r3.translation.mean == pytest.approx(0.5)


def test_rpe_rotation_of_a_yaw_drift_is_the_known_value():
    ref = _straight(11, 1.0)
    drifting = _poses(ref).copy()
    drifting[:, 2] = 0.01 * np.arange(11)
    r = rpe(_traj(ref.stamps, drifting), ref, delta=1, delta_unit="frames")
    np.testing.assert_allclose(r.rotation.mean, 0.01)
    # heading error a_i turns the 1 m step: |R(-a_i)(1, 0) - (1, 0)| = 2 sin(a_i / 2)
    expected = 2 * np.sin(0.01 * np.arange(10) / 2)
    assert r.translation.mean == pytest.approx(expected.mean(), abs=1e-12)
    assert r.translation.max == pytest.approx(expected.max(), abs=1e-12)


def test_rpe_is_independent_of_the_global_frame():
    ref = _random_walk(200, seed=4)
    rng = np.random.default_rng(5)
    noisy = _poses(ref) + np.column_stack([rng.normal(0, 0.02, (200, 2)), rng.normal(0, 0.01, 200)])
    a = rpe(_traj(ref.stamps, noisy), ref, delta=1.0)
    b = rpe(_traj(ref.stamps, compose(np.array([5.0, 1.0, 1.0]), noisy)), ref, delta=1.0)
    assert a.translation.rmse == pytest.approx(b.translation.rmse, rel=1e-9)
    assert a.rotation.rmse == pytest.approx(b.rotation.rmse, rel=1e-9)


def test_rpe_without_pairs_is_an_input_error():
    with pytest.raises(InputError, match="no pose pair"):
        rpe(_straight(5, 1.0), _straight(5, 1.0), delta=10.0, delta_unit="m")


# --- relations ----------------------------------------------------------------------------


def _relations_from(traj: Trajectory, pairs) -> list[Relation]:
    p = _poses(traj)
    out = []
    for i, j in pairs:
        x, y, yaw = relative(p[i], p[j])
        out.append(Relation(float(traj.stamps[i]), float(traj.stamps[j]), x, y, yaw))
    return out


def test_a_trajectory_satisfying_its_relations_has_zero_error():
    ref = _random_walk(100, seed=6)
    rels = _relations_from(ref, [(0, 5), (10, 90), (50, 51), (99, 3)])
    moved = _traj(
        ref.stamps, compose(np.array([-3.0, 8.0, 2.0]), _poses(ref))
    )  # no alignment needed
    r = relation_errors(moved, rels)
    assert r.n_used == 4 and r.n_outside == 0
    assert r.translation_mean < 1e-9 and r.rotation_mean < 1e-9


def test_relation_error_known_value_and_outside_endpoints_counted():
    ref = _traj([0.0, 1.0, 2.0], [[0, 0, np.pi / 2], [0, 1, np.pi / 2], [0, 2, -np.pi / 2 + 0.01]])
    rels = [
        Relation(0.0, 1.0, 1.0 + 0.3, 0.4, 0.0),  # 0.5 m off, no rotation error
        Relation(
            1.0, 2.0, 1.0, 0.0, np.pi - 0.01
        ),  # estimated -pi+0.01 vs pi-0.01: 0.02 rad across ±pi
        Relation(1.0, 7.0, 0.0, 0.0, 0.0),  # t2 after the estimate's end
        Relation(-1.0, 1.0, 0.0, 0.0, 0.0),  # t1 before its start
    ]
    r = relation_errors(ref, rels)
    assert r.n_used == 2 and r.n_outside == 2
    np.testing.assert_allclose(r.translation_errors, [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(r.rotation_errors, [0.0, 0.02], atol=1e-12)
    d = r.as_dict()
    assert d["translation_mean"] == pytest.approx(0.25) and d["translation_std"] == pytest.approx(
        0.25
    )
    assert d["translation_sq_mean"] == pytest.approx(0.125)
    assert d["rotation_mean_deg"] == pytest.approx(np.degrees(0.01))
    assert d["n_used"] == 2 and d["n_outside"] == 2


def test_relations_all_outside_is_an_input_error():
    with pytest.raises(InputError, match="none of the 1 relations"):
        relation_errors(_straight(3, 1.0), [Relation(10.0, 11.0, 0, 0, 0)])


# --- evo cross-checks (evo is GPL: imported here, in tests, only) ----------------------------


def _to_evo(t: Trajectory):
    n = len(t)
    xyz = np.column_stack([t.xy, np.zeros(n)])
    quat_wxyz = np.column_stack([np.cos(t.yaw / 2), np.zeros((n, 2)), np.sin(t.yaw / 2)])
    return evo_traj.PoseTrajectory3D(
        positions_xyz=xyz, orientations_quat_wxyz=quat_wxyz, timestamps=t.stamps
    )


def _noisy_pair(n: int = 400, seed: int = 7) -> tuple[Trajectory, Trajectory]:
    ref = _random_walk(n, seed=seed)
    rng = np.random.default_rng(seed + 100)
    drift = np.cumsum(
        np.column_stack([rng.normal(0, 0.01, (n, 2)), rng.normal(0, 0.004, n)]), axis=0
    )
    est = compose(np.array([4.0, -2.0, 0.9]), _poses(ref) + drift)
    # the estimate holds only some of the reference stamps (every other one, plus extra ones)
    keep = np.sort(np.r_[np.arange(0, n, 2), [3, 7, 11]])
    return _traj(ref.stamps[keep], est[keep]), ref


@pytest.mark.parametrize("alignment", ["none", "se2"])
def test_ate_matches_evo_on_exact_stamps(alignment):
    est, ref = _noisy_pair()
    ours = ate(est, ref, alignment=alignment, max_gap_s=0.0)  # exact stamps only, like evo's sync
    e_ref, e_est = evo_sync.associate_trajectories(_to_evo(ref), _to_evo(est), max_diff=1e-6)
    if alignment == "se2":
        e_est.align(e_ref, correct_scale=False)
    ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    ape.process_data((e_ref, e_est))
    s = ape.get_all_statistics()
    assert ours.n_matched == e_ref.num_poses == 203
    for key in ("rmse", "mean", "median", "std", "max"):
        assert getattr(ours, key) == pytest.approx(s[key], rel=1e-9, abs=1e-12), key


@pytest.mark.parametrize("delta,all_pairs", [(1, False), (1, True), (10, False), (25, True)])
def test_rpe_by_frames_matches_evo(delta, all_pairs):
    est, ref = _noisy_pair(seed=8)
    ours = rpe(est, ref, delta=delta, delta_unit="frames", all_pairs=all_pairs, max_gap_s=0.0)
    e_ref, e_est = evo_sync.associate_trajectories(_to_evo(ref), _to_evo(est), max_diff=1e-6)
    for relation, stats in (
        (evo_metrics.PoseRelation.translation_part, ours.translation),
        (evo_metrics.PoseRelation.rotation_angle_rad, ours.rotation),
    ):
        m = evo_metrics.RPE(
            relation, delta=delta, delta_unit=evo_metrics.Unit.frames, all_pairs=all_pairs
        )
        m.process_data((e_ref, e_est))
        s = m.get_all_statistics()
        assert stats.n == len(m.error)
        for key in ("rmse", "mean", "median", "std", "max"):
            assert getattr(stats, key) == pytest.approx(s[key], rel=1e-7, abs=1e-10), (
                relation,
                key,
            )


# --- real data: the Intel GMapping reference against the Kümmerle relations ------------------


def test_intel_reference_on_its_relations(datasets_dir):
    from slam_bench.datasets.relations import read_relations
    from slam_bench.datasets.tum import read_tum

    ref = read_tum(datasets_dir / "intel" / "intel-reference.tum")
    rels = read_relations(datasets_dir / "intel" / "intel.relations")
    exact = relation_errors(ref, rels, max_gap_s=0.0)  # endpoints on the 910 scan stamps only
    assert exact.n_used == 90 and exact.n_outside == 2984 - 90  # README: 90 usable
    assert exact.translation_mean == pytest.approx(0.0363, abs=5e-5)  # README: 3.63 cm
    assert exact.rotation_mean == pytest.approx(0.0073, abs=5e-5)  # README: 0.0073 rad
    assert float(np.max(exact.translation_errors)) == pytest.approx(0.179, abs=5e-4)
    # the default 0.5 s gap also interpolates two relations whose endpoints fall between scans
    # less than 0.5 s apart; there the reference turns ~30° in 5 ms (a log-order swap in the
    # GMapping output), so their rotation errors are large (0.40 and 0.25 rad)
    near = relation_errors(ref, rels)
    assert near.n_used == 92 and near.n_outside == 2984 - 92
    assert near.translation_mean == pytest.approx(0.0363, abs=5e-5)
    assert float(np.max(near.rotation_errors)) == pytest.approx(0.405, abs=1e-3)


def test_intel_odometry_on_real_data_matches_readme_and_evo(datasets_dir):
    from slam_bench.datasets.carmen import CarmenLog
    from slam_bench.datasets.relations import read_relations
    from slam_bench.datasets.tum import read_tum

    folder = datasets_dir / "intel"
    odom = list(CarmenLog(folder / "intel-odom.clf").odometry())
    est = Trajectory(
        np.array([o.stamp for o in odom]),
        np.array([(o.x, o.y) for o in odom]),
        np.array([o.yaw for o in odom]),
    )
    ref = read_tum(folder / "intel-reference.tum")
    rel = relation_errors(est, read_relations(folder / "intel.relations"), max_gap_s=0.0)
    # README: raw odometry has mean relation residual 3.31 m / 0.30 rad on the 90 relations
    assert rel.n_used == 90
    assert rel.translation_mean == pytest.approx(3.31, abs=5e-3)
    assert rel.rotation_mean == pytest.approx(0.30, abs=5e-3)
    for alignment in ("none", "se2"):
        ours = ate(est, ref, alignment=alignment, max_gap_s=0.0)
        e_ref, e_est = evo_sync.associate_trajectories(_to_evo(ref), _to_evo(est), max_diff=1e-6)
        if alignment == "se2":
            e_est.align(e_ref, correct_scale=False)  # in place: fresh copies every loop
        ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
        ape.process_data((e_ref, e_est))
        assert ours.n_matched == 910
        assert ours.rmse == pytest.approx(
            ape.get_statistic(evo_metrics.StatisticsType.rmse), rel=1e-9
        )
