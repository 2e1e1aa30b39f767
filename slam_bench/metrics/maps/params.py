"""Parameters of the three map metrics, each with a documented default.

Lengths and areas are in cells (not metres): the paper compares algorithms on one sequence at
one map resolution, and a cell is what the image operators see. The defaults were chosen on maps
whose answer is known by construction (test/metrics/test_map_metrics.py): a clean rectangular
room of any size and rotation gives 4 corners, an L-shaped room 6, isolated 1-3 cell specks are
ignored.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, TypeVar

from slam_bench.errors import ConfigError
from slam_bench.protocol import MAP_METRICS


@dataclass(frozen=True)
class OccupiedParams:
    """Proportion of occupied cells (docs/metrics.md §2.1)."""

    # Known cells only by default: the unknown cells around a map are canvas, sized by each SLAM
    # its own way, and counting them would rank the canvases (docs/metrics.md §2.1). The
    # paper's reading, every cell of the image with unknown as free (white), is reported beside
    # it as occupied_proportion_all_cells, with unknown cells as `unknown_as` (0.5 would put
    # them above the mean of a mostly free map and count them occupied). include_unknown True
    # makes the headline that reading too.
    unknown_as: float = 0.0
    include_unknown: bool = False


@dataclass(frozen=True)
class CornerParams:
    """Number of corners (docs/metrics.md §2.2)."""

    gaussian_sigma: float = 1.0  # cells; the Gaussian of the Laplacian-of-Gaussian
    laplacian_ksize: int = 3  # aperture of cv2.Laplacian (odd)
    # |LoG| is divided by the response of a sharp free/occupied step edge, so 1.0 = a clean wall
    # boundary whatever sigma is; cells below this fraction are not structure.
    structure_threshold: float = 0.2
    # 8-connected structure groups smaller than this (cells) are small obstacles or noise and
    # are removed. A 3x3 speck's |LoG| blob is about 60 cells, a 4x4 one about 110.
    min_component_area: int = 100
    harris_block_size: int = 3  # cv2.cornerHarris blockSize
    harris_ksize: int = 3  # cv2.cornerHarris Sobel aperture (odd)
    harris_k: float = 0.04  # cv2.cornerHarris k
    # A corner is where the Harris response exceeds this fraction of the response at a clean
    # right-angle corner of a free/occupied boundary (computed with the same parameters).
    harris_threshold: float = 0.1
    # Corner-like pixels up to about this far apart (cells) are one corner, counted once (they
    # are joined by dilation with a disk of diameter merge_distance + 1). So the corners of
    # two rooms on either side of a wall thinner than this count as one wall junction.
    merge_distance: int = 6


@dataclass(frozen=True)
class EnclosedParams:
    """Number of enclosed areas (docs/metrics.md §2.3)."""

    # Grey levels tried for unknown cells, evenly from 0 (occupied, black) to 255 (free,
    # white); 256 = every level. Only levels that change the Otsu binarisation cost time.
    unknown_steps: int = 256
    # Closed free regions of fewer cells than this are specks (a missed beam, a gap between
    # two wall pixels), not areas: 3 ignores 1- and 2-cell regions.
    min_area: int = 3


P = TypeVar("P", OccupiedParams, CornerParams, EnclosedParams)

# Keyed by the protocol's metric names, in their order (a rename there breaks here at import).
SECTIONS: dict[str, type] = dict(
    zip(MAP_METRICS, (OccupiedParams, CornerParams, EnclosedParams), strict=True)
)


def build(cls: type[P], values: Mapping[str, Any] | None, where: str) -> P:
    """A parameter dataclass from a user mapping; unknown keys and wrong types -> ConfigError."""
    if values is not None and not isinstance(values, Mapping):
        raise ConfigError(f"{where}: parameters must be a mapping, got {values!r}")
    values = dict(values or {})
    known = {f.name: f for f in fields(cls)}
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key not in known:
            raise ConfigError(f"{where}.{key}: unknown parameter (known: {', '.join(known)})")
        default = getattr(cls(), key)
        out[key] = _coerce(value, type(default), f"{where}.{key}")
    params = cls(**out)
    _check(params, where)
    return params


def resolve(cls: type[P], params: P | Mapping[str, Any] | None, where: str) -> P:
    """Accept a dataclass instance, a mapping of overrides, or None (defaults)."""
    if params is None or isinstance(params, Mapping):
        return build(cls, params, where)
    if isinstance(params, cls):
        return params
    raise ConfigError(f"{where}: parameters must be a mapping, got {params!r}")


def _coerce(value: Any, kind: type, where: str) -> Any:
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    if not math.isfinite(value):  # no threshold, sigma or size means anything as NaN/inf
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    if kind is int:
        if float(value) != int(value):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return int(value)
    return float(value)


def _check(p: Any, where: str) -> None:
    bad: list[str] = []
    if isinstance(p, OccupiedParams):
        if not 0.0 <= p.unknown_as <= 1.0:
            bad.append("unknown_as must be in [0, 1]")
    elif isinstance(p, CornerParams):
        if p.gaussian_sigma <= 0:
            bad.append("gaussian_sigma must be > 0")
        if p.laplacian_ksize not in (1, 3, 5, 7):
            bad.append("laplacian_ksize must be 1, 3, 5 or 7")
        if p.harris_ksize not in (1, 3, 5, 7):
            bad.append("harris_ksize must be 1, 3, 5 or 7")
        if p.harris_block_size < 1:
            bad.append("harris_block_size must be >= 1")
        if p.structure_threshold < 0 or p.harris_threshold <= 0:
            bad.append("structure_threshold must be >= 0 and harris_threshold > 0")
        if p.min_component_area < 0 or p.merge_distance < 0:
            bad.append("min_component_area and merge_distance must be >= 0")
    elif isinstance(p, EnclosedParams):
        if not 2 <= p.unknown_steps <= 256:
            bad.append("unknown_steps must be in 2..256")
        if p.min_area < 1:
            bad.append("min_area must be >= 1")
    if bad:
        raise ConfigError(f"{where}: {'; '.join(bad)}")


def as_dict(params: Any) -> dict[str, Any]:
    """The parameters as written next to a result."""
    return asdict(params)
