"""The benchmark configuration's schema: one pydantic model per section of the YAML file, each
key stated once with its check and its default (or the default of the dataclass a run carries:
run_spec.Limits, run_spec.AlgorithmSpec). The sections' base is config_section.py, the entries
of `sequences:` and `algorithms:` are config_entries.py, the checks of values config_values.py,
where config_error also turns the first problem into one line.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    AfterValidator,
    BeforeValidator,
    Field,
    PlainSerializer,
    PlainValidator,
    PrivateAttr,
    ValidationInfo,
    create_model,
    model_validator,
)

from slam_bench.errors import ConfigError
from slam_bench.orchestration import config_entries
from slam_bench.orchestration import config_values as v
from slam_bench.orchestration.child_env import NETWORK_LOOPBACK, NETWORK_MODES
from slam_bench.orchestration.config_entries import SequenceConfig
from slam_bench.orchestration.config_section import (
    InFileOrder,
    NonNegative,
    PositiveFloat,
    PositiveInt,
    Section,
)
from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits
from slam_bench.protocol import METRIC_SECTIONS
from slam_bench.results.map_budget import DEFAULT_BUDGET_BYTES

__all__ = ["BenchmarkConfig", "SequenceConfig"]

EXECUTORS = ("local", "dask")
DASK_RESULTS = ("auto", "shared", "copy")  # how run folders reach the output folder
ATE_ALIGNMENTS = ("se2", "none")
DOMAIN_ID_MAX = 101  # highest ROS_DOMAIN_ID whose ports are safe on Linux (port formula)
DEFAULT_DOMAIN_BASE = 10
DOMAIN_BASE_ENV = "SLAM_BENCH_DOMAIN_BASE"
# The most runs one config may expand to (sequences x algorithms x iterations), checked before
# anything is expanded: a typo of a few zeros must not build a billion run specs.
DEFAULT_MAX_RUNS = 10_000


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
        AfterValidator(config_entries.sequences),
    ]
    algorithms: Annotated[
        list[AlgorithmSpec],
        PlainValidator(config_entries.algorithms),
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
        return config_entries.matrix_size_problem(
            self.run_count(),
            len(self.sequences),
            len(self.algorithms),
            {self.iterations_of(a) for a in self.algorithms},
            self.max_runs,
        )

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
