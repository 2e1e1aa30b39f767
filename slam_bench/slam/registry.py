"""The built-in SLAMs, one entry each: what every place that lists them reads (the node, the
orchestrator's built-in commands, the console scripts of setup.py, benchmarks/bench_slam.py and
the tests), so adding a built-in is one entry here, its core module and its config/<name>.yaml.

Importing this module is cheap: an entry names its core by module and class and imports it only
when asked (a core module compiles numba kernels), so the orchestrator can read the names and
capabilities without loading any SLAM.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

from slam_bench.errors import ConfigError
from slam_bench.slam.base import SlamCore

if TYPE_CHECKING:  # imported when asked for: pydantic's import is most of a cheap lookup's cost
    from slam_bench.slam.core_params import CoreParams


@dataclass(frozen=True)
class Offers:
    """What a core offers beyond a pose per scan and a map (SlamCore's optional methods it
    overrides): the node publishes or calls only these."""

    final_trajectory: bool = False  # every scan re-expressed at the end (a graph SLAM)
    map_to_odom: bool = False  # map -> odom for /tf
    finish: bool = False  # work to complete once the last scan is in (a final optimisation)
    close: bool = False  # resources to release (a worker thread)


@dataclass(frozen=True)
class BuiltinSlam:
    name: str  # the algorithm name in configs and the node's name
    module: str  # where the core class and its parameter model live
    core_class: str
    params_class: str  # the pydantic model of its parameters (slam/core_params.py)
    offers: Offers = Offers()
    # node parameters that differ from nodes/slam_node.COMMON_DEFAULTS for this SLAM
    node_defaults: Mapping[str, Any] = field(default_factory=dict)

    @property
    def short_name(self) -> str:
        """The name without "_slam" (benchmarks/bench_slam.py's --algorithms)."""
        return self.name.removesuffix("_slam")

    def core_type(self) -> Callable[..., SlamCore]:
        """The core class (imported now: its module compiles or loads numba kernels)."""
        return cast(
            Callable[..., SlamCore], getattr(importlib.import_module(self.module), self.core_class)
        )

    def params_model(self) -> type[CoreParams]:
        """The parameter model (imports the core's module)."""
        return cast(
            "type[CoreParams]", getattr(importlib.import_module(self.module), self.params_class)
        )

    def defaults(self) -> dict[str, Any]:
        """The core's parameters with their defaults (what config/<name>.yaml states)."""
        from slam_bench.slam.core_params import defaults_of

        return defaults_of(self.params_model())

    def make_core(self, params: Mapping[str, Any] | None = None, **kwargs: Any) -> SlamCore:
        """A core with `params` over the defaults; a key the core does not have is a
        ConfigError naming it."""
        return self.core_type()(dict(params or {}), **kwargs)


BUILTINS: dict[str, BuiltinSlam] = {
    b.name: b
    for b in (
        BuiltinSlam("odom_slam", "slam_bench.slam.odom_slam", "OdomSlam", "OdomParams"),
        BuiltinSlam("tiny_slam", "slam_bench.slam.tiny_slam", "TinySlam", "TinyParams"),
        BuiltinSlam("hector_slam", "slam_bench.slam.hector_slam", "HectorSlam", "HectorParams"),
        BuiltinSlam(
            "gmapping_slam", "slam_bench.slam.gmapping_slam", "GmappingSlam", "GmappingParams"
        ),
        BuiltinSlam("viny_slam", "slam_bench.slam.viny_slam", "VinySlam", "VinyParams"),
        BuiltinSlam(
            "cartographer_slam",
            "slam_bench.slam.cartographer",
            "CartographerSlam",
            "CartographerParams",
            Offers(final_trajectory=True, map_to_odom=True, finish=True, close=True),
            {"publish_map_to_odom": True},
        ),
    )
}


def builtin(name: str) -> BuiltinSlam:
    """The entry of a built-in SLAM; ConfigError for an unknown name."""
    if name not in BUILTINS:
        raise ConfigError(f"unknown built-in SLAM {name!r} (known: {', '.join(sorted(BUILTINS))})")
    return BUILTINS[name]
