"""A submitted job is a benchmark config mapping, checked by the config file's own loader.

There is no second validator: the mapping goes through orchestration.config.parse_config, the
function load_config uses for a YAML file, so a job is refused exactly where a config file
would be (same one-line messages, labelled `job`). Before that, the service applies what it
alone decides, because a job runs on the server with the server's rights:
- paths (`path`, `reference`, `relations`, `floorplan`) name `library/NAME` or `uploads/NAME`
  (the submitter's own) and become absolute paths there; anything else is refused;
- algorithms are built-ins or the administrator's configured commands, by name: a submitted
  `command:` or `env:` could run any program, so they are refused;
- where runs execute (`executor`, `scheduler`, `dask_results`, `network`) and which ROS
  domains they lease (`domain_base`) are the service's settings;
- how many runs a job may hold: `max_runs` is the service's (a job may ask for fewer), so the
  config's own count, made before anything is expanded, refuses a larger matrix;
- how deep the mapping nests (a config is a few levels; copying, checking and writing a deeper
  one would recurse without bound).
"""

from __future__ import annotations

import copy
from typing import Any

from slam_bench.errors import ConfigError, InputError
from slam_bench.orchestration.builtins import BUILTINS
from slam_bench.orchestration.config import BenchmarkConfig, parse_config
from slam_bench.service.library import Catalog
from slam_bench.service.paths import has_symlink_inside
from slam_bench.service.settings import ServiceSettings

__all__ = ["LABEL", "SERVICE_KEYS", "check_job", "run_labels", "scan_totals"]

LABEL = "job"
SERVICE_KEYS = ("executor", "scheduler", "dask_results", "network", "domain_base")
PATH_KEYS = ("path", "reference", "relations", "floorplan")
MAX_DEPTH = 32  # nesting of a job's mapping; a config file needs about 5
REFUSED_ALGORITHM_KEYS = ("command", "env")


def check_job(
    submitted: Any, user: str, settings: ServiceSettings, catalog: Catalog
) -> tuple[dict[str, Any], BenchmarkConfig]:
    """(the mapping to write as the job's config file, the checked config)."""
    if not isinstance(submitted, dict):
        raise ConfigError(f"{LABEL}: must be a mapping (the keys of a benchmark config file)")
    if _depth_over(submitted, MAX_DEPTH):
        raise ConfigError(f"{LABEL}: nested more than {MAX_DEPTH} levels deep")
    data = copy.deepcopy(submitted)
    for key in SERVICE_KEYS:
        if key in data:
            raise ConfigError(f"{LABEL}: '{key}' is set by the service, not by a job")
    jobs = data.get("jobs")
    if isinstance(jobs, int) and not isinstance(jobs, bool) and jobs > settings.max_runs_per_job:
        raise ConfigError(
            f"{LABEL}: jobs {jobs} is more than this service allows at once per"
            f" job ({settings.max_runs_per_job})"
        )
    data.setdefault("jobs", min(2, settings.max_runs_per_job))
    runs = data.get("max_runs")
    if isinstance(runs, int) and not isinstance(runs, bool) and runs > settings.max_runs:
        raise ConfigError(
            f"{LABEL}: max_runs {runs} is more than this service allows in one job"
            f" ({settings.max_runs})"
        )
    data.setdefault("max_runs", settings.max_runs)
    if isinstance(data.get("sequences"), list):
        data["sequences"] = [
            _sequence(s, i, user, catalog) for i, s in enumerate(data["sequences"])
        ]
    if isinstance(data.get("algorithms"), list):
        configured = {a["name"]: a for a in settings.algorithms}
        data["algorithms"] = [
            _algorithm(a, i, configured) for i, a in enumerate(data["algorithms"])
        ]
    data["domain_base"] = settings.domain_base
    config = parse_config(data, base_dir=settings.data, label=LABEL)
    return data, config


def _depth_over(value: Any, limit: int) -> bool:
    """Walked with a stack of its own: the check must not recurse as deep as the input."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list)):
            if depth > limit:
                return True
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)
    return False


def _sequence(entry: Any, i: int, user: str, catalog: Catalog) -> Any:
    if not isinstance(entry, dict):
        return entry  # parse_config names the problem
    out = dict(entry)
    for key in PATH_KEYS:
        value = out.get(key)
        if value is None:
            continue
        if not isinstance(value, str):
            raise ConfigError(
                f"{LABEL}: sequences[{i}].{key} must be 'library/NAME' or"
                f" 'uploads/NAME', got {value!r}"
            )
        try:
            path = catalog.resolve(value, user)
        except InputError as exc:  # PathRefused: reported as the config's error
            raise ConfigError(f"{LABEL}: sequences[{i}].{key}: {exc}") from None
        if not path.exists():  # said here, in the client's terms, not the server's paths
            raise ConfigError(
                f"{LABEL}: sequences[{i}].{key}: {value!r} does not exist (not"
                " in the library, nor among your uploads)"
            )
        if path.is_dir() and has_symlink_inside(path) is not None:
            raise ConfigError(
                f"{LABEL}: sequences[{i}].{key}: {value!r} refused: the folder"
                " holds a symlink (it could point anywhere on the server)"
            )
        out[key] = str(path)
    return out


def _algorithm(entry: Any, i: int, configured: dict[str, dict[str, Any]]) -> Any:
    if isinstance(entry, str):
        if entry in BUILTINS or entry not in configured:
            return entry  # a built-in by name (parse_config names an unknown one)
        return copy.deepcopy(configured[entry])
    if not isinstance(entry, dict):
        return entry
    for key in REFUSED_ALGORITHM_KEYS:
        if key in entry:
            raise ConfigError(
                f"{LABEL}: algorithms[{i}].{key}: a job cannot set '{key}' (it would run a"
                " program of the submitter's choosing); use a built-in or one of the"
                f" configured algorithms: {', '.join(sorted(configured)) or 'none configured'}"
            )
    name = entry.get("name")
    if "builtin" not in entry and isinstance(name, str) and name in configured:
        merged = copy.deepcopy(configured[name])
        params = dict(merged.get("parameters") or {})
        params.update(entry.get("parameters") or {})
        merged.update({k: v for k, v in entry.items() if k != "parameters"})
        if params:
            merged["parameters"] = params
        return merged
    return dict(entry)


def scan_totals(config: BenchmarkConfig, catalog: Catalog) -> dict[str, int]:
    """Scans of each recorded sequence the catalog has described (for the runs' progress)."""
    out = {}
    for s in config.sequences:
        scans = catalog.scans_of(s.path) if s.path is not None else None
        if scans:
            out[s.name] = scans
    return out


def run_labels(config: BenchmarkConfig) -> list[str]:
    """Every run of the matrix, as the orchestrator labels them (sequence/algorithm/run-k)."""
    return [
        f"{s.name}/{a.name}/run-{k}"
        for s in config.sequences
        for a in config.algorithms
        for k in range(1, config.iterations_of(a) + 1)
    ]
