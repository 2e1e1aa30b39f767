"""map_evolution.gif built as the run goes: frames made once per chosen update, thinned on an
even stride to at most max_frames (the final map last), on one canvas of what all knew."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.nodes.map_evolution import MapEvolution, known_extent


def _grid(k: int) -> OccupancyGrid:
    """A map that grows to the east: k + 20 columns, its last column occupied."""
    data = np.full((30, 60 + 4 * k), -1, dtype=np.int8)
    data[5:25, : 20 + k] = 0
    data[5:25, 19 + k] = 100
    return OccupancyGrid(data=data, resolution=0.05, origin_x=-1.0, origin_y=2.0, stamp=k)


def test_frames_stay_few_and_even_and_the_gif_holds_the_final_map(tmp_path: Path) -> None:
    evo = MapEvolution(max_px=120, max_frames=10, frame_ms=50)
    for k in range(100):
        evo.add(k, _grid(k))
        assert len(evo.frames) <= 9 and 0 in evo.frames
        assert all(i % evo.stride == 0 for i in evo.frames)
        assert all(max(f.small.shape) <= 120 for f in evo.frames.values())
    assert sorted(evo.frames) == list(range(0, 100, evo.stride)) and evo.stride == 16
    assert evo.write(tmp_path / "evo.gif", _grid(99), 99)
    with Image.open(tmp_path / "evo.gif") as gif:
        assert getattr(gif, "n_frames", 1) == len(evo.frames) + 1 and max(gif.size) <= 120
        # the canvas is what the maps knew (119 x 20 cells), one pixel per cell (never upscaled)
        assert gif.size == (119, 20)
        gif.seek(getattr(gif, "n_frames", 1) - 1)
        last = np.array(gif.convert("L"))
    assert last.min() < 60  # the final map's wall is drawn


def test_nothing_known_writes_no_gif(tmp_path: Path) -> None:
    evo = MapEvolution(max_px=100, max_frames=5, frame_ms=50)
    empty = OccupancyGrid(data=np.full((4, 4), -1, dtype=np.int8), resolution=0.1)
    evo.add(0, empty)
    assert known_extent(empty) is None
    assert not evo.write(tmp_path / "none.gif", empty, 0) and not (tmp_path / "none.gif").exists()
