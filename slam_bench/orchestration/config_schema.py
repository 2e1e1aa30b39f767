"""The benchmark configuration's schema: one pydantic model per section of the YAML file, each
key stated once with its check and its default (or the default of the dataclass a run carries:
run_spec.Limits, run_spec.AlgorithmSpec).

Every section refuses keys it does not know (with a "did you mean"), every value goes through
a check of config_values.py, and config_values.config_error turns the first problem into one
line. Of several problems, each section keeps the one its checks meet first (an entry's name,
then the keys in the order of Section.problem_order), so that a file is told what it was told
before the schema was declarative. Relative paths are relative to the file (the validation
context's `base_dir`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, ClassVar

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    PlainValidator,
    PrivateAttr,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    ValidatorFunctionWrapHandler,
    create_model,
    model_validator,
)

from slam_bench.errors import ConfigError
from slam_bench.orchestration import config_values as v
from slam_bench.orchestration.child_env import NETWORK_LOOPBACK, NETWORK_MODES, widens_discovery
from slam_bench.orchestration.params_file import check_parameters
from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits
from slam_bench.protocol import METRIC_SECTIONS, POSE_TYPES
from slam_bench.results.map_budget import DEFAULT_BUDGET_BYTES

EXECUTORS = ("local", "dask")
DASK_RESULTS = ("auto", "shared", "copy")  # how run folders reach the output folder
ATE_ALIGNMENTS = ("se2", "none")
DOMAIN_ID_MAX = 101  # highest ROS_DOMAIN_ID whose ports are safe on Linux (port formula)
DEFAULT_DOMAIN_BASE = 10
DOMAIN_BASE_ENV = "SLAM_BENCH_DOMAIN_BASE"
# The most runs one config may expand to (sequences x algorithms x iterations), checked before
# anything is expanded: a typo of a few zeros must not build a billion run specs.
DEFAULT_MAX_RUNS = 10_000
TOPIC_KEYS = ("scan", "odom")
FRAME_KEYS = ("odom", "base", "laser")
POSE_KEYS = ("topic", "type")

PositiveInt = Annotated[int, BeforeValidator(v.positive_int)]
PositiveFloat = Annotated[float, BeforeValidator(v.positive_float)]
NonNegative = Annotated[float, BeforeValidator(v.non_negative)]
OptStr = Annotated[str | None, BeforeValidator(v.opt_str)]


def _builtin_names() -> tuple[str, ...]:
    from slam_bench.orchestration import builtins

    return tuple(builtins.BUILTINS)


def _presets() -> tuple[str, ...]:
    from slam_bench.datasets.presets import PRESETS

    return tuple(PRESETS)


class Section(BaseModel):
    """A mapping of the file: known keys only, checked before their values."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    none_is_empty: ClassVar[bool] = True  # `limits:` with nothing under it is no limits

    @model_validator(mode="wrap")
    @classmethod
    def _checked(cls, data: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        if data is None and cls.none_is_empty:
            data = {}
        section = v.mapping(data)
        cls.check_first(section)
        v.known_keys(section, tuple(cls.model_fields))
        section = cls.check_entry(section)
        try:
            return handler(section)
        except ValidationError as exc:
            order = cls.problem_order(section)
            raise (exc if order is None else v.first_problem(exc, order)) from None

    @classmethod
    def check_first(cls, data: dict[str, Any]) -> None:
        """Checks before the known-keys check (an entry's name, which every message names)."""

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        """Checks across this section's keys, before their values."""
        return data

    @classmethod
    def problem_order(cls, data: dict[str, Any]) -> Sequence[str] | None:
        """The keys in the order their problems are told (one line tells the first);
        None: the order of the fields."""
        return None


class InFileOrder(Section):
    """A section whose keys are checked in the order the file gives them."""

    @classmethod
    def problem_order(cls, data: dict[str, Any]) -> Sequence[str] | None:
        return list(data)


def _exactly_one(data: dict[str, Any], a: str, b: str) -> None:
    if (a in data) == (b in data):
        raise v.Invalid(f" needs exactly one of '{a}' or '{b}'")


# ---------------------------------------------------------------------------------------------
# limits, storage, metrics

LimitsSection = create_model(  # the keys and defaults of run_spec.Limits, each > 0
    "LimitsSection",
    __base__=InFileOrder,
    **{f.name: (PositiveFloat, f.default) for f in dataclasses.fields(Limits)},  # type: ignore[call-overload]
)


def _limits(value: Any) -> Limits:
    return Limits(**LimitsSection.model_validate(value).model_dump())


class StorageSection(Section):
    # MB = 10^6 bytes, 0 = keep every map (results/map_budget.py)
    map_budget_mb: Annotated[
        float, BeforeValidator(lambda x: round(v.non_negative(x) * 1e6) / 1e6)
    ] = DEFAULT_BUDGET_BYTES / 1e6


def _metric_params(value: Any) -> dict[str, Any]:
    """A metric section's parameters: checked by the evaluator's own rules (_metrics)."""
    params = v.mapping(value if value is not None else {})
    for key, item in params.items():
        if not isinstance(key, str):
            raise v.Invalid(f": keys must be strings, got {key!r}")
        if item is not None and not isinstance(item, (int, float, str, bool, list)):
            raise v.Invalid(f".{key} must be a number, string or list")
    return dict(params)


class AteSection(Section):
    """The trajectory options, with friendlier messages than the evaluator's."""

    alignment: Annotated[str, BeforeValidator(v.choice(ATE_ALIGNMENTS))] = ATE_ALIGNMENTS[0]
    max_gap_s: Annotated[float | None, BeforeValidator(v.positive_float)] = None


def _ate_params(value: Any) -> dict[str, Any]:
    """The parameters as given, in the file's order (the run's hash holds them so)."""
    params = _metric_params(value)
    checked = AteSection.model_validate(params)
    return {key: getattr(checked, key) for key in params}


MetricsSection = create_model(  # one optional key per metric section (protocol.py)
    "MetricsSection",
    __base__=InFileOrder,
    **{  # type: ignore[call-overload]
        name: (
            Annotated[
                dict[str, Any] | None,
                BeforeValidator(_ate_params if name == "ate" else _metric_params),
            ],
            None,
        )
        for name in METRIC_SECTIONS
    },
)


def _metrics(value: Any) -> dict[str, dict[str, Any]]:
    """The sections given, with the parameters given, in the file's order."""
    section = MetricsSection.model_validate(value)
    out = {name: getattr(section, name) for name in (value or {})}
    from slam_bench.metrics.evaluate import check_params

    try:
        check_params(out)
    except ConfigError as exc:
        raise v.Invalid(f": {exc}") from None
    return out


# ---------------------------------------------------------------------------------------------
# sequences


def _path(allow_dir: bool) -> Any:
    """`allow_dir`: the recording (a bag is a folder); the others are files, None if absent."""

    def check(value: Any, info: ValidationInfo) -> Path | None:
        if value is None and not allow_dir:
            return None
        return v.existing_path(value, v.base_dir(info), allow_dir)

    return BeforeValidator(check)


def _synthetic(value: Any) -> dict[str, Any]:
    """Checked by the generator's own parser now, so a typo fails before anything runs."""
    from slam_bench.datasets.synthetic import SyntheticOptions

    options = v.mapping(value if value is not None else {})
    v.known_keys(options, tuple(f.name for f in dataclasses.fields(SyntheticOptions)))
    try:
        SyntheticOptions.from_dict(dict(options))
    except (ConfigError, TypeError, ValueError) as exc:
        message = str(exc)
        if message.startswith("synthetic"):  # the generator names the key from 'synthetic'
            raise v.Invalid(message.removeprefix("synthetic")) from None
        raise v.Invalid(f": {message}") from None
    return dict(options)


def _reserved(name: str) -> bool:
    """A sequence's name becomes a folder at the top of the results folder, beside its own."""
    from slam_bench.results import layout

    return layout.is_reserved_top_level(name)


def _preset(value: Any) -> str | None:
    name = v.opt_str(value)
    return None if name is None else v.choice(_presets)(name)


class SequenceConfig(Section):
    none_is_empty: ClassVar[bool] = False

    name: Annotated[str, BeforeValidator(lambda x: v.name(x, reserved=_reserved))]
    path: Annotated[Path | None, _path(allow_dir=True)] = None  # a recording, or None
    synthetic: Annotated[dict[str, Any] | None, BeforeValidator(_synthetic)] = None
    preset: Annotated[str | None, BeforeValidator(_preset)] = None
    topics: Annotated[dict[str, str], BeforeValidator(v.str_map(TOPIC_KEYS))] = Field(
        default_factory=dict
    )
    frames: Annotated[dict[str, str], BeforeValidator(v.str_map(FRAME_KEYS))] = Field(
        default_factory=dict
    )
    reference: Annotated[Path | None, _path(allow_dir=False)] = None
    relations: Annotated[Path | None, _path(allow_dir=False)] = None
    floorplan: Annotated[Path | None, _path(allow_dir=False)] = None
    start_offset: NonNegative = 0.0
    duration: PositiveFloat | None = None

    @classmethod
    def check_first(cls, data: dict[str, Any]) -> None:
        v.named_entry(data, reserved=_reserved)

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        _exactly_one(data, "path", "synthetic")
        return data

    def reader_options(self) -> dict[str, Any]:
        """Keyword arguments for datasets.open.open_sequence (also part of the run's hash)."""
        opts: dict[str, Any] = {}
        if self.preset:
            opts["preset"] = self.preset
        if "scan" in self.topics:
            opts["scan_topic"] = self.topics["scan"]
        if "odom" in self.topics:
            opts["odom_topic"] = self.topics["odom"]
        for key in FRAME_KEYS:
            if key in self.frames:
                opts[f"{key}_frame"] = self.frames[key]
        return opts


def _sequences(value: list[SequenceConfig]) -> list[SequenceConfig]:
    v.unique([s.name for s in value], "sequences")
    return value


# ---------------------------------------------------------------------------------------------
# algorithms


def _command(value: Any, info: ValidationInfo) -> list[str]:
    return v.command(value, v.base_dir(info))


def _parameters(value: Any) -> dict[Any, Any]:
    """Checked by the rules the parameters file is written with, so a value ROS cannot take
    fails now rather than after the runs are prepared."""
    params = v.mapping(value or {})
    try:
        check_parameters(params)
    except ConfigError as exc:
        raise v.Invalid(f": {exc}") from None
    return dict(params)


def _env(value: Any, info: ValidationInfo) -> dict[str, str]:
    env = v.str_map(None, coerce=True)(value)
    if (info.context or {}).get("network", NETWORK_LOOPBACK) == NETWORK_LOOPBACK:
        for key in env:
            if widens_discovery(key):
                raise v.Invalid(
                    f".{key}: DDS discovery settings are not passed to runs (they could reach"
                    " other machines); set 'network: inherit' to use them"
                )
    return env


def _builtin(value: Any) -> str | None:
    name = v.opt_str(value)
    known = _builtin_names()
    if name not in known:
        raise v.Invalid(
            f": unknown builtin {name!r}{v.suggest(name or '', known)}"
            f" (builtins: {', '.join(known)})"
        )
    return name


def _pose(value: Any) -> dict[str, str]:
    pose = v.str_map(POSE_KEYS)(value)
    if "type" in pose:
        v.at_key("type", v.choice(POSE_TYPES), pose["type"])
    return pose


class AlgorithmEntry(Section):
    """An entry of `algorithms:` as written; `spec()` is what a run carries. A key left out
    takes AlgorithmSpec's default."""

    none_is_empty: ClassVar[bool] = False

    name: Annotated[str, BeforeValidator(v.name)]
    builtin: Annotated[str | None, BeforeValidator(_builtin)] = None
    command: Annotated[list[str] | None, BeforeValidator(_command)] = None
    pose: Annotated[dict[str, str], BeforeValidator(_pose)] = Field(default_factory=dict)
    parameters: Annotated[dict[Any, Any], BeforeValidator(_parameters)] = Field(
        default_factory=dict
    )
    remappings: Annotated[dict[str, str], BeforeValidator(v.str_map(None))] = Field(
        default_factory=dict
    )
    map_topic: OptStr = None
    final_trajectory_topic: OptStr = None
    env: Annotated[dict[str, str], BeforeValidator(_env)] = Field(default_factory=dict)
    iterations: Annotated[
        int | None, BeforeValidator(lambda x: x if x is None else v.positive_int(x))
    ] = None

    @classmethod
    def check_first(cls, data: dict[str, Any]) -> None:
        v.named_entry(data)

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        _exactly_one(data, "builtin", "command")
        return data

    def spec(self) -> AlgorithmSpec:
        from slam_bench.orchestration.builtins import builtin_command

        given = {
            "pose_topic": self.pose.get("topic"),
            "pose_type": self.pose.get("type"),
            "map_topic": self.map_topic,
            "final_trajectory_topic": self.final_trajectory_topic,
        }
        return AlgorithmSpec(
            name=self.name,
            command=builtin_command(self.builtin) if self.builtin else list(self.command or []),
            builtin=self.builtin,
            parameters=self.parameters,
            remappings=self.remappings,
            env=self.env,
            iterations=self.iterations,
            **{k: value for k, value in given.items() if value is not None},
        )


ALGORITHM_ENTRIES = TypeAdapter(list[AlgorithmEntry])


def _algorithms(value: Any, info: ValidationInfo) -> list[AlgorithmSpec]:
    items = v.non_empty_list("algorithms")(value)
    # shorthand: "- tiny_slam" is a builtin by name
    items = [{"name": a, "builtin": a} if isinstance(a, str) else a for a in items]
    network = info.data.get("network", NETWORK_LOOPBACK)
    entries = ALGORITHM_ENTRIES.validate_python(
        items, context={**(info.context or {}), "network": network}
    )
    v.unique([e.name for e in entries], "algorithms")
    return [e.spec() for e in entries]


# ---------------------------------------------------------------------------------------------
# the file


def _domain_base(value: Any, info: ValidationInfo) -> int:
    """SLAM_BENCH_DOMAIN_BASE (the context's `domain_base_env`) wins over the file, so that a
    shared host can move every benchmark to its own range; its range is checked with the jobs
    (matrix_problem)."""
    env = (info.context or {}).get("domain_base_env")
    if env is not None and env.strip():
        try:
            return int(env)
        except ValueError:  # it names no file, nor key of one
            raise ConfigError(f"{DOMAIN_BASE_ENV}={env!r}: must be an integer") from None
    return v.int_in(0, DOMAIN_ID_MAX)(value)


# The order in which problems are told (one line tells the first): what changes the meaning of
# other keys (domains, network) first, then the numbers, the sections, the lists (whose checks
# read files and look for programs), and the size of the matrix last.
CHECK_ORDER = (
    "domain_base",
    "network",
    "iterations",
    "jobs",
    "rate",
    "executor",
    "scheduler",
    "dask_results",
    "limits",
    "metrics",
    "storage",
    "sequences",
    "algorithms",
    "max_runs",
)


class BenchmarkConfig(Section):
    """The whole file, checked; the field order is that of the effective config in
    results.json (to_dict)."""

    iterations: PositiveInt = 3
    max_runs: PositiveInt = DEFAULT_MAX_RUNS
    jobs: PositiveInt = 2
    rate: NonNegative = 0.0
    executor: Annotated[str, BeforeValidator(v.choice(EXECUTORS))] = EXECUTORS[0]
    scheduler: Annotated[str | None, BeforeValidator(v.scheduler)] = None
    dask_results: Annotated[str, BeforeValidator(v.choice(DASK_RESULTS))] = DASK_RESULTS[0]
    domain_base: Annotated[int, BeforeValidator(_domain_base)] = Field(
        DEFAULT_DOMAIN_BASE, validate_default=True
    )
    # child_env.py: loopback (scrubbed) or inherit
    network: Annotated[str, BeforeValidator(v.choice(NETWORK_MODES))] = NETWORK_LOOPBACK
    limits: Annotated[Limits, PlainValidator(_limits), PlainSerializer(dataclasses.asdict)] = (
        Limits()
    )
    metrics: Annotated[dict[str, dict[str, Any]], PlainValidator(_metrics)] = Field(
        default_factory=dict
    )
    storage: StorageSection = StorageSection()
    sequences: Annotated[
        list[SequenceConfig],
        BeforeValidator(v.non_empty_list("sequences")),
        AfterValidator(_sequences),
    ]
    algorithms: Annotated[
        list[AlgorithmSpec],
        PlainValidator(_algorithms),
        PlainSerializer(lambda specs: [dataclasses.asdict(a) for a in specs]),
    ]
    _source: Path | None = PrivateAttr(default=None)  # the YAML file (None: built in code)

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        for key in ("sequences", "algorithms"):
            if key not in data:
                raise v.Invalid(f"missing key '{key}' at top level", whole=True)
        if "executor" not in data and data.get("scheduler"):  # an address only means Dask
            data = {**data, "executor": "dask"}
        return data

    @classmethod
    def problem_order(cls, data: dict[str, Any]) -> Sequence[str] | None:
        return CHECK_ORDER

    @model_validator(mode="after")
    def _across_keys(self) -> BenchmarkConfig:
        problem = self.matrix_problem()
        if problem:
            raise v.Invalid(problem, whole=True)
        return self

    def matrix_problem(self) -> str | None:
        """Domains and run count, counted, not expanded: the product is arithmetic however
        large the iterations are."""
        if not 0 <= self.domain_base <= DOMAIN_ID_MAX:
            return f"domain_base {self.domain_base} is outside 0..{DOMAIN_ID_MAX}"
        if self.executor == "local" and self.domain_base + self.jobs - 1 > DOMAIN_ID_MAX:
            return (
                f"domain_base {self.domain_base} + jobs {self.jobs} exceeds the highest safe"
                f" ROS_DOMAIN_ID {DOMAIN_ID_MAX}"
            )
        runs = self.run_count()
        if runs > self.max_runs:
            per_alg = "/".join(
                f"{i:,}" for i in sorted({self.iterations_of(a) for a in self.algorithms})
            )
            return (
                f"the matrix has {runs:,} runs ({len(self.sequences)} sequences x"
                f" {len(self.algorithms)} algorithms x {per_alg} iterations), more than max_runs"
                f" {self.max_runs:,}"
            )
        return None

    @property
    def source(self) -> Path | None:
        return self._source

    @property
    def map_budget_bytes(self) -> int:
        """Bytes each run's intermediate maps may take (results/map_budget.py); 0 = no limit."""
        return int(round(self.storage.map_budget_mb * 1e6))

    def label(self) -> str:
        return str(self.source) if self.source else "config"

    def iterations_of(self, alg: AlgorithmSpec) -> int:
        """Runs of `alg` per sequence: its own `iterations`, else the benchmark's."""
        return alg.iterations if alg.iterations is not None else self.iterations

    def run_count(self) -> int:
        return len(self.sequences) * sum(self.iterations_of(a) for a in self.algorithms)

    def with_overrides(
        self,
        *,
        iterations: int | None = None,
        jobs: int | None = None,
        executor: str | None = None,
        scheduler: str | None = None,
        domain_base: int | None = None,
    ) -> BenchmarkConfig:
        """CLI flags win over the file; checked with the same rules."""
        where = f"{self.label()} (command line)"
        changes: dict[str, Any] = {}
        if iterations is not None:  # on the command line it means every algorithm
            changes["iterations"] = v.cli_check(v.positive_int, iterations, where, "--iterations")
            changes["algorithms"] = [
                dataclasses.replace(a, iterations=None) for a in self.algorithms
            ]
        if jobs is not None:
            changes["jobs"] = v.cli_check(v.positive_int, jobs, where, "--jobs")
        if executor is not None:
            changes["executor"] = v.cli_check(v.choice(EXECUTORS), executor, where, "--executor")
        if scheduler is not None:
            changes["scheduler"] = v.cli_check(v.scheduler, scheduler, where, "--scheduler")
            if executor is None:  # a scheduler address only makes sense for Dask
                changes["executor"] = "dask"
        if domain_base is not None:
            changes["domain_base"] = domain_base
        new = self.model_copy(update=changes)
        problem = new.matrix_problem()
        if problem:
            raise ConfigError(f"{where}: {problem}")
        return new

    def to_dict(self) -> dict[str, Any]:
        """The effective configuration (paths absolute), as written to results.json."""
        return {
            "source": str(self.source) if self.source else None,
            **self.model_dump(mode="json"),
        }
