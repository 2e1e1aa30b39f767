"""The body of POST /api/jobs as the OpenAPI document states it: the keys of a benchmark config
that a job may set, with the types and bounds the config's loader holds them to.

Only stated, never checked here: the body is checked by submit.check_job and the config file's
own loader (orchestration/config_schema.py), so a job is refused with the one-line message a
config file gets. The statement stays looser than that loader wherever a key's rule cannot be
said in JSON Schema (a path that must exist, `parameters` that ROS can take), never stricter:
a body it calls invalid is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import ConfigDict, Field, GetCoreSchemaHandler, GetJsonSchemaHandler, TypeAdapter
from pydantic_core import core_schema
from typing_extensions import Required, TypedDict

from slam_bench.orchestration.builtins import BUILTINS
from slam_bench.orchestration.config_schema import ATE_ALIGNMENTS
from slam_bench.orchestration.config_values import NAME_MAX_LEN, NAME_RE
from slam_bench.protocol import POSE_TYPES

__all__ = ["JOB_BODY", "JobRequest", "add_schemas"]

FORBID = ConfigDict(extra="forbid")  # an unknown key is refused
Name = Annotated[str, Field(pattern=f"^{NAME_RE.pattern}$", max_length=NAME_MAX_LEN)]
Text = Annotated[str, Field(min_length=1)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Count = Annotated[int, Field(ge=1)]
Path = Annotated[str, Field(description="library/NAME or uploads/NAME (one of yours)")]


@dataclass(frozen=True)
class OneOf:
    """A string among `choices`: an enum in the schema, and checked so where a test validates."""

    choices: tuple[str, ...]

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> Any:
        return core_schema.no_info_after_validator_function(self._check, handler(source))

    def __get_pydantic_json_schema__(self, schema: Any, handler: GetJsonSchemaHandler) -> Any:
        return {**handler(schema), "enum": list(self.choices)}

    def _check(self, value: str) -> str:
        if value not in self.choices:
            raise ValueError(f"must be one of {', '.join(self.choices)}")
        return value


Builtin = Annotated[str, OneOf(tuple(BUILTINS))]
PoseType = Annotated[str, OneOf(POSE_TYPES)]
Alignment = Annotated[str, OneOf(ATE_ALIGNMENTS)]


class Topics(TypedDict, total=False):
    __pydantic_config__ = FORBID  # type: ignore[misc]
    scan: Text
    odom: Text


class Frames(TypedDict, total=False):
    __pydantic_config__ = FORBID  # type: ignore[misc]
    odom: Text
    base: Text
    laser: Text


class SequenceRequest(TypedDict, total=False):
    """A recording (`path`) or a generated sequence (`synthetic`), exactly one."""

    __pydantic_config__ = FORBID  # type: ignore[misc]
    name: Required[Name]
    path: Path
    synthetic: dict[str, Any] | None  # the generator's options
    preset: str | None
    topics: Topics | None
    frames: Frames | None
    reference: Path | None
    relations: Path | None
    floorplan: Path | None
    start_offset: NonNegative
    duration: Positive | None
    perturb: Annotated[
        dict[str, dict[str, float]] | None,
        Field(description="the player's perturbations: type -> parameters (docs/perturbations.md)"),
    ]


class Pose(TypedDict, total=False):
    __pydantic_config__ = FORBID  # type: ignore[misc]
    topic: Text
    type: PoseType


class AlgorithmRequest(TypedDict, total=False):
    """A built-in (`builtin`), or one of the service's configured algorithms by `name`."""

    __pydantic_config__ = FORBID  # type: ignore[misc]
    name: Required[Name]
    builtin: Builtin
    parameters: Annotated[Any, Field(description="a mapping: the SLAM's ROS parameters")]
    remappings: dict[str, Text] | None
    pose: Pose | None
    map_topic: Text | None
    final_trajectory_topic: Text | None
    iterations: Count | None


class Ate(TypedDict, total=False):
    __pydantic_config__ = FORBID  # type: ignore[misc]
    alignment: Alignment
    max_gap_s: Positive


class Metrics(TypedDict, total=False):
    """protocol.METRIC_SECTIONS (a test holds them equal); each section's parameters are the
    evaluator's (docs/metrics.md)."""

    __pydantic_config__ = FORBID  # type: ignore[misc]
    occupied_proportion: dict[str, Any] | None
    corners: dict[str, Any] | None
    enclosed_areas: dict[str, Any] | None
    ate: Ate | None
    rpe: dict[str, Any] | None
    relations: dict[str, Any] | None


class LimitsRequest(TypedDict, total=False):
    """run_spec.Limits' keys (a test holds them equal)."""

    __pydantic_config__ = FORBID  # type: ignore[misc]
    startup_timeout_s: Positive
    stall_timeout_sim_s: Positive
    wall_timeout_s: Positive
    final_map_grace_s: Positive
    max_log_mb: Positive
    max_map_mb: Positive


class Storage(TypedDict, total=False):
    __pydantic_config__ = FORBID  # type: ignore[misc]
    map_budget_mb: NonNegative


class JobRequest(TypedDict, total=False):
    """Where runs execute and which ROS domains they use are the service's to say."""

    __pydantic_config__ = FORBID  # type: ignore[misc]
    sequences: Required[Annotated[list[SequenceRequest], Field(min_length=1)]]
    algorithms: Required[
        Annotated[
            list[Annotated[str, Field(title="A name")] | AlgorithmRequest], Field(min_length=1)
        ]
    ]
    iterations: Count
    jobs: Count
    max_runs: Count
    rate: NonNegative
    limits: LimitsRequest | None
    metrics: Metrics | None
    storage: Storage | None


REF = "#/components/schemas/{model}"
JOB_BODY = {
    "required": True,
    "content": {
        "application/json": {"schema": {"$ref": REF.format(model="JobRequest")}},
        "application/yaml": {"schema": {"type": "string", "description": "the same, as YAML"}},
    },
}


def add_schemas(document: dict[str, Any]) -> dict[str, Any]:
    """JobRequest and the schemas it refers to, added to an OpenAPI document's components."""
    schema = TypeAdapter(JobRequest).json_schema(ref_template=REF)
    schemas = document.setdefault("components", {}).setdefault("schemas", {})
    schemas.update(schema.pop("$defs", {}))
    schemas["JobRequest"] = schema
    return document
