"""The `perturb:` mapping of a sequence entry: perturbation type -> its parameters, checked.

Every parameter's default is its level 0 (no effect); a type whose parameters are all at level 0
is inactive and costs nothing, so `perturb: {}` and absent `perturb:` play the same bytes.
Errors are one line naming the key path, with a "did you mean" for unknown names.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from slam_bench.errors import ConfigError

Check = Callable[[float], str | None]


def _at_least(lo: float) -> Check:
    return lambda v: None if v >= lo else f"must be >= {lo:g}"


def _within(lo: float, hi: float) -> Check:
    return lambda v: None if lo <= v <= hi else f"must be within [{lo:g}, {hi:g}]"


def _above(lo: float) -> Check:
    return lambda v: None if v > lo else f"must be > {lo:g}"


def _any(_v: float) -> str | None:
    return None


# type -> parameter -> (level-0 value, check, is integer). Units in docs/perturbations.md.
PARAMS: dict[str, dict[str, tuple[float, Check, bool]]] = {
    "range_noise": {"sigma": (0.0, _at_least(0), False), "relative": (0.0, _at_least(0), False)},
    "beam_dropout": {"fraction": (0.0, _within(0, 1), False)},
    "sector_dropout": {
        "sectors": (0, _at_least(0), True),
        "width_deg": (0.0, _within(0, 360), False),
    },
    "fov_crop": {"fov_deg": (360.0, _within(1e-9, 360), False)},
    "max_range": {"range_m": (math.inf, _above(0), False)},
    "spurious_returns": {"fraction": (0.0, _within(0, 1), False)},
    "mount_error": {
        "dx": (0.0, _any, False),
        "dy": (0.0, _any, False),
        "dyaw_deg": (0.0, _any, False),
    },
    "odometry": {
        "sigma_per_metre": (0.0, _at_least(0), False),
        "sigma_per_radian": (0.0, _at_least(0), False),
        "scale": (0.0, _above(-1), False),
        "yaw_drift_deg_per_min": (0.0, _any, False),
    },
    "scan_drop": {"fraction": (0.0, _within(0, 1), False)},
    "scan_jitter": {"sigma_s": (0.0, _at_least(0), False)},
    "scan_latency": {"seconds": (0.0, _any, False)},
}


def _hint(word: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


@dataclass(frozen=True)
class PerturbSpec:
    """The active perturbations only: type -> parameter -> value (every parameter filled in)."""

    active: dict[str, dict[str, float]]

    def __bool__(self) -> bool:
        return bool(self.active)

    def get(self, kind: str) -> dict[str, float] | None:
        return self.active.get(kind)

    def canonical(self) -> dict[str, dict[str, float]]:
        """Sorted plain form for run.json and the config hash (empty when level 0)."""
        return {k: dict(sorted(v.items())) for k, v in sorted(self.active.items())}


NONE = PerturbSpec({})


def _value(where: str, raw: Any, default: float, check: Check, integer: bool) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise ConfigError(f"{where}: expected a number, got {raw!r}")
    v = float(raw)
    if integer and v != int(v):
        raise ConfigError(f"{where}: expected an integer, got {raw!r}")
    if math.isnan(v) or (math.isinf(v) and not math.isinf(default)):
        raise ConfigError(f"{where}: must be finite, got {raw!r}")
    problem = check(v)
    if problem:
        raise ConfigError(f"{where}: {problem}, got {raw!r}")
    return int(v) if integer else v


def parse(raw: Mapping[str, Any] | None, where: str = "perturb") -> PerturbSpec:
    """Check a `perturb:` mapping; `where` is the key path its errors name."""
    if raw is None:
        return NONE
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"{where}: expected a mapping of perturbation type to parameters, got {raw!r}"
        )
    active: dict[str, dict[str, float]] = {}
    for kind, params in raw.items():
        if kind not in PARAMS:
            raise ConfigError(
                f"{where}: unknown perturbation {kind!r}{_hint(str(kind), list(PARAMS))}"
            )
        known = PARAMS[kind]
        if params is None:
            params = {}
        if not isinstance(params, Mapping):
            raise ConfigError(f"{where}.{kind}: expected a mapping of parameters, got {params!r}")
        for key in params:
            if key not in known:
                raise ConfigError(
                    f"{where}.{kind}: unknown parameter {key!r}{_hint(str(key), list(known))}"
                )
        values = {
            key: _value(f"{where}.{kind}.{key}", params.get(key, d), d, chk, integer)
            for key, (d, chk, integer) in known.items()
        }
        if any(values[key] != d for key, (d, _c, _i) in known.items()):
            active[kind] = values
    return PerturbSpec(active)
