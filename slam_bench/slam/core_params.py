"""Parameter models shared by the built-in cores: each core's parameters are a pydantic model
(a subclass of CoreParams) whose fields are the original's defaults, so a value is checked and
converted once, when the core is made, and read as a typed attribute from then on; an unknown
key (a typo in a parameters file) is a one-line ConfigError naming it, never a silent default.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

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


class CoreParams(BaseModel):
    """What every core has: where the laser sits on the base."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)

    laser_pose: Pose2D = Pose2D(0.0, 0.0, 0.0)  # base -> laser [x, y, yaw]

    @field_validator("laser_pose", mode="before")
    @classmethod
    def _laser_pose(cls, value: Any) -> Pose2D:
        return as_pose2d(value)


P = TypeVar("P", bound=CoreParams)


def build_params(
    model: type[P], name: str, params: Mapping[str, Any] | None, kwargs: Mapping[str, Any]
) -> P:
    """The model from params <- kwargs over its defaults; ConfigError naming the SLAM and the
    key for an unknown key (with the nearest known one) or a value of the wrong type."""
    merged = {**(params or {}), **kwargs}
    for key in merged:
        if key not in model.model_fields:
            near = difflib.get_close_matches(key, list(model.model_fields), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ConfigError(f"{name}: unknown parameter {key!r}{hint}")
    try:
        return model(**merged)
    except ConfigError as e:  # a field's own check (laser_pose)
        raise ConfigError(f"{name}: {e}") from None
    except ValidationError as e:
        first = e.errors()[0]
        key = ".".join(str(part) for part in first["loc"])
        raise ConfigError(
            f"{name}: parameter {key}: {first['msg']}, got {first.get('input')!r}"
        ) from None


def defaults_of(model: type[CoreParams]) -> dict[str, Any]:
    """The defaults as a ROS parameters file states them (laser_pose as [x, y, yaw])."""
    out: dict[str, Any] = {}
    for key, field in model.model_fields.items():
        value = field.default
        out[key] = [value.x, value.y, value.yaw] if isinstance(value, Pose2D) else value
    return out
