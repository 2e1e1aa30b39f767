"""The entries of the config's lists: a sequence (`sequences:`) and an algorithm
(`algorithms:`, which a run carries as run_spec.AlgorithmSpec). Relative paths are relative
to the file (the validation context's `base_dir`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, ClassVar

from pydantic import BeforeValidator, Field, PlainValidator, TypeAdapter, ValidationInfo

from slam_bench.errors import ConfigError
from slam_bench.orchestration import config_values as v
from slam_bench.orchestration import sweep as sw
from slam_bench.orchestration.child_env import NETWORK_LOOPBACK, widens_discovery
from slam_bench.orchestration.config_section import (
    NonNegative,
    OptStr,
    PositiveFloat,
    PositiveInt,
    Section,
    exactly_one,
)
from slam_bench.orchestration.params_file import check_parameters
from slam_bench.orchestration.run_spec import AlgorithmSpec
from slam_bench.protocol import POSE_TYPES

__all__ = ["AlgorithmEntry", "SequenceConfig", "algorithms", "sequences"]

TOPIC_KEYS = ("scan", "odom")
FRAME_KEYS = ("odom", "base", "laser")
POSE_KEYS = ("topic", "type")


def _builtin_names() -> tuple[str, ...]:
    from slam_bench.orchestration import builtins

    return tuple(builtins.BUILTINS)


def _presets() -> tuple[str, ...]:
    from slam_bench.datasets.presets import PRESETS

    return tuple(PRESETS)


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


def _perturb(value: Any) -> dict[str, dict[str, float]]:
    """The perturbations checked now (datasets/perturb/spec.py), kept in canonical form: only the
    active ones, every parameter filled in, so the hash and run.json name the full perturbation."""
    from slam_bench.datasets.perturb import spec

    try:
        return spec.parse(value, where="").canonical()
    except ConfigError as exc:
        raise v.Invalid(str(exc)) from None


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
    perturb: Annotated[dict[str, dict[str, float]], BeforeValidator(_perturb)] = Field(
        default_factory=dict
    )

    @classmethod
    def check_first(cls, data: dict[str, Any]) -> None:
        v.named_entry(data, reserved=_reserved)

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        exactly_one(data, "path", "synthetic")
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


def sequences(value: list[SequenceConfig]) -> list[SequenceConfig]:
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


def _sweep(value: Any, info: ValidationInfo) -> tuple[sw.Axis, ...] | None:
    """Checked against the built-in's own parameters (an external command's are unknown);
    a swept parameter may not also be fixed in `parameters:`."""
    if value is None:
        return None
    builtin = info.data.get("builtin")
    known = None
    if builtin is not None:
        from slam_bench.orchestration.builtins import builtin_defaults

        known = builtin_defaults(builtin)
    random = info.data.get("sweep_mode") == "random"
    axes = sw.parse_axes(value, known, builtin or "the command", random)
    fixed = info.data.get("parameters") or {}
    for axis in axes:
        if axis.name in fixed:
            raise v.Invalid(f".{axis.name} is also set in 'parameters': a value is fixed or swept")
    return axes


def _check_sweep_keys(data: dict[str, Any]) -> None:
    """`sweep_mode`, `samples` and `seed` belong to a sweep, `samples` and `seed` to a random
    one, which needs `samples`."""
    mode = data.get("sweep_mode", sw.SWEEP_MODES[0])
    if "sweep_mode" in data:
        v.at_key("sweep_mode", v.choice(sw.SWEEP_MODES), mode)
    for key in ("sweep_mode", "samples", "seed"):
        if key in data and "sweep" not in data:
            raise v.Invalid(" is only read with 'sweep'", key=key)
    for key in ("samples", "seed"):
        if key in data and mode != "random":
            raise v.Invalid(" is only read with sweep_mode: random", key=key)
    if mode == "random" and "samples" not in data:
        raise v.Invalid(" needs 'samples' with sweep_mode: random")


class AlgorithmEntry(Section):
    """An entry of `algorithms:` as written; `specs()` is what its runs carry (one spec, or one
    per variant of its sweep). A key left out takes AlgorithmSpec's default."""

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
    sweep_mode: Annotated[str, BeforeValidator(v.choice(sw.SWEEP_MODES))] = sw.SWEEP_MODES[0]
    samples: PositiveInt = 1
    seed: Annotated[int, BeforeValidator(v.int_in(0, 2**63 - 1))] = 0
    # last: its check reads the keys above
    sweep: Annotated[tuple[sw.Axis, ...] | None, PlainValidator(_sweep)] = None

    @classmethod
    def check_first(cls, data: dict[str, Any]) -> None:
        v.named_entry(data)

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        exactly_one(data, "builtin", "command")
        _check_sweep_keys(data)
        return data

    def plan(self) -> sw.Sweep | None:
        if self.sweep is None:
            return None
        return sw.Sweep(self.sweep, self.sweep_mode, self.samples, self.seed)

    def variant_count(self) -> int:
        """Its algorithms in the matrix, counted without building one."""
        plan = self.plan()
        return 1 if plan is None else plan.count()

    def specs(self) -> list[AlgorithmSpec]:
        """The entry's algorithm, or one per variant of its sweep: the swept values over its
        `parameters`, named by sweep.variant_name."""
        plan = self.plan()
        if plan is None:
            return [self.spec()]
        base = self.spec()
        kinds = plan.kinds()
        return [
            dataclasses.replace(
                base,
                name=sw.variant_name(self.name, values),
                parameters={**self.parameters, **values},
                sweep={"family": self.name, "values": values, "kinds": kinds},
            )
            for values in plan.assignments()
        ]

    def spec(self) -> AlgorithmSpec:
        from slam_bench.orchestration.builtins import builtin_command

        given: dict[str, Any] = {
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


def algorithms(value: Any, info: ValidationInfo) -> list[AlgorithmSpec]:
    items = v.non_empty_list("algorithms")(value)
    # shorthand: "- tiny_slam" is a builtin by name
    items = [{"name": a, "builtin": a} if isinstance(a, str) else a for a in items]
    network = info.data.get("network", NETWORK_LOOPBACK)
    entries = ALGORITHM_ENTRIES.validate_python(
        items, context={**(info.context or {}), "network": network}
    )
    v.unique([e.name for e in entries], "algorithms")
    problem = _too_many_runs(entries, info.data)
    if problem:
        raise v.Invalid(problem, whole=True)
    specs = [spec for e in entries for spec in e.specs()]
    v.unique([s.name for s in specs], "algorithms (sweep variants included)")
    return specs


def _too_many_runs(entries: list[AlgorithmEntry], data: dict[str, Any]) -> str | None:
    """The matrix bound, counted before any sweep is expanded (the file's `max_runs` is checked
    again on the expanded matrix, with --iterations, by BenchmarkConfig.matrix_problem)."""
    iterations = data.get("iterations", 1)
    n_seq = len(data.get("sequences") or [None])
    counts = [e.variant_count() for e in entries]
    per_alg = [e.iterations if e.iterations is not None else iterations for e in entries]
    runs = n_seq * sum(c * i for c, i in zip(counts, per_alg))
    from slam_bench.orchestration.config_schema import DEFAULT_MAX_RUNS

    # a `max_runs` that failed its own check still bounds the expansion, by the default
    bound = data.get("max_runs", DEFAULT_MAX_RUNS)
    return matrix_size_problem(runs, n_seq, sum(counts), set(per_alg), bound)


def matrix_size_problem(
    runs: int, n_seq: int, n_alg: int, iterations: set[int], max_runs: int
) -> str | None:
    """The one line of a matrix larger than `max_runs` (None: within it)."""
    if runs <= max_runs:
        return None
    per_alg = "/".join(f"{i:,}" for i in sorted(iterations))
    return (
        f"the matrix has {runs:,} runs ({n_seq} sequences x {n_alg:,} algorithms x"
        f" {per_alg} iterations), more than max_runs {max_runs:,}"
    )
