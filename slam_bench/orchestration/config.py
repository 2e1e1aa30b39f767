"""The benchmark configuration (YAML) as checked dataclasses.

Every mistake a user can make in the file (a typo in a key, a wrong type, two sequences with
the same name, a SLAM executable that is not installed) is caught here, before anything runs,
as one ConfigError line naming the file and the key. Relative paths are relative to the file.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import shlex
import shutil
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from slam_bench.core.input_files import check_input
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.orchestration.child_env import NETWORK_LOOPBACK, NETWORK_MODES, widens_discovery
from slam_bench.orchestration.params_file import check_parameters
from slam_bench.orchestration.run_spec import AlgorithmSpec, Limits
from slam_bench.protocol import METRIC_SECTIONS, POSE_TYPES, Topics
from slam_bench.results import layout
from slam_bench.results.map_budget import DEFAULT_BUDGET_BYTES

EXECUTORS = ("local", "dask")
DASK_RESULTS = ("auto", "shared", "copy")  # how run folders reach the output folder
ATE_ALIGNMENTS = ("se2", "none")
DOMAIN_ID_MAX = 101  # highest ROS_DOMAIN_ID whose ports are safe on Linux (port formula)
DOMAIN_BASE_ENV = "SLAM_BENCH_DOMAIN_BASE"
DEFAULT_DOMAIN_BASE = 10
# Used as a folder name. fullmatch, not `$`: `$` also matches before a trailing newline.
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
# A name becomes a folder and a part of file names (e.g. `<algorithm>.png` in the report), whose
# length the file system caps (255 bytes a component); 64 also keeps report tables readable.
NAME_MAX_LEN = 64
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")  # distributed's network schemes
SCHEDULER_RE = re.compile(
    rf"^(?:(?:{'|'.join(DASK_SCHEMES)})://)?(?:[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?"
    r"|\[[0-9A-Fa-f:.]+\]):(?P<port>[0-9]{1,5})\Z"
)

# The most runs one config may expand to (sequences x algorithms x iterations), checked before
# anything is expanded: a typo of a few zeros must not build a billion run specs.
DEFAULT_MAX_RUNS = 10_000

TOP_KEYS = (
    "iterations",
    "max_runs",
    "jobs",
    "rate",
    "executor",
    "scheduler",
    "dask_results",
    "domain_base",
    "network",
    "limits",
    "metrics",
    "storage",
    "sequences",
    "algorithms",
)
STORAGE_KEYS = ("map_budget_mb",)
LIMIT_KEYS = (
    "startup_timeout_s",
    "stall_timeout_sim_s",
    "wall_timeout_s",
    "final_map_grace_s",
    "max_log_mb",
    "max_map_mb",
)
SEQUENCE_KEYS = (
    "name",
    "path",
    "synthetic",
    "preset",
    "topics",
    "frames",
    "reference",
    "relations",
    "floorplan",
    "start_offset",
    "duration",
)
TOPIC_KEYS = ("scan", "odom")
FRAME_KEYS = ("odom", "base", "laser")
ALGORITHM_KEYS = (
    "name",
    "builtin",
    "command",
    "parameters",
    "remappings",
    "pose",
    "map_topic",
    "env",
    "iterations",
    "final_trajectory_topic",
)
POSE_KEYS = ("topic", "type")
ATE_KEYS = ("alignment", "max_gap_s")


@dataclass(frozen=True)
class SequenceConfig:
    name: str
    path: Path | None = None  # an existing recording, or None for a synthetic one
    synthetic: dict[str, Any] | None = None  # SyntheticOptions keys
    preset: str | None = None
    topics: dict[str, str] = field(default_factory=dict)
    frames: dict[str, str] = field(default_factory=dict)
    reference: Path | None = None
    relations: Path | None = None
    floorplan: Path | None = None
    start_offset: float = 0.0
    duration: float | None = None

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


@dataclass(frozen=True)
class BenchmarkConfig:
    source: Path | None  # the YAML file (None: built in code)
    sequences: list[SequenceConfig]
    algorithms: list[AlgorithmSpec]
    iterations: int = 3
    jobs: int = 2
    rate: float = 0.0
    executor: str = "local"
    scheduler: str | None = None
    dask_results: str = "auto"
    domain_base: int = DEFAULT_DOMAIN_BASE
    network: str = NETWORK_LOOPBACK  # child_env.py: loopback (scrubbed) or inherit
    limits: Limits = field(default_factory=Limits)
    metrics: dict[str, dict[str, Any]] = field(default_factory=dict)
    # bytes each run's intermediate maps may take (results/map_budget.py); 0 = no limit
    map_budget_bytes: int = DEFAULT_BUDGET_BYTES
    max_runs: int = DEFAULT_MAX_RUNS

    def label(self) -> str:
        return str(self.source) if self.source else "config"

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
            changes["iterations"] = _positive_int(iterations, where, "--iterations")
            changes["algorithms"] = [replace(a, iterations=None) for a in self.algorithms]
        if jobs is not None:
            changes["jobs"] = _positive_int(jobs, where, "--jobs")
        if executor is not None:
            changes["executor"] = _choice(executor, EXECUTORS, where, "--executor")
        if scheduler is not None:
            changes["scheduler"] = _scheduler(scheduler, where, "--scheduler")
            if executor is None:  # a scheduler address only makes sense for Dask
                changes["executor"] = "dask"
        if domain_base is not None:
            changes["domain_base"] = domain_base
        new = replace(self, **changes)
        _check_domains(new, where)
        _check_run_count(new, where)
        return new

    def iterations_of(self, alg: AlgorithmSpec) -> int:
        """Runs of `alg` per sequence: its own `iterations`, else the benchmark's."""
        return alg.iterations if alg.iterations is not None else self.iterations

    def run_count(self) -> int:
        return len(self.sequences) * sum(self.iterations_of(a) for a in self.algorithms)

    def to_dict(self) -> dict[str, Any]:
        """The effective configuration (paths absolute), as written to results.json."""
        return {
            "source": str(self.source) if self.source else None,
            "iterations": self.iterations,
            "max_runs": self.max_runs,
            "jobs": self.jobs,
            "rate": self.rate,
            "executor": self.executor,
            "scheduler": self.scheduler,
            "dask_results": self.dask_results,
            "domain_base": self.domain_base,
            "network": self.network,
            "limits": {k: getattr(self.limits, k) for k in LIMIT_KEYS},
            "metrics": self.metrics,
            "storage": {"map_budget_mb": self.map_budget_bytes / 1e6},
            "sequences": [_plain(s.__dict__) for s in self.sequences],
            "algorithms": [_plain(a.__dict__) for a in self.algorithms],
        }


def _plain(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in d.items()}


# ---------------------------------------------------------------------------------------------
# Loading


def load_config(path: str | Path) -> BenchmarkConfig:
    """Reads and checks a benchmark YAML file; raises ConfigError with one line on any problem."""
    path = Path(path)
    label = str(path)
    if not path.exists() and not path.is_symlink():
        raise ConfigError(f"{label}: config file not found")
    check_input(path, "config file", error=ConfigError)  # a FIFO would block the read
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{label}: cannot read config file ({_one_line(exc)})") from None
    data = load_yaml(text, label, ConfigError)
    return parse_config(data, base_dir=path.resolve().parent, label=label, source=path.resolve())


def parse_config(
    data: Any, base_dir: Path, label: str = "config", source: Path | None = None
) -> BenchmarkConfig:
    """Checks an already-parsed mapping (tests and code build configs this way too)."""
    if data is None:
        data = {}
    top = _mapping(data, label, "top level")
    _known_keys(top, TOP_KEYS, label, "top level")
    if "sequences" not in top:
        raise ConfigError(f"{label}: missing key 'sequences' at top level")
    if "algorithms" not in top:
        raise ConfigError(f"{label}: missing key 'algorithms' at top level")

    domain_base = _domain_base(top, label)
    network = _choice(top.get("network", NETWORK_LOOPBACK), NETWORK_MODES, label, "network")
    cfg = BenchmarkConfig(
        source=source,
        iterations=_positive_int(top.get("iterations", 3), label, "iterations"),
        jobs=_positive_int(top.get("jobs", 2), label, "jobs"),
        rate=_non_negative(top.get("rate", 0.0), label, "rate"),
        # A scheduler address only makes sense for Dask, as on the command line.
        executor=_choice(
            top.get("executor", "dask" if top.get("scheduler") else "local"),
            EXECUTORS,
            label,
            "executor",
        ),
        scheduler=_scheduler(top.get("scheduler"), label, "scheduler"),
        dask_results=_choice(top.get("dask_results", "auto"), DASK_RESULTS, label, "dask_results"),
        domain_base=domain_base,
        network=network,
        limits=_limits(top.get("limits"), label),
        metrics=_metrics(top.get("metrics"), label),
        map_budget_bytes=_map_budget(top.get("storage"), label),
        sequences=_sequences(top["sequences"], base_dir, label),
        algorithms=_algorithms(top["algorithms"], base_dir, label, network),
        max_runs=_positive_int(top.get("max_runs", DEFAULT_MAX_RUNS), label, "max_runs"),
    )
    _check_domains(cfg, label)
    _check_run_count(cfg, label)
    return cfg


def _domain_base(top: dict[str, Any], label: str) -> int:
    """The env variable wins so that a shared host can move every benchmark to its own range."""
    env = os.environ.get(DOMAIN_BASE_ENV)
    if env is not None and env.strip():
        try:
            return int(env)
        except ValueError:
            raise ConfigError(f"{DOMAIN_BASE_ENV}={env!r}: must be an integer") from None
    value = top.get("domain_base", DEFAULT_DOMAIN_BASE)
    return int_in(value, 0, DOMAIN_ID_MAX, label, "domain_base")


def _check_domains(cfg: BenchmarkConfig, label: str) -> None:
    if not 0 <= cfg.domain_base <= DOMAIN_ID_MAX:
        raise ConfigError(f"{label}: domain_base {cfg.domain_base} is outside 0..{DOMAIN_ID_MAX}")
    if cfg.executor == "local" and cfg.domain_base + cfg.jobs - 1 > DOMAIN_ID_MAX:
        raise ConfigError(
            f"{label}: domain_base {cfg.domain_base} + jobs {cfg.jobs} exceeds the highest safe"
            f" ROS_DOMAIN_ID {DOMAIN_ID_MAX}"
        )


def _check_run_count(cfg: BenchmarkConfig, label: str) -> None:
    """Counted, not expanded: the product is arithmetic however large the iterations are."""
    runs = cfg.run_count()
    if runs > cfg.max_runs:
        iterations = sorted({cfg.iterations_of(a) for a in cfg.algorithms})
        per_alg = "/".join(f"{i:,}" for i in iterations)
        raise ConfigError(
            f"{label}: the matrix has {runs:,} runs ({len(cfg.sequences)} sequences x"
            f" {len(cfg.algorithms)} algorithms x {per_alg} iterations), more than max_runs"
            f" {cfg.max_runs:,}"
        )


def _limits(value: Any, label: str) -> Limits:
    if value is None:
        return Limits()
    section = _mapping(value, label, "limits")
    _known_keys(section, LIMIT_KEYS, label, "limits")
    kwargs = {k: _positive_float(v, label, f"limits.{k}") for k, v in section.items()}
    return Limits(**kwargs)


def _map_budget(value: Any, label: str) -> int:
    """storage.map_budget_mb (MB = 10^6 bytes, 0 = keep every map) as bytes."""
    if value is None:
        return DEFAULT_BUDGET_BYTES
    section = _mapping(value, label, "storage")
    _known_keys(section, STORAGE_KEYS, label, "storage")
    if "map_budget_mb" not in section:
        return DEFAULT_BUDGET_BYTES
    return int(round(_non_negative(section["map_budget_mb"], label, "storage.map_budget_mb") * 1e6))


def _metrics(value: Any, label: str) -> dict[str, dict[str, Any]]:
    """Every metric parameter is checked here, by the evaluator's own rules, so a typo fails
    before any run starts; the trajectory options get friendlier messages of their own."""
    if value is None:
        return {}
    section = _mapping(value, label, "metrics")
    _known_keys(section, METRIC_SECTIONS, label, "metrics")
    out: dict[str, dict[str, Any]] = {}
    for name, params in section.items():
        where = f"metrics.{name}"
        params = _mapping(params if params is not None else {}, label, where)
        for key, v in params.items():
            if not isinstance(key, str):
                raise ConfigError(f"{label}: {where}: keys must be strings, got {key!r}")
            if v is not None and not isinstance(v, (int, float, str, bool, list)):
                raise ConfigError(f"{label}: {where}.{key} must be a number, string or list")
        if name == "ate":
            _known_keys(params, ATE_KEYS, label, where)
            if "alignment" in params:
                _choice(params["alignment"], ATE_ALIGNMENTS, label, f"{where}.alignment")
            if "max_gap_s" in params:
                params["max_gap_s"] = _positive_float(
                    params["max_gap_s"], label, f"{where}.max_gap_s"
                )
        out[name] = dict(params)
    from slam_bench.metrics.evaluate import check_params

    try:
        check_params(out)
    except ConfigError as exc:
        raise ConfigError(f"{label}: metrics: {exc}") from None
    return out


def _sequences(value: Any, base_dir: Path, label: str) -> list[SequenceConfig]:
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{label}: 'sequences' must be a non-empty list")
    out: list[SequenceConfig] = []
    for i, item in enumerate(value):
        where = f"sequences[{i}]"
        entry = _mapping(item, label, where)
        name = _name(entry, label, where, top_level=True)
        where = f"sequences[{i}] ({name})"
        _known_keys(entry, SEQUENCE_KEYS, label, where)
        has_path, has_synth = "path" in entry, "synthetic" in entry
        if has_path == has_synth:
            raise ConfigError(f"{label}: {where} needs exactly one of 'path' or 'synthetic'")
        synthetic = None
        path = None
        if has_synth:
            synthetic = _synthetic_options(entry["synthetic"], label, where)
        else:
            path = _existing_path(entry["path"], base_dir, label, f"{where}.path")
        duration = entry.get("duration")
        out.append(
            SequenceConfig(
                name=name,
                path=path,
                synthetic=synthetic,
                preset=_preset(entry.get("preset"), label, f"{where}.preset"),
                topics=_str_map(entry.get("topics"), TOPIC_KEYS, label, f"{where}.topics"),
                frames=_str_map(entry.get("frames"), FRAME_KEYS, label, f"{where}.frames"),
                reference=_opt_path(entry.get("reference"), base_dir, label, f"{where}.reference"),
                relations=_opt_path(entry.get("relations"), base_dir, label, f"{where}.relations"),
                floorplan=_opt_path(entry.get("floorplan"), base_dir, label, f"{where}.floorplan"),
                start_offset=_non_negative(
                    entry.get("start_offset", 0.0), label, f"{where}.start_offset"
                ),
                duration=None
                if duration is None
                else _positive_float(duration, label, f"{where}.duration"),
            )
        )
    _unique([s.name for s in out], label, "sequences")
    return out


def _preset(value: Any, label: str, key: str) -> str | None:
    name = _opt_str(value, label, key)
    if name is not None:
        from slam_bench.datasets.presets import PRESETS

        _choice(name, tuple(PRESETS), label, key)
    return name


def _synthetic_options(value: Any, label: str, where: str) -> dict[str, Any]:
    """Checked by the generator's own parser now, so a typo fails before anything runs."""
    from dataclasses import fields

    from slam_bench.datasets.synthetic import SyntheticOptions

    options = _mapping(value if value is not None else {}, label, f"{where}.synthetic")
    _known_keys(
        options, tuple(f.name for f in fields(SyntheticOptions)), label, f"{where}.synthetic"
    )
    try:
        SyntheticOptions.from_dict(dict(options))
    except (ConfigError, TypeError, ValueError) as exc:
        message = str(exc)
        if message.startswith("synthetic"):  # the generator names the key from 'synthetic'
            raise ConfigError(f"{label}: {where}.{message}") from None
        raise ConfigError(f"{label}: {where}.synthetic: {message}") from None
    return dict(options)


def _algorithms(
    value: Any, base_dir: Path, label: str, network: str = NETWORK_LOOPBACK
) -> list[AlgorithmSpec]:
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{label}: 'algorithms' must be a non-empty list")
    out: list[AlgorithmSpec] = []
    for i, item in enumerate(value):
        where = f"algorithms[{i}]"
        if isinstance(item, str):  # shorthand: "- tiny_slam" is a builtin by name
            item = {"name": item, "builtin": item}
        entry = _mapping(item, label, where)
        name = _name(entry, label, where)
        where = f"algorithms[{i}] ({name})"
        _known_keys(entry, ALGORITHM_KEYS, label, where)
        has_builtin, has_command = "builtin" in entry, "command" in entry
        if has_builtin == has_command:
            raise ConfigError(f"{label}: {where} needs exactly one of 'builtin' or 'command'")
        builtin = None
        if has_builtin:
            builtin = _opt_str(entry["builtin"], label, f"{where}.builtin")
            command = _builtin_command(builtin, label, f"{where}.builtin")
        else:
            command = _command(entry["command"], base_dir, label, f"{where}.command")
        pose = _str_map(entry.get("pose"), POSE_KEYS, label, f"{where}.pose")
        pose_type = pose.get("type", POSE_TYPES[0])
        _choice(pose_type, POSE_TYPES, label, f"{where}.pose.type")
        params = _parameters(entry.get("parameters"), label, f"{where}.parameters")
        out.append(
            AlgorithmSpec(
                name=name,
                command=command,
                builtin=builtin,
                parameters=dict(params),
                remappings=_str_map(entry.get("remappings"), None, label, f"{where}.remappings"),
                pose_topic=pose.get("topic", Topics.POSE),
                pose_type=pose_type,
                map_topic=_opt_str(entry.get("map_topic"), label, f"{where}.map_topic")
                or Topics.MAP,
                final_trajectory_topic=_opt_str(
                    entry.get("final_trajectory_topic"), label, f"{where}.final_trajectory_topic"
                )
                or Topics.FINAL_TRAJECTORY,
                env=_algorithm_env(entry.get("env"), label, f"{where}.env", network),
                iterations=(
                    None
                    if entry.get("iterations") is None
                    else _positive_int(entry["iterations"], label, f"{where}.iterations")
                ),
            )
        )
    _unique([a.name for a in out], label, "algorithms")
    return out


def _parameters(value: Any, label: str, where: str) -> dict[str, Any]:
    """Checked by the rules the parameters file is written with, so a value ROS cannot take
    fails now rather than after the runs are prepared."""
    params = _mapping(value or {}, label, where)
    try:
        check_parameters(params)
    except ConfigError as exc:
        raise ConfigError(f"{label}: {where}: {exc}") from None
    return params


def _algorithm_env(value: Any, label: str, where: str, network: str) -> dict[str, str]:
    env = _str_map(value, None, label, where, coerce=True)
    if network == NETWORK_LOOPBACK:
        for key in env:
            if widens_discovery(key):
                raise ConfigError(
                    f"{label}: {where}.{key}: DDS discovery settings are not"
                    " passed to runs (they could reach other machines); set"
                    " 'network: inherit' to use them"
                )
    return env


def _builtin_command(name: str | None, label: str, where: str) -> list[str]:
    from slam_bench.orchestration import builtins

    known = tuple(builtins.BUILTINS)
    if name not in known:
        raise ConfigError(
            f"{label}: {where}: unknown builtin {name!r}{_suggest(name or '', known)}"
            f" (builtins: {', '.join(known)})"
        )
    return list(builtins.builtin_command(name))


def _command(value: Any, base_dir: Path, label: str, where: str) -> list[str]:
    if isinstance(value, str):
        argv = shlex.split(value)
    elif isinstance(value, list) and all(isinstance(a, (str, int, float)) for a in value):
        argv = [str(a) for a in value]
    else:
        raise ConfigError(f"{label}: {where} must be a list of strings (argv) or a string")
    if not argv:
        raise ConfigError(f"{label}: {where} is empty")
    exe = argv[0]
    if "/" in exe:
        p = Path(os.path.expanduser(exe))
        p = p if p.is_absolute() else base_dir / p
        if not p.is_file():
            raise ConfigError(f"{label}: {where}: executable '{exe}' not found ({p})")
        if not os.access(p, os.X_OK):
            raise ConfigError(f"{label}: {where}: '{exe}' is not executable ({p})")
        argv[0] = str(p)
    elif shutil.which(exe) is None:
        raise ConfigError(f"{label}: {where}: executable '{exe}' not found on PATH")
    return argv


# ---------------------------------------------------------------------------------------------
# Small checkers: each raises one ConfigError line naming the file and the key.


def _known_keys(section: dict[str, Any], allowed: tuple[str, ...], label: str, where: str) -> None:
    for key in section:
        if key not in allowed:
            raise ConfigError(
                f"{label}: unknown key '{key}' in {where}{_suggest(str(key), allowed)}"
            )


def _suggest(word: str, choices: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _mapping(value: Any, label: str, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(f"{label}: {where} must be a mapping, got {_kind(value)}")
    return value


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    return {
        list: "a list",
        str: "a string",
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        dict: "a mapping",
    }.get(type(value), type(value).__name__)


def _name(entry: dict[str, Any], label: str, where: str, top_level: bool = False) -> str:
    """`top_level`: the name becomes a folder at the top of the results folder (a sequence),
    where it must not be one of the names the results folder itself uses."""
    if "name" not in entry:
        raise ConfigError(f"{label}: {where} is missing 'name'")
    name = entry["name"]
    if isinstance(name, str) and len(name) > NAME_MAX_LEN:
        raise ConfigError(
            f"{label}: {where}.name is {len(name)} characters long, more than {NAME_MAX_LEN}"
            " (it becomes a folder name)"
        )
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        raise ConfigError(
            f"{label}: {where}.name {name!r} must be letters, digits, '_', '-' or"
            " '.' (it becomes a folder name)"
        )
    if top_level and layout.is_reserved_top_level(name):
        raise ConfigError(
            f"{label}: {where}.name {name!r} is reserved: the results folder"
            f" holds {', '.join(sorted(layout.RESERVED_TOP_LEVEL))} beside the"
            " sequence folders"
        )
    return name


def _unique(names: list[str], label: str, section: str) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ConfigError(f"{label}: duplicate name '{n}' in {section}")
        seen.add(n)


def _positive_int(value: Any, label: str, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{label}: {key} must be a positive integer, got {value!r}")
    return value


def int_in(value: Any, lo: int, hi: int, label: str, key: str) -> int:
    """An integer in lo..hi (bool refused); public because the service's settings check theirs
    with the same words."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ConfigError(f"{label}: {key} must be an integer in {lo}..{hi}, got {value!r}")
    return value


def _number(value: Any, label: str, key: str) -> float:
    """Finite: no rate, gap, offset or limit of this config means anything as NaN or inf."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{label}: {key} must be a number, got {_kind(value)} {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{label}: {key} must be a finite number, got {value!r}")
    return float(value)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _positive_float(value: Any, label: str, key: str) -> float:
    v = _number(value, label, key)
    if not v > 0:
        raise ConfigError(f"{label}: {key} must be > 0, got {value!r}")
    return v


def _non_negative(value: Any, label: str, key: str) -> float:
    v = _number(value, label, key)
    if v < 0:
        raise ConfigError(f"{label}: {key} must be >= 0, got {value!r}")
    return v


def _choice(value: Any, choices: tuple[str, ...], label: str, key: str) -> str:
    if value not in choices:
        raise ConfigError(
            f"{label}: {key} must be one of {', '.join(choices)}, got {value!r}"
            f"{_suggest(str(value), choices)}"
        )
    return value


def _scheduler(value: Any, label: str, key: str) -> str | None:
    """A Dask address, `[scheme://]host:port`: checked here because distributed answers a
    malformed one with a bare ValueError, or a 20 s connect timeout for port 99999."""
    address = _opt_str(value, label, key)
    if address is None:
        return None
    m = SCHEDULER_RE.match(address)
    if m is None or not 1 <= int(m.group("port")) <= 65535:
        raise ConfigError(
            f"{label}: {key} {address!r} is not a Dask scheduler address"
            f" ([{'|'.join(DASK_SCHEMES)}://]host:port, port 1..65535, e.g. tcp://10.0.0.5:8786)"
        )
    return address


def _opt_str(value: Any, label: str, key: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{label}: {key} must be a non-empty string, got {value!r}")
    return value


def _str_map(
    value: Any, allowed: tuple[str, ...] | None, label: str, where: str, coerce: bool = False
) -> dict[str, str]:
    if value is None:
        return {}
    section = _mapping(value, label, where)
    if allowed is not None:
        _known_keys(section, allowed, label, where)
    out: dict[str, str] = {}
    for k, v in section.items():
        if coerce and isinstance(v, (int, float, bool)):
            v = str(v).lower() if isinstance(v, bool) else str(v)
        if not isinstance(k, str) or not isinstance(v, str) or not v:
            raise ConfigError(f"{label}: {where}.{k} must be a non-empty string, got {v!r}")
        out[k] = v
    return out


def _resolve(value: Any, base_dir: Path, label: str, key: str) -> Path:
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{label}: {key} must be a path string, got {value!r}")
    p = Path(os.path.expanduser(value))
    return p if p.is_absolute() else (base_dir / p)


def _existing_path(
    value: Any, base_dir: Path, label: str, key: str, allow_dir: bool = True
) -> Path:
    p = _resolve(value, base_dir, label, key)
    if not p.exists():
        raise ConfigError(f"{label}: {key}: '{value}' does not exist ({p})")
    try:  # a FIFO would block the reader that opens it, later and silently
        check_input(p, "input", allow_dir=allow_dir, error=ConfigError)
    except ConfigError as exc:
        raise ConfigError(f"{label}: {key}: {exc}") from None
    return p


def _opt_path(value: Any, base_dir: Path, label: str, key: str) -> Path | None:
    return None if value is None else _existing_path(value, base_dir, label, key, allow_dir=False)
