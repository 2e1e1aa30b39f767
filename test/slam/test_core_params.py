"""slam/core_params.py: a core's parameters are checked once, when the core is made, with a
one-line error naming the SLAM and the key."""

from __future__ import annotations

import pytest

from slam_bench.core.types import Pose2D
from slam_bench.errors import ConfigError
from slam_bench.slam.registry import BUILTINS, builtin


def _error(name: str, **params: object) -> str:
    with pytest.raises(ConfigError) as exc:
        builtin(name).make_core(params)
    message = str(exc.value)
    assert "\n" not in message and message.startswith(f"{name}: ")
    return message


def test_a_typo_names_the_nearest_key() -> None:
    assert "'sigma_xy'" in _error("tiny_slam", sigma_xz=0.1)
    assert "did you mean 'particles'" in _error("gmapping_slam", particle=10)


def test_a_value_of_the_wrong_type_names_the_key_and_the_value() -> None:
    message = _error("hector_slam", iterations_fine="five")
    assert "iterations_fine" in message and "'five'" in message
    assert "quality" in _error("tiny_slam", quality=20.5)  # an integer parameter


def test_values_are_converted_once_to_the_field_types() -> None:
    core = builtin("tiny_slam").make_core({"sigma_xy": 1, "laser_pose": [0.1, 0, 0]})
    params = vars(core)["params"]
    assert type(params.sigma_xy) is float and params.laser_pose == Pose2D(0.1, 0.0, 0.0)


@pytest.mark.parametrize("name", list(BUILTINS))
def test_a_bad_laser_pose_is_a_one_line_error(name: str) -> None:
    assert "laser_pose" in _error(name, laser_pose=[0.0, 1.0])
