"""Parameter handling shared by the built-in cores: defaults, kwargs or a ROS params dict,
and laser_pose in any of the forms a parameters file or a caller gives it."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from slam_bench.core.types import Pose2D
from slam_bench.errors import ConfigError


def as_pose2d(value: Any, name: str = "laser_pose") -> Pose2D:
    """Pose2D from a Pose2D, [x, y, yaw] or {"x", "y", "yaw"}."""
    if isinstance(value, Pose2D):
        return value
    if isinstance(value, Mapping):
        try:
            return Pose2D(float(value["x"]), float(value["y"]), float(value["yaw"]))
        except KeyError as e:
            raise ConfigError(f"{name}: missing key {e}") from None
    try:
        vals = [float(v) for v in value]
    except TypeError:
        raise ConfigError(f"{name}: expected [x, y, yaw], got {value!r}") from None
    if len(vals) != 3:
        raise ConfigError(f"{name}: expected [x, y, yaw], got {value!r}")
    return Pose2D(*vals)


def merge_params(
    name: str,
    defaults: Mapping[str, Any],
    params: Mapping[str, Any] | None,
    kwargs: Mapping[str, Any],
) -> dict[str, Any]:
    """defaults <- params <- kwargs; an unknown key is a ConfigError naming it (typos in a
    parameters file must not silently fall back to a default)."""
    merged = dict(defaults)
    for source in (params or {}, kwargs):
        for key, value in source.items():
            if key not in defaults:
                raise ConfigError(f"{name}: unknown parameter {key!r}")
            merged[key] = value
    merged["laser_pose"] = as_pose2d(merged["laser_pose"])
    return merged


def known_only(params: Mapping[str, Any], defaults: Mapping[str, Any]) -> dict[str, Any]:
    """The subset of a node's parameters that belong to the core (the node adds its own)."""
    return {k: v for k, v in params.items() if k in defaults}
