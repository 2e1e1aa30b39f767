"""The paper's three map metrics on maps whose right answer is known by construction."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.errors import ConfigError
from slam_bench.metrics.maps import (
    CornerParams,
    EnclosedParams,
    compute_map_metrics,
    count_corners,
    count_enclosed_areas,
    occupied_proportion,
    occupied_proportion_all_cells,
)
from slam_bench.metrics.maps.enclosed import (
    GREY_OF_PERCENT,
    count_holes,
    enclosed_counts,
    otsu_thresholds,
    unknown_levels,
)

FREE, OCC, UNK = 0, 100, -1


def grid(data: np.ndarray) -> OccupancyGrid:
    return OccupancyGrid(data=np.asarray(data, dtype=np.int8), resolution=0.05)


def polygon_room(
    h: int, w: int, corners_xy: np.ndarray, angle_deg: float = 0.0, wall: int = 3
) -> np.ndarray:
    """A free polygon (rotated about its centre), walls `wall` thick, unknown outside."""
    c = np.asarray(corners_xy, float).mean(axis=0)
    a = np.deg2rad(angle_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    pts = ((np.asarray(corners_xy, float) - c) @ rot.T + c).round().astype(np.int32)
    inner = np.zeros((h, w), np.uint8)
    cv2.fillPoly(inner, [pts], 1)
    outer = cv2.dilate(inner, np.ones((2 * wall + 1, 2 * wall + 1), np.uint8))
    data = np.full((h, w), UNK, np.int8)
    data[outer > 0] = OCC
    data[inner > 0] = FREE
    return data


def rect(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def row_of_rooms(k: int, size: int = 24, wall: int = 2) -> np.ndarray:
    """k closed rooms side by side (shared walls), unknown all around."""
    data = np.full((size + 2 * wall + 10, k * (size + wall) + wall + 10), UNK, np.int8)
    data[5 : 5 + size + 2 * wall, 5 : 5 + k * (size + wall) + wall] = OCC
    for i in range(k):
        x = 5 + wall + i * (size + wall)
        data[5 + wall : 5 + wall + size, x : x + size] = FREE
    return data


def overlay(data: np.ndarray, angle_deg: float) -> np.ndarray:
    """The map fused with a copy rotated by angle_deg: what a failed loop closure leaves."""
    h, w = data.shape
    m = cv2.getRotationMatrix2D((w / 2, h / 2), angle_deg, 1.0)
    rot = cv2.warpAffine(
        data.view(np.uint8), m, (w, h), flags=cv2.INTER_NEAREST, borderValue=255
    ).view(np.int8)
    out = np.full_like(data, UNK)
    out[(data == FREE) | (rot == FREE)] = FREE
    out[(data == OCC) | (rot == OCC)] = OCC
    return out


def office() -> np.ndarray:
    """Three rooms (300 x 400 cells); a door joins the top-left one to the right one."""
    d = np.full((300, 400), UNK, np.int8)
    d[40:260, 40:360] = OCC
    d[43:257, 43:357] = FREE
    d[43:257, 200:203] = OCC
    d[150:153, 43:200] = OCC
    d[100:120, 200:203] = FREE
    return d


# ---- occupied proportion -------------------------------------------------------------


def test_occupied_proportion_exact_values() -> None:
    d = np.zeros((10, 20), np.int8)
    d[0, :10] = OCC  # 10 of 200 cells at 1.0: mean 0.05, so exactly those are occupied
    assert occupied_proportion(grid(d)) == pytest.approx(10 / 200)
    d2 = np.concatenate([d, np.full((10, 20), UNK, np.int8)])
    # the headline counts the known cells only
    assert occupied_proportion(grid(d2)) == pytest.approx(10 / 200)
    # the paper's reading: unknown counts as free (white, as its image shows it) and in the
    # denominator; include_unknown makes the headline that reading too
    assert occupied_proportion_all_cells(grid(d2)) == pytest.approx(10 / 400)
    assert occupied_proportion(grid(d2), {"include_unknown": True}) == pytest.approx(10 / 400)
    # with unknown at 0.5 the mean is 0.275: unknown cells count as occupied
    assert occupied_proportion_all_cells(grid(d2), {"unknown_as": 0.5}) == pytest.approx(210 / 400)
    assert occupied_proportion(grid(d2), {"unknown_as": 0.5}) == pytest.approx(10 / 200)


def test_the_headline_does_not_depend_on_the_canvas() -> None:
    """The same map with 200 more cells of unknown on every side: the headline stays, the
    all-cells variant drops with the canvas's area (what each SLAM sizes its own way)."""
    clean = office()
    padded = np.pad(clean, 200, constant_values=UNK)
    n_occupied, n_known = int((clean == OCC).sum()), int((clean >= 0).sum())
    for data in (clean, padded):  # walls at 1.0, floor at 0.0: the walls are the occupied cells
        assert occupied_proportion(grid(data)) == pytest.approx(n_occupied / n_known)
        assert compute_map_metrics(grid(data))["occupied_proportion"] == pytest.approx(
            n_occupied / n_known
        )
        assert occupied_proportion_all_cells(grid(data)) == pytest.approx(n_occupied / data.size)
    assert occupied_proportion_all_cells(grid(padded)) < 0.25 * occupied_proportion(grid(padded))


def test_blurred_walls_raise_the_occupied_proportion() -> None:
    clean = office()
    occ = (clean == OCC).astype(np.float32)
    blurred = np.maximum(cv2.GaussianBlur(occ, (0, 0), 1.5), occ)
    smeared = clean.copy()
    known = clean >= 0
    smeared[known] = np.rint(blurred[known] * 100).astype(np.int8)
    assert occupied_proportion(grid(smeared)) > 1.5 * occupied_proportion(grid(clean))


def test_degenerate_maps_give_a_note_not_a_crash() -> None:
    for data, expected in (
        (np.full((30, 30), UNK), 0.0),
        (np.zeros((30, 30)), 0.0),
        (np.full((30, 30), OCC), 1.0),
    ):
        notes: list[str] = []
        assert occupied_proportion_all_cells(grid(data), notes=notes) == expected
        assert len(notes) == 1 and "same value" in notes[0]
        if (data >= 0).any():
            notes = []
            assert occupied_proportion(grid(data), notes=notes) == expected
            assert len(notes) == 1 and "same value" in notes[0]
    notes = []
    assert occupied_proportion(grid(np.full((30, 30), UNK)), notes=notes) == 0.0
    assert notes == ["occupied_proportion: the map has no known cell: reported 0"]


# ---- corners -------------------------------------------------------------------------


@pytest.mark.parametrize("angle", [0, 3, 10, 20, 30, 45])
@pytest.mark.parametrize(
    "box", [rect(80, 30, 220, 170), rect(30, 30, 90, 60), rect(100, 60, 200, 140)]
)
def test_a_rectangular_room_has_4_corners(angle: float, box: np.ndarray) -> None:
    assert count_corners(grid(polygon_room(200, 300, box, angle))) == 4


@pytest.mark.parametrize("angle", [0, 7, 30, 45])
def test_an_l_shaped_room_has_6_corners(angle: float) -> None:
    l_shape = np.array([[60, 60], [240, 60], [240, 150], [150, 150], [150, 240], [60, 240]])
    assert count_corners(grid(polygon_room(300, 300, l_shape, angle))) == 6


def test_small_specks_do_not_add_corners() -> None:
    rng = np.random.default_rng(0)
    room = polygon_room(300, 400, rect(50, 50, 350, 250))
    for size in (1, 2, 3):
        noisy = room.copy()
        for y, x in rng.integers((60, 60), (235, 335), size=(20, 2)):
            noisy[y : y + size, x : x + size] = OCC
        assert count_corners(grid(noisy)) == 4, size


def test_each_corner_is_counted_once_not_per_pixel() -> None:
    p = CornerParams(merge_distance=0)  # blobs of above-threshold pixels, no joining
    assert count_corners(grid(polygon_room(200, 300, rect(80, 30, 220, 170))), p) == 4


def test_office_corners_exact() -> None:
    # 3 rooms, 12 room corners; those across the 3-cell walls merge into 4 wall junctions
    # (8 left), and the door adds 2 (its two sides, 3 cells apart, merge pairwise): 10.
    assert count_corners(grid(office())) == 10


# ---- enclosed areas ------------------------------------------------------------------


@pytest.mark.parametrize("k", [1, 2, 3, 5, 8])
def test_k_closed_rooms_give_k_enclosed_areas(k: int) -> None:
    assert count_enclosed_areas(grid(row_of_rooms(k))) == k


def test_doors_between_rooms_merge_areas() -> None:
    d = row_of_rooms(4)
    d[12:18, 31:33] = FREE  # door between rooms 1 and 2
    d[12:18, 57:59] = FREE  # and between 2 and 3
    assert count_enclosed_areas(grid(d)) == 2
    assert count_enclosed_areas(grid(office())) == 2


def test_unknown_pocket_counts_once_unknown_is_free() -> None:
    d = polygon_room(120, 120, rect(20, 20, 100, 100))
    d[50:70, 50:70] = OCC  # a closed box inside the room, never seen inside
    d[53:67, 53:67] = UNK
    counts = enclosed_counts(grid(d), EnclosedParams())
    assert counts[0] == 1  # unknown as occupied: only the room
    assert max(counts.values()) == 2 == count_enclosed_areas(grid(d))


def test_regions_open_to_the_map_edge_are_not_enclosed() -> None:
    d = np.full((40, 60), FREE, np.int8)
    d[:, 30] = OCC  # two free halves, each reaching the grid edge
    assert count_enclosed_areas(grid(d)) == 0
    d[10:20, 40:50] = OCC
    d[12:18, 42:48] = FREE  # a closed box in the right half
    assert count_enclosed_areas(grid(d)) == 1


def test_specks_below_min_area_are_ignored() -> None:
    d = row_of_rooms(1)
    d[10:13, 10:15] = OCC
    d[11, 11:13] = FREE  # a 2-cell free pocket inside an obstacle
    assert count_enclosed_areas(grid(d)) == 1
    assert count_enclosed_areas(grid(d), {"min_area": 1}) == 2


def test_all_unknown_and_all_free_maps() -> None:
    notes: list[str] = []
    assert count_enclosed_areas(grid(np.full((50, 50), UNK)), notes=notes) == 0
    assert notes == ["enclosed_areas: the map has no known cell: reported 0"]
    notes = []
    assert count_enclosed_areas(grid(np.zeros((50, 50))), notes=notes) == 0
    assert "every cell is free" in notes[0]
    result = compute_map_metrics(grid(np.full((50, 50), UNK)))
    assert (result["occupied_proportion"], result["corners"], result["enclosed_areas"]) == (
        0.0,
        0,
        0,
    )
    assert result["occupied_proportion_all_cells"] == 0.0
    assert [n.split(":")[0] for n in result["notes"]] == [
        "occupied_proportion",  # no known cell
        "occupied_proportion_all_cells",  # one value everywhere
        "corners",
        "enclosed_areas",
    ]


def test_otsu_matches_opencv() -> None:
    rng = np.random.default_rng(3)
    for trial in range(200):
        if trial % 2:
            img = rng.integers(0, 256, (40, 50)).astype(np.uint8)
        else:
            img = rng.choice(rng.integers(0, 256, rng.integers(1, 5)), (40, 50)).astype(np.uint8)
        t_cv, _ = cv2.threshold(img, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        t = otsu_thresholds(np.bincount(img.ravel(), minlength=256))[0]
        np.testing.assert_array_equal(img > t, img > t_cv)


def test_sweep_equals_findcontours_at_every_unknown_level() -> None:
    """The incremental sweep against the literal method: Otsu + Suzuki-Abe holes per level."""
    rng = np.random.default_rng(5)
    values = np.array([UNK, FREE, OCC, 10, 30, 50, 70, 90])
    for _ in range(40):
        h, w = rng.integers(8, 50, size=2)
        d = rng.choice(values, size=(h, w), p=rng.dirichlet(np.ones(values.size)))
        d = d.astype(np.int8)
        fast = enclosed_counts(grid(d), EnclosedParams(min_area=1))
        grey = np.where(d < 0, 0, GREY_OF_PERCENT[np.clip(d, 0, 100)]).astype(np.uint8)
        literal = []
        for u in unknown_levels(256):
            img = np.where(d < 0, u, grey).astype(np.uint8)
            _, binary = cv2.threshold(img, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
            literal.append(count_holes((binary == 0).astype(np.uint8)))
            if u in fast:
                assert fast[u] == literal[-1]
        assert max(fast.values()) == max(literal)


# ---- the paper's failure: a room mapped twice with a small rotation -----------------


@pytest.mark.parametrize("angle", [3, 4, 5])
def test_doubled_rotated_map_scores_worse_on_all_three(angle: float) -> None:
    clean = compute_map_metrics(grid(office()))
    doubled = compute_map_metrics(grid(overlay(office(), angle)))
    assert doubled["occupied_proportion"] > 1.5 * clean["occupied_proportion"]
    assert doubled["corners"] > 2 * clean["corners"]
    assert doubled["enclosed_areas"] > clean["enclosed_areas"]


# ---- parameters ----------------------------------------------------------------------


def test_parameters_are_reported_and_validated() -> None:
    result = compute_map_metrics(
        grid(office()),
        {"corners": {"gaussian_sigma": 1.5}, "enclosed_areas": {"unknown_steps": 16}},
    )
    assert result["parameters"]["corners"]["gaussian_sigma"] == 1.5
    assert result["parameters"]["corners"]["harris_k"] == 0.04
    assert result["parameters"]["enclosed_areas"] == {"unknown_steps": 16, "min_area": 3}
    assert result["parameters"]["occupied_proportion"] == {
        "unknown_as": 0.0,
        "include_unknown": False,
    }
    assert result["notes"] == []
    with pytest.raises(ConfigError, match="sharpness"):
        compute_map_metrics(grid(office()), {"sharpness": {}})
    with pytest.raises(ConfigError, match="corners.sigma"):
        compute_map_metrics(grid(office()), {"corners": {"sigma": 2}})
    with pytest.raises(ConfigError, match="enclosed_areas.min_area"):
        compute_map_metrics(grid(office()), {"enclosed_areas": {"min_area": "big"}})
    with pytest.raises(ConfigError, match="unknown_as"):
        occupied_proportion(grid(office()), {"unknown_as": 2.0})


def test_enclosed_counts_of_a_map_with_no_known_cell_are_zero() -> None:
    """The per-level counts (not only count_enclosed_areas, which returns early) on an empty
    crop: every level 0, and both sweep paths agree."""
    grid = OccupancyGrid(np.full((5, 7), -1, dtype=np.int8), 0.05)
    params = EnclosedParams()
    for strip_rows in (None, 2):
        counts = enclosed_counts(grid, params, strip_rows=strip_rows)
        assert counts and set(counts.values()) == {0}
