"""Map files: map_server YAML + PGM and PNG round trips, bare grey PGMs, corrupt input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.errors import InputError
from slam_bench.metrics.maps import load_map, map_image, write_map
from slam_bench.metrics.maps.pgm import read_pgm


def _grid(values: np.ndarray) -> OccupancyGrid:
    return OccupancyGrid(
        data=values.astype(np.int8),
        resolution=0.05,
        origin_x=-3.5,
        origin_y=1.25,
        origin_yaw=0.1,
        stamp=12.5,
    )


def test_scale_round_trip_keeps_every_value_and_unknown(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    values = rng.integers(-1, 101, size=(37, 53))
    values.flat[:102] = np.arange(-1, 101)  # every value at least once
    grid = _grid(values)
    write_map(grid, tmp_path / "m.yaml", mode="scale", extra={"stamp": 12.5, "update": 3})
    back = load_map(tmp_path / "m.yaml")
    np.testing.assert_array_equal(back.data, grid.data)
    assert back.data.dtype == np.int8
    assert (back.resolution, back.origin_x, back.origin_y, back.origin_yaw, back.stamp) == (
        0.05,
        -3.5,
        1.25,
        0.1,
        12.5,
    )
    meta = yaml.safe_load((tmp_path / "m.yaml").read_text())
    assert meta["image"] == "m.pgm" and meta["mode"] == "scale" and meta["update"] == 3
    assert meta["negate"] == 0 and meta["occupied_thresh"] == 0.65
    assert meta["free_thresh"] == 0.196 and meta["origin"] == [-3.5, 1.25, 0.1]


@pytest.mark.parametrize("mode", ["scale", "trinary"])
def test_png_round_trip_is_lossless_and_map_server_shaped(tmp_path: Path, mode: str) -> None:
    """maps/ stores PNG: the very pixels the PGM would hold (8-bit grey), read back to the
    same grid, with the YAML keys map_server needs; much smaller than the PGM."""
    rng = np.random.default_rng(1)
    values = rng.integers(-1, 101, size=(300, 410))
    values[:, 200:] = -1  # a map is mostly unknown and free runs
    values[50:250, 20:180] = 0
    values.flat[:102] = np.arange(-1, 101)
    grid = _grid(values)
    pgm = write_map(grid, tmp_path / "p.yaml", mode=mode)
    png = write_map(grid, tmp_path / "n.yaml", mode=mode, extra={"index": 7}, image_format="png")
    assert [f.name for f in png] == ["n.png", "n.yaml"]
    assert [f.name for f in pgm] == ["p.pgm", "p.yaml"]
    pgm_pixels, _ = read_pgm(tmp_path / "p.pgm")
    png_pixels = cv2.imread(str(tmp_path / "n.png"), cv2.IMREAD_UNCHANGED)
    assert png_pixels is not None
    assert png_pixels.dtype == np.uint8 and png_pixels.ndim == 2  # 8-bit grey
    np.testing.assert_array_equal(png_pixels, pgm_pixels)
    np.testing.assert_array_equal(
        load_map(tmp_path / "n.yaml").data, load_map(tmp_path / "p.yaml").data
    )
    if mode == "scale":
        np.testing.assert_array_equal(load_map(tmp_path / "n.yaml").data, grid.data)
    meta = yaml.safe_load((tmp_path / "n.yaml").read_text())
    assert meta["image"] == "n.png" and meta["mode"] == mode and meta["index"] == 7
    assert meta["resolution"] == 0.05 and meta["origin"] == [-3.5, 1.25, 0.1]
    assert meta["negate"] == 0 and meta["occupied_thresh"] == 0.65
    assert meta["free_thresh"] == 0.196 and meta["stamp"] == 12.5
    assert (tmp_path / "n.png").stat().st_size < (tmp_path / "p.pgm").stat().st_size / 2


def test_write_map_refuses_an_unknown_image_format(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="image_format"):
        write_map(_grid(np.zeros((2, 2))), tmp_path / "x.yaml", image_format="jpg")
    assert not list(tmp_path.iterdir())


def test_trinary_round_trip_follows_map_saver(tmp_path: Path) -> None:
    values = np.array([[-1, 0, 20, 21], [64, 65, 100, 50]])
    write_map(_grid(values), tmp_path / "t.yaml")
    back = load_map(tmp_path / "t.yaml")
    # map_saver: <= 20 % free, >= 65 % occupied, between them unknown
    np.testing.assert_array_equal(back.data, [[-1, 0, 0, -1], [-1, 100, 100, -1]])
    raw = (tmp_path / "t.pgm").read_bytes()
    assert raw.startswith(b"P5\n4 2\n255\n")
    # image top row = highest y = grid row 1
    assert list(raw[-8:-4]) == [205, 0, 0, 205] and list(raw[-4:]) == [205, 254, 254, 205]


def test_rows_are_flipped_relative_to_the_image(tmp_path: Path) -> None:
    values = np.zeros((3, 2), dtype=np.int8)
    values[0, 0] = 100  # lowest y, lowest x: bottom-left pixel of the image
    img = map_image(_grid(values))
    assert img[2, 0] == 0 and img[0, 0] == 255
    write_map(_grid(values), tmp_path / "f.yaml", mode="scale")
    assert load_map(tmp_path / "f.yaml").data[0, 0] == 100


def test_bare_grey_pgm_with_mid_grey_unknown(tmp_path: Path) -> None:
    img = np.array([[255, 205, 0], [128, 254, 205]], dtype=np.uint8)
    (tmp_path / "g.pgm").write_bytes(b"P5\n# a comment\n3 2\n255\n" + img.tobytes())
    grid = load_map(tmp_path / "g.pgm")
    # continuous grey: occupancy = rint(100 * (1 - v/255)), 205 unknown; rows flipped
    np.testing.assert_array_equal(grid.data, [[50, 0, -1], [0, -1, 100]])
    other = load_map(tmp_path / "g.pgm", unknown_value=128, resolution=0.1)
    assert other.data[0, 0] == -1 and other.data[1, 1] == 20 and other.resolution == 0.1


def test_ascii_p2_and_16_bit(tmp_path: Path) -> None:
    (tmp_path / "a.pgm").write_text("P2\n2 1\n255\n0 255\n")
    np.testing.assert_array_equal(load_map(tmp_path / "a.pgm").data, [[100, 0]])
    img16 = np.array([[0, 65535]], dtype=">u2")
    (tmp_path / "b.pgm").write_bytes(b"P5 2 1 65535\n" + img16.tobytes())
    np.testing.assert_array_equal(load_map(tmp_path / "b.pgm").data, [[100, 0]])


def test_yaml_modes_negate_and_thresholds(tmp_path: Path) -> None:
    img = np.array([[0, 100, 200, 255]], dtype=np.uint8)
    (tmp_path / "i.pgm").write_bytes(b"P5\n4 1\n255\n" + img.tobytes())

    def load(**meta: object) -> list[int]:
        doc = {"image": "i.pgm", "resolution": 0.1, "origin": [0, 0, 0], **meta}
        (tmp_path / "i.yaml").write_text(yaml.safe_dump(doc))
        return load_map(tmp_path / "i.yaml").data[0].tolist()

    # occ = 1 - v/255 = 1, 0.608, 0.216, 0
    assert load() == [100, -1, -1, 0]
    assert load(mode="scale") == [100, 91, 4, 0]
    assert load(negate=1) == [0, -1, 100, 100]  # occ = v/255: 0, 0.39, 0.78, 1
    assert load(free_thresh=0.25, occupied_thresh=0.6) == [100, 100, 0, 0]
    assert load(mode="raw") == [0, 100, -1, -1]


def test_corrupt_and_missing_files_name_the_file(tmp_path: Path) -> None:
    cases = {
        "missing.yaml": None,
        "bad.yaml": "image: [unclosed\n",
        "nokey.yaml": "image: x.pgm\nresolution: 0.05\n",
        "noimg.yaml": "image: absent.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
        "badres.yaml": "image: x.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
        "badmode.yaml": "image: x.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n",
    }
    for name, text in cases.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        with pytest.raises(InputError, match=name):
            load_map(tmp_path / name)
    (tmp_path / "short.pgm").write_bytes(b"P5\n10 10\n255\n" + bytes(20))
    (tmp_path / "magic.pgm").write_bytes(b"P6\n1 1\n255\n\x00\x00\x00")
    (tmp_path / "head.pgm").write_bytes(b"P5\n10")
    for name in ("short.pgm", "magic.pgm", "head.pgm"):
        with pytest.raises(InputError, match=name):
            load_map(tmp_path / name)
    with pytest.raises(InputError, match="unreadable.png"):
        (tmp_path / "unreadable.png").write_bytes(b"not a png")
        load_map(tmp_path / "unreadable.png")


def test_map_image_shades() -> None:
    grid = _grid(np.array([[-1, 0, 50, 100]]))
    assert map_image(grid).tolist() == [[255, 255, 128, 0]]
    assert map_image(grid, unknown_white=False).tolist() == [[205, 255, 128, 0]]


def test_write_2000_squared_is_one_plain_pgm(tmp_path: Path) -> None:
    # Speed is a benchmark's business (bench_storage.py prints the recorder's map_write_s),
    # not a timed unit test's: on a loaded machine a 0.5 s limit failed for no fault of the code.
    rng = np.random.default_rng(1)
    grid = _grid(rng.integers(-1, 101, size=(2000, 2000)))
    write_map(grid, tmp_path / "big.yaml", extra={"stamp": 1.0})
    assert (tmp_path / "big.pgm").stat().st_size == 4_000_000 + len(b"P5\n2000 2000\n255\n")


def test_flipped_lut_is_the_lookup_of_the_flipped_rows_for_any_slice() -> None:
    """OpenCV's flip + LUT (render.flipped_lut, what write_map and map_image use) is exactly
    numpy's lut[data[::-1]] on a whole grid, a column/row slice (strided rows), one row, one
    column and an empty grid."""
    from slam_bench.metrics.maps.render import flipped_lut

    rng = np.random.default_rng(3)
    data = rng.integers(-128, 128, size=(61, 47)).astype(np.int8)
    lut = rng.integers(0, 256, size=256).astype(np.uint8)
    for part in (
        data,
        data[5:40, 3:30],
        data[::2, 1:],
        data[7:8],
        data[:, 9:10],
        data[:0],
        data[:, :0],
    ):
        got = flipped_lut(part, lut)
        assert got.dtype == np.uint8 and got.shape == part.shape
        np.testing.assert_array_equal(got, lut[part[::-1].view(np.uint8)])


def test_png_of_a_map_has_no_row_filter_and_reads_back(tmp_path: Path) -> None:
    """maps/ PNGs are written unfiltered (filter type 0 on every row: libpng's adaptive choice
    cost 4x the CPU on SLAM maps), and stay lossless."""
    import zlib

    values = np.full((40, 70), -1)
    values[5:30, 10:60] = 0
    values[5, 10:60] = 100
    values[20, 15:18] = 37
    grid = _grid(values)
    write_map(grid, tmp_path / "m.yaml", mode="scale", image_format="png")
    raw = (tmp_path / "m.png").read_bytes()
    chunks, at = [], 8
    while at < len(raw):  # PNG chunks: length, type, data, CRC
        length = int.from_bytes(raw[at : at + 4], "big")
        chunks.append((raw[at + 4 : at + 8], raw[at + 8 : at + 8 + length]))
        at += 12 + length
    pixels = zlib.decompress(b"".join(d for t, d in chunks if t == b"IDAT"))
    rows = [pixels[r * 71] for r in range(40)]  # each row: its filter byte, then 70 pixels
    assert rows == [0] * 40
    np.testing.assert_array_equal(load_map(tmp_path / "m.yaml").data, grid.data)
