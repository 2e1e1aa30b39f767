"""The benchmark configuration (YAML), read and checked against config_schema.py.

Every mistake a user can make in the file (a typo in a key, a wrong type, two sequences with
the same name, a SLAM executable that is not installed) is caught here, before anything runs,
as one ConfigError line naming the file and the key. Relative paths are relative to the file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from slam_bench.core.input_files import check_input
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.orchestration import config_values
from slam_bench.orchestration.config_schema import (
    DEFAULT_DOMAIN_BASE,
    DEFAULT_MAX_RUNS,
    DOMAIN_BASE_ENV,
    DOMAIN_ID_MAX,
    EXECUTORS,
    BenchmarkConfig,
    SequenceConfig,
)

__all__ = [
    "DEFAULT_DOMAIN_BASE",
    "DEFAULT_MAX_RUNS",
    "DOMAIN_BASE_ENV",
    "DOMAIN_ID_MAX",
    "EXECUTORS",
    "BenchmarkConfig",
    "SequenceConfig",
    "int_in",
    "load_config",
    "parse_config",
]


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
        raise ConfigError(
            f"{label}: cannot read config file ({config_values.one_line(exc)})"
        ) from None
    data = load_yaml(text, label, ConfigError)
    return parse_config(data, base_dir=path.resolve().parent, label=label, source=path.resolve())


def parse_config(
    data: Any, base_dir: Path, label: str = "config", source: Path | None = None
) -> BenchmarkConfig:
    """Checks an already-parsed mapping (tests and code build configs this way too)."""
    if data is None:
        data = {}
    context = {"base_dir": base_dir, "domain_base_env": os.environ.get(DOMAIN_BASE_ENV)}
    try:
        cfg = BenchmarkConfig.model_validate(data, context=context)
    except ValidationError as exc:
        raise config_values.config_error(exc, data, label) from None
    cfg._source = source
    return cfg


def int_in(value: Any, lo: int, hi: int, label: str, key: str) -> int:
    """An integer in lo..hi (bool refused); public because the service's settings check theirs
    with the same words."""
    return int(config_values.cli_check(config_values.int_in(lo, hi), value, label, key))
