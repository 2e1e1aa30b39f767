"""vinySLAM's TBM cell: the combination rule and the discrepancy on hand-computed answers, and
against the conjunctive rule written out on the full frame {empty set, E, O, {O, E}}; the map
update of one ray cell by cell."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from slam_bench.slam import viny_kernels as vk

# focal sets as bit masks over {E = 1, O = 2}: 0 conflict, 1 empty, 2 occupied, 3 unknown
CONFLICT, EMPTY, OCC, UNKNOWN = 0, 1, 2, 3


def conjunctive_full(a: dict[int, float], b: dict[int, float]) -> dict[int, float]:
    """The TBM's unnormalised conjunctive rule: m(A) = sum over B & C = A of m1(B) m2(C)."""
    out = dict.fromkeys(range(4), 0.0)
    for (x, mx), (y, my) in itertools.product(a.items(), b.items()):
        out[x & y] += mx * my
    return out


def belief(o: float, e: float) -> dict[int, float]:
    return {CONFLICT: 0.0, EMPTY: e, OCC: o, UNKNOWN: 1.0 - o - e}


def test_unknown_cell_takes_the_observation():
    # a hit: p 0.95, quality 0.04 x scan quality 0.9
    oo, oe = vk.observation(0.95, 0.04 * 0.9)
    assert (oo, oe) == pytest.approx((0.0342, 0.0018))
    assert vk.combine(0.0, 0.0, oo, oe) == pytest.approx((0.0342, 0.0018))


def test_two_hits_by_hand():
    o, e = vk.combine(0.0342, 0.0018, 0.0342, 0.0018)
    # no = 0.0342 * (0.0342 + 0.964) + 0.964 * 0.0342, ne likewise, conflict 2 * 0.0342 * 0.0018
    k = 1.0 - 2 * 0.0342 * 0.0018
    assert o == pytest.approx(0.06710724 / k, rel=1e-12)
    assert e == pytest.approx(0.00347364 / k, rel=1e-12)


def test_conflict_is_renormalised_away():
    # cell (o 0.8, e 0.1, u 0.1) meets (o 0, e 0.5, u 0.5): conflict 0.4, rest / 0.6
    o, e = vk.combine(0.8, 0.1, 0.0, 0.5)
    assert (o, e) == pytest.approx((2.0 / 3.0, 0.25))
    # an absolutely sure cell contradicted by an absolutely sure observation: back to unknown
    assert vk.combine(1.0, 0.0, 0.0, 1.0) == (0.0, 0.0)


def test_vacuous_observation_changes_nothing():
    assert vk.combine(0.3, 0.2, 0.0, 0.0) == pytest.approx((0.3, 0.2))


def test_combination_matches_the_full_frame_rule():
    rng = np.random.default_rng(0)
    for _ in range(200):
        a = rng.dirichlet([1, 1, 1])
        b = rng.dirichlet([1, 1, 1])
        full = conjunctive_full(belief(a[0], a[1]), belief(b[0], b[1]))
        k = 1.0 - full[CONFLICT]
        assert vk.combine(a[0], a[1], b[0], b[1]) == pytest.approx((full[OCC] / k, full[EMPTY] / k))
        # the conflict the discrepancy uses is the full rule's empty-set mass
        unknown = 0.5 * (a[2] + b[2])
        expected = 0.5 * unknown + (1 - unknown) * 0.5 * (full[CONFLICT] + abs(b[0] - a[0]))
        assert vk.discrepancy(a[0], a[1], b[0], b[1]) == pytest.approx(expected)


def test_combination_is_commutative_and_associative():
    rng = np.random.default_rng(1)
    for _ in range(100):
        a, b, c = (rng.dirichlet([1, 1, 1]) for _ in range(3))
        ab = vk.combine(a[0], a[1], b[0], b[1])
        assert ab == pytest.approx(vk.combine(b[0], b[1], a[0], a[1]))
        bc = vk.combine(b[0], b[1], c[0], c[1])
        assert vk.combine(ab[0], ab[1], c[0], c[1]) == pytest.approx(vk.combine(a[0], a[1], *bc))


def test_discrepancy_of_a_sure_obstacle():
    assert vk.discrepancy(0.0, 0.0, 1.0, 0.0) == 0.5  # unknown cell
    assert vk.discrepancy(1.0, 0.0, 1.0, 0.0) == 0.0  # surely occupied
    assert vk.discrepancy(0.0, 1.0, 1.0, 0.0) == 1.0  # surely empty
    # (o 2/3, e 1/4, u 1/12): unknown 1/24, conflict 1/4, |1 - 2/3| = 1/3 -> 173/576
    assert vk.discrepancy(2.0 / 3.0, 0.25, 1.0, 0.0) == pytest.approx(173.0 / 576.0)


def test_one_ray_cell_by_cell():
    """Laser at the centre of cell 0 of a 1 x 30 strip, a hit 1 m along +x (cell 20): cells
    0..19 get the empty observation except those within the blur (0.28 m) of the hit, which
    get the rising occupancy; cell 20 gets the hit; cells beyond are untouched."""
    res = 0.05
    grid = np.zeros((1, 30, 2), dtype=np.float32)
    q = 0.9
    vk.update_map(
        grid,
        1.0 / res,
        -0.025,
        -0.025,
        0.0,
        0.0,
        0.0,
        np.array([[1.0, 0.0]]),
        np.array([True]),
        0.95,
        0.04,
        0.01,
        0.003,
        q,
        0.28,
    )
    for i in range(30):
        o, e = float(grid[0, i, 0]), float(grid[0, i, 1])
        d = (20 - i) * res
        if i > 20:
            assert (o, e) == (0.0, 0.0)
            continue
        if i == 20:
            expected = vk.observation(0.95, 0.04 * q)
        elif d < 0.28:
            expected = vk.observation(0.95 * (1 - d * d / 0.28**2), 0.003 * q)
        else:
            expected = vk.observation(0.01, 0.003 * q)
        assert (o, e) == pytest.approx(expected, rel=1e-6), i
    pct = vk.to_percent(grid)[0]
    assert pct[20] == 95 and pct[5] == 1 and pct[25] == -1
    assert pct[19] == round(100 * 0.95 * (1 - 0.05**2 / 0.28**2))


def test_score_prefers_the_wall():
    """A wall of sure-occupied cells at x = 1 m: hits on it score 1, hits 20 cm off score
    what the cells there hold (unknown: 0.5)."""
    res = 0.05
    grid = np.zeros((40, 40, 2), dtype=np.float32)
    grid[:, 20, 0] = 1.0  # column 20 = x in [1.0, 1.05)
    hits = np.array([[1.02, y] for y in np.linspace(-0.5, 0.5, 11)])
    w = np.ones(len(hits))
    on = vk.scan_probability(grid, 1 / res, 0.0, -1.0, hits, w, 0.0, 0.0, 0.0, False)
    off = vk.scan_probability(grid, 1 / res, 0.0, -1.0, hits, w, 0.2, 0.0, 0.0, False)
    assert on == 1.0 and off == 0.5
    # rotated by 90 deg the hits leave the wall: a mix, strictly worse
    assert vk.scan_probability(grid, 1 / res, 0.0, -1.0, hits, w, 0.0, 0.0, math.pi / 2, False) < on
