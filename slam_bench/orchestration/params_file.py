"""The ROS 2 parameters file a SLAM under test is started with (`--params-file`).

Layout `/**: {ros__parameters: {...}}` so it applies to whatever node names the executable
creates; `use_sim_time: true` always (the player drives /clock). Values must be ROS parameter
types: bool, int, float, str, a homogeneous list of one of them, or a dict (a parameter
namespace). Lists of numbers mixing int and float are written as floats, because ROS rejects
a double-array parameter given as integers. An integer outside int64 (ROS's integer type) is
refused: rclpy would hand it on as a double, silently rounded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from slam_bench.errors import ConfigError
from slam_bench.results.atomic import write_text

INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1


def _int64(name: str, value: int) -> int:
    if not INT64_MIN <= value <= INT64_MAX:
        raise ConfigError(
            f"parameter {name}: integer {value} is outside int64, the range of a ROS integer"
        )
    return value


def _check(name: str, value: Any) -> Any:
    if isinstance(value, bool) or isinstance(value, (float, str)):
        return value
    if isinstance(value, int):
        return _int64(name, value)
    if isinstance(value, dict):
        return {str(k): _check(f"{name}.{k}", v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        items = list(value)
        if not items:
            raise ConfigError(f"parameter {name}: an empty list has no ROS parameter type")
        if all(isinstance(v, bool) for v in items) or all(isinstance(v, str) for v in items):
            return items
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            if all(isinstance(v, int) for v in items):
                return [_int64(f"{name}[{i}]", v) for i, v in enumerate(items)]
            return [float(v) for v in items]
        raise ConfigError(
            f"parameter {name}: list mixes types {sorted({type(v).__name__ for v in items})}"
        )
    raise ConfigError(f"parameter {name}: {type(value).__name__} is not a ROS parameter type")


def check_parameters(parameters: dict[str, Any]) -> dict[str, Any]:
    """The parameters as ROS takes them; ConfigError naming the first one it cannot take."""
    return {str(k): _check(str(k), v) for k, v in parameters.items()}


def params_document(parameters: dict[str, Any]) -> dict[str, Any]:
    checked = check_parameters(parameters)
    checked["use_sim_time"] = True
    return {"/**": {"ros__parameters": checked}}


def write_params_file(path: Path, parameters: dict[str, Any]) -> Path:
    """Write the parameters file atomically; ConfigError on a value ROS cannot take."""
    text = yaml.safe_dump(params_document(parameters), sort_keys=False, default_flow_style=False)
    write_text(Path(path), text)
    return Path(path)
