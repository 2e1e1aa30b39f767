"""slam/registry.py, the one list of built-in SLAMs: its entries agree with the cores, the
config files and setup.py's console scripts, and an unknown name is a one-line error."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from slam_bench.errors import ConfigError
from slam_bench.slam.base import SlamCore
from slam_bench.slam.registry import BUILTINS, builtin

REPO = Path(__file__).resolve().parents[2]
OPTIONAL = ("final_trajectory", "map_to_odom", "finish", "close")


@pytest.mark.parametrize("name", list(BUILTINS))
def test_config_file_states_exactly_the_code_defaults(name: str) -> None:
    """config/<name>.yaml is the documented parameter set: every key of the core's defaults
    (and the node defaults this SLAM changes), the same value and type, nothing else."""
    entry = builtin(name)
    doc = yaml.safe_load((REPO / "config" / f"{name}.yaml").read_text())
    stated = doc["/**"]["ros__parameters"]
    code = {**entry.defaults(), **entry.node_defaults}
    assert set(stated) == set(code), name
    for key, default in code.items():
        assert type(stated[key]) is type(default), key
        assert stated[key] == default, key


@pytest.mark.parametrize("name", list(BUILTINS))
def test_offers_are_what_the_core_overrides(name: str) -> None:
    """An entry's Offers say exactly which optional SlamCore methods its core implements, so
    the node never publishes an empty final trajectory nor skips a real one."""
    entry = builtin(name)
    core = entry.core_type()
    assert isinstance(core, type) and SlamCore in core.__mro__
    for method in OPTIONAL:
        overrides = getattr(core, method) is not getattr(SlamCore, method)
        assert getattr(entry.offers, method) == overrides, method


def test_names_and_short_names_are_unique() -> None:
    assert len({b.short_name for b in BUILTINS.values()}) == len(BUILTINS)
    assert all(b.name == key for key, b in BUILTINS.items())


def test_unknown_builtin_is_a_one_line_config_error() -> None:
    with pytest.raises(ConfigError) as exc:
        builtin("tiny_slamm")
    message = str(exc.value)
    assert "\n" not in message and "tiny_slamm" in message and "tiny_slam" in message


def test_setup_gives_every_builtin_a_console_script_of_the_one_node() -> None:
    """setup.py reads the names from the registry's text; it must find all of them."""
    text = (REPO / "slam_bench" / "slam" / "registry.py").read_text()
    assert re.findall(r'BuiltinSlam\(\s*"(\w+)"', text) == list(BUILTINS)


def test_make_core_applies_parameters_and_refuses_unknown_ones() -> None:
    core = builtin("tiny_slam").make_core({"quality": 50})
    assert vars(core)["params"].quality == 50
    with pytest.raises(ConfigError, match="qualty"):
        builtin("tiny_slam").make_core({"qualty": 50})
