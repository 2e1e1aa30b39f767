"""Map files <-> OccupancyGrid, in map_server (ROS nav2) conventions.

Loading follows nav2's map_io: a pixel's shade s = value / maxval (colour: channel mean),
occ = s if negate else 1 - s;
  trinary: occ > occupied_thresh -> 100, occ < free_thresh -> 0, else unknown (-1);
  scale:   alpha < 1 -> unknown, occ > occupied_thresh -> 100, occ < free_thresh -> 0,
           else rint(100 * (occ - free_thresh) / (occupied_thresh - free_thresh));
  raw:     the pixel value itself, values above 100 -> unknown.
A PGM has no alpha channel, so a scale-mode PGM cannot say "unknown" the map_server way. The
files written here add `unknown_value: 205` to the YAML, and `load_map` honours that key: pixels
of exactly that value are unknown (map_server ignores the key and reads them as about free).
Images have the highest y in their top row; OccupancyGrid row 0 is the lowest y (rows flipped).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, TypeGuard

import cv2
import numpy as np
import yaml

from slam_bench.core.input_files import check_input
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import InputError
from slam_bench.metrics.maps.pgm import encode_pgm, read_pgm
from slam_bench.metrics.maps.render import flipped_lut
from slam_bench.results.atomic import write_bytes, write_text

OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196
UNKNOWN_PIXEL = 205  # map_saver's grey for unknown
FREE_PIXEL = 254
OCCUPIED_PIXEL = 0
DEFAULT_RESOLUTION = 0.05  # m/cell for a bare image, which carries none
MODES = ("trinary", "scale", "raw")
IMAGE_FORMATS = ("pgm", "png")
PNG_LEVEL = 1
_SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def load_map(
    path: str | Path, *, unknown_value: int = UNKNOWN_PIXEL, resolution: float = DEFAULT_RESOLUTION
) -> OccupancyGrid:
    """Read a map_server YAML (and its image) or a bare PGM/PNG.

    A bare image is read as continuous grey (occupancy = 1 - shade, negate 0) with pixels equal
    to `unknown_value` unknown, at `resolution` m/cell and origin (0, 0, 0).
    """
    path = check_input(path, "map file")  # a FIFO would block the read
    if path.suffix.lower() in (".yaml", ".yml"):
        return _load_yaml(path)
    img, maxval, _ = _read_image(path)  # a bare image: no alpha semantics
    if img.ndim != 2:
        img = img.mean(axis=2).round().astype(img.dtype)
    data = _grey_to_occupancy(img, maxval, unknown_value)
    return OccupancyGrid(data=_flip_rows(data), resolution=float(resolution))


def _load_yaml(path: Path) -> OccupancyGrid:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read map YAML ({' '.join(str(exc).split())})") from None
    meta = load_yaml(text, str(path), InputError)
    if not isinstance(meta, dict):
        raise InputError(f"{path}: map YAML must be a mapping with keys image, resolution, origin")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise InputError(f"{path}: map YAML lacks the required key '{key}'")
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise InputError(f"{path}: 'image' must be a file name")
    res = _number(meta, "resolution", path)
    if not res > 0:
        raise InputError(f"{path}: 'resolution' must be positive, got {res}")
    origin = meta["origin"]
    if (
        not isinstance(origin, (list, tuple))
        or len(origin) not in (2, 3)
        or not all(_is_number(v) for v in origin)
    ):
        raise InputError(f"{path}: 'origin' must be [x, y, yaw], got {origin!r}")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InputError(f"{path}: 'negate' must be 0 or 1, got {negate!r}")
    occ_th = _number(meta, "occupied_thresh", path, OCCUPIED_THRESH)
    free_th = _number(meta, "free_thresh", path, FREE_THRESH)
    if not 0.0 <= free_th <= occ_th <= 1.0:
        raise InputError(
            f"{path}: thresholds must satisfy 0 <= free_thresh <= occupied_thresh"
            f" <= 1, got {free_th} and {occ_th}"
        )
    mode = meta.get("mode", "trinary")
    if mode not in MODES:
        raise InputError(f"{path}: 'mode' must be one of {', '.join(MODES)}, got {mode!r}")
    unknown_value = meta.get("unknown_value")
    if unknown_value is not None and not (
        isinstance(unknown_value, int) and 0 <= unknown_value <= 65535
    ):
        raise InputError(f"{path}: 'unknown_value' must be a pixel value, got {unknown_value!r}")
    stamp = _number(meta, "stamp", path, 0.0)

    image_path = Path(meta["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    try:
        check_input(image_path, "map image")
    except InputError as exc:
        raise InputError(f"{path}: image '{meta['image']}': {exc}") from None
    img, maxval, alpha = _read_image(image_path)
    if img.ndim == 3:
        img = img.mean(axis=2)
    data = _apply_mode(img, maxval, alpha, mode, bool(negate), occ_th, free_th, unknown_value)
    yaw = float(origin[2]) if len(origin) == 3 else 0.0
    return OccupancyGrid(
        data=_flip_rows(data),
        resolution=res,
        origin_x=float(origin[0]),
        origin_y=float(origin[1]),
        origin_yaw=yaw,
        stamp=stamp,
    )


def _is_number(v: Any) -> TypeGuard[float]:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _number(meta: dict, key: str, path: Path, default: float | None = None) -> float:
    value = meta.get(key, default)
    if value is None or not _is_number(value):
        raise InputError(f"{path}: '{key}' must be a finite number, got {value!r}")
    return float(value)


def _read_image(path: Path) -> tuple[np.ndarray, int, np.ndarray | None]:
    """(grey or colour image, maxval, alpha in [0, 1] or None)."""
    if path.suffix.lower() == ".pgm":
        grey, grey_max = read_pgm(path)
        return grey, grey_max, None
    read = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if read is None:
        raise InputError(f"{path}: not a readable image")
    img: np.ndarray = read
    maxval = 65535 if img.dtype == np.uint16 else 255
    if img.dtype not in (np.uint8, np.uint16):
        raise InputError(f"{path}: unsupported image depth {img.dtype}")
    alpha = None
    if img.ndim == 3 and img.shape[2] == 4:
        alpha = img[:, :, 3].astype(np.float32) / maxval
        img = img[:, :, :3]
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    return img, maxval, alpha


def _flip_rows(data: np.ndarray) -> np.ndarray:
    """Image row order (top = highest y) to grid row order, as a new contiguous array."""
    if data.dtype.itemsize == 1 and data.ndim == 2 and data.size:
        return cv2.flip(data, 0)  # the same rows as data[::-1], copied faster
    return np.ascontiguousarray(data[::-1])


def _look_up(lut: np.ndarray, img: np.ndarray) -> np.ndarray:
    """lut[img] for an integer image; one cv2.LUT pass for 8-bit images (lut padded to 256
    entries: read_pgm has already refused pixels above maxval)."""
    if img.dtype == np.uint8 and img.ndim == 2 and img.size and lut.dtype.itemsize == 1:
        full = np.zeros(256, dtype=lut.dtype)
        full[: len(lut)] = lut[:256]
        return cv2.LUT(img, full)
    return lut[img]


def _grey_to_occupancy(img: np.ndarray, maxval: int, unknown_value: int) -> np.ndarray:
    """Continuous grey: occupancy percent = rint(100 * (1 - v / maxval)), unknown_value -> -1."""
    levels = np.arange(maxval + 1, dtype=np.float64)
    lut = np.rint(100.0 * (1.0 - levels / maxval)).astype(np.int8)
    if 0 <= unknown_value <= maxval:
        lut[unknown_value] = -1
    return _look_up(lut, img)


def _apply_mode(
    img: np.ndarray,
    maxval: int,
    alpha: np.ndarray | None,
    mode: str,
    negate: bool,
    occ_th: float,
    free_th: float,
    unknown_value: int | None,
) -> np.ndarray:
    integral = img.dtype.kind in "ui"
    if integral:  # one look-up table per level: fast and exact for 8/16-bit images
        shade = np.arange(maxval + 1, dtype=np.float64) / maxval
        raw = np.arange(maxval + 1)
    else:  # channel mean of a colour image
        shade = img.astype(np.float64) / maxval
        raw = np.rint(img).astype(np.int64)
    occ = shade if negate else 1.0 - shade
    if mode == "raw":
        out = np.where(raw <= 100, raw, -1).astype(np.int8)
    else:
        out = np.full(occ.shape, -1, dtype=np.int8)
        if mode == "scale" and occ_th > free_th:
            mid = np.rint(100.0 * (occ - free_th) / (occ_th - free_th))
            out = np.clip(mid, 0, 100).astype(np.int8)
        out[occ > occ_th] = 100
        out[occ < free_th] = 0
        if mode == "scale" and unknown_value is not None and integral:
            if unknown_value <= maxval:
                out[unknown_value] = -1
    data = _look_up(out, img) if integral else out
    if mode == "scale" and alpha is not None:
        data = data.copy()
        data[alpha < 1.0] = -1
    return data


def _encode_lut(mode: str) -> np.ndarray:
    """Pixel value for each int8 cell value (indexed by its uint8 view)."""
    lut = np.full(256, UNKNOWN_PIXEL, dtype=np.uint8)  # -1 and out-of-range values
    v = np.arange(101)
    if mode == "trinary":  # nav2 map_saver: <= free_thresh% free, >= occupied_thresh% occupied
        px = np.full(101, UNKNOWN_PIXEL)
        px[v <= round(FREE_THRESH * 100)] = FREE_PIXEL
        px[v >= round(OCCUPIED_THRESH * 100)] = OCCUPIED_PIXEL
    else:  # invert the scale-mode loader exactly; 0 and 100 sit outside the band
        occ = FREE_THRESH + v / 100.0 * (OCCUPIED_THRESH - FREE_THRESH)
        px = np.rint(255.0 * (1.0 - occ))
        px[0], px[100] = FREE_PIXEL, OCCUPIED_PIXEL
    lut[:101] = px
    return lut


_LUTS = {m: _encode_lut(m) for m in ("trinary", "scale")}


def write_map(
    grid: OccupancyGrid,
    yaml_path: str | Path,
    *,
    mode: str = "trinary",
    extra: dict | None = None,
    image_format: str = "pgm",
    durable: bool = True,
) -> list[Path]:
    """Write <name>.pgm (or .png) and <name>.yaml (map_server format), each atomically, image
    first; returns both paths (image, YAML). durable=False skips the fsyncs (atomic.write_bytes):
    for a run's intermediate maps, written every few seconds while the SLAM waits.

    trinary loses the probabilities between free_thresh and occupied_thresh (they become
    unknown, as map_saver does); scale keeps every value 0..100 and unknown exactly. The PNG is
    8-bit grey with the very pixel values the PGM would have (lossless, deflate-compressed:
    an occupancy grid is mostly runs of three values, so it shrinks 20-100x); map_server and
    `load_map` read either.
    """
    if mode not in _LUTS:
        raise ValueError(f"write_map: mode must be 'trinary' or 'scale', got {mode!r}")
    if image_format not in IMAGE_FORMATS:
        raise ValueError(f"write_map: image_format must be 'pgm' or 'png', got {image_format!r}")
    yaml_path = Path(yaml_path)
    data = np.asarray(grid.data)
    if data.ndim != 2 or data.dtype != np.int8:
        raise ValueError(f"write_map: grid.data must be a 2-D int8 array, got {data.dtype}")
    image_path = yaml_path.with_suffix(f".{image_format}")
    img = flipped_lut(data, _LUTS[mode])
    write_bytes(
        image_path, encode_pgm(img) if image_format == "pgm" else encode_png(img), durable=durable
    )
    meta: dict[str, Any] = {
        "image": image_path.name,
        "mode": mode,
        "resolution": float(grid.resolution),
        "origin": [float(grid.origin_x), float(grid.origin_y), float(grid.origin_yaw)],
        "negate": 0,
        "occupied_thresh": OCCUPIED_THRESH,
        "free_thresh": FREE_THRESH,
    }
    if mode == "scale":
        meta["unknown_value"] = UNKNOWN_PIXEL
    meta["stamp"] = float(grid.stamp)
    for key, value in (extra or {}).items():
        if key in meta and key != "stamp":
            raise ValueError(f"write_map: extra key '{key}' would overwrite a map_server key")
        meta[str(key)] = value.item() if isinstance(value, np.generic) else value
    # libyaml's emitter where PyYAML has it (the same text, ~4x less CPU than the Python one)
    write_text(
        yaml_path,
        yaml.dump(meta, Dumper=_SAFE_DUMPER, sort_keys=False, default_flow_style=None),
        durable=durable,
    )
    return [image_path, yaml_path]


def encode_png(img: np.ndarray) -> bytes:
    """8-bit greyscale PNG of a 2-D uint8 image (lossless). Compression level 1, the RLE
    strategy and no row filter: an occupancy grid is long runs of a few values, which RLE
    deflate packs smaller than the default strategy does at level 1, 3 or 6 in the same time;
    and libpng's adaptive filter choice (OpenCV's default) tries five filters on every row,
    which on the maps a SLAM publishes cost 4x the CPU for files as large or larger (the large
    floor run's maps/, 400 x 2,735 to 4,871 x 4,008: 3-58 ms against 12-228 ms, 241 kB against
    265 kB for the largest). A clean binary plan (rows that repeat) would pack ~4x smaller
    with the filters, but maps/ holds what a SLAM published, not plans."""
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ValueError("encode_png needs a 2-D uint8 array")
    ok, buf = cv2.imencode(
        ".png",
        img,
        [
            cv2.IMWRITE_PNG_COMPRESSION,
            PNG_LEVEL,
            cv2.IMWRITE_PNG_STRATEGY,
            cv2.IMWRITE_PNG_STRATEGY_RLE,
            cv2.IMWRITE_PNG_FILTER,
            cv2.IMWRITE_PNG_FILTER_NONE,
        ],
    )
    if not ok:
        raise ValueError("encode_png: OpenCV could not encode the image")
    return buf.tobytes()
