"""The service's settings: DIR/service.yaml (all keys optional) over the defaults.

DIR is the one folder the service owns: the sequence library, uploads, jobs with their results
folders, the jobs database and the credentials. The file is checked like a benchmark config:
an unknown key or a wrong type is one line naming the file and the key.
"""

from __future__ import annotations

import difflib
import ipaddress
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slam_bench.core.input_files import check_input
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import (
    DEFAULT_DOMAIN_BASE,
    DOMAIN_ID_MAX,
    int_in,
    parse_config,
)

__all__ = ["SETTINGS_FILE", "READS", "ServiceSettings", "load_settings"]

SETTINGS_FILE = "service.yaml"
READS = ("open", "closed")  # open: anyone who reaches the port may read; closed: log in first
KEYS = (
    "max_jobs",
    "max_runs_per_job",
    "max_runs",
    "reads",
    "upload_limit_mb",
    "min_free_mb",
    "domain_base",
    "library",
    "algorithms",
    "secure_cookies",
    "trusted_proxies",
)
# A job's matrix is counted against this before anything is expanded (labels, the job store,
# snapshots all grow with it); MAX_RUNS_LIMIT bounds what an administrator may allow.
DEFAULT_JOB_RUNS = 1000
MAX_RUNS_LIMIT = 100_000
ALGORITHM_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


@dataclass(frozen=True)
class ServiceSettings:
    data: Path  # DIR
    max_jobs: int = 1  # jobs running at once; the rest wait in the queue
    max_runs_per_job: int = 2  # a job's `jobs:` (runs at once) is capped to this
    max_runs: int = DEFAULT_JOB_RUNS  # runs in one job's matrix (sequences x algorithms x it.)
    reads: str = "open"
    upload_limit_mb: float = 2048.0
    min_free_mb: float = 1024.0  # an upload that would leave less free is refused
    domain_base: int = DEFAULT_DOMAIN_BASE  # where every job's ROS_DOMAIN_ID lease starts
    library: Path | None = None  # default DIR/library
    # Configured commands, each a config-file `algorithms[]` entry with `command:`; only the
    # administrator can name an executable, a submitted job picks one by name.
    algorithms: list[dict[str, Any]] = field(default_factory=list)
    secure_cookies: bool = False  # true behind a TLS reverse proxy: cookies only over https
    # Addresses (or networks) of reverse proxies whose X-Forwarded-For/-Proto are believed;
    # from anyone else they are ignored, so a client cannot pick the address it is throttled by.
    trusted_proxies: tuple[str, ...] = ()

    @property
    def library_dir(self) -> Path:
        return self.library if self.library is not None else self.data / "library"

    @property
    def uploads_dir(self) -> Path:
        return self.data / "uploads"

    @property
    def jobs_dir(self) -> Path:
        return self.data / "jobs"

    @property
    def upload_limit_bytes(self) -> int:
        return int(self.upload_limit_mb * 2**20)

    @property
    def min_free_bytes(self) -> int:
        return int(self.min_free_mb * 2**20)


def load_settings(data: Path) -> ServiceSettings:
    """DIR/service.yaml checked, or the defaults when there is none."""
    data = Path(data).resolve()
    path = data / SETTINGS_FILE
    if not path.exists():
        return ServiceSettings(data=data)
    check_input(path, "service settings", error=ConfigError)
    label = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{label}: cannot read ({exc})") from None
    doc = load_yaml(text, label, ConfigError) or {}
    if not isinstance(doc, dict):
        raise ConfigError(f"{label}: must be a mapping")
    for key in doc:
        if key not in KEYS:
            close = difflib.get_close_matches(str(key), KEYS, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ConfigError(f"{label}: unknown key '{key}'{hint}")
    kw: dict[str, Any] = {}
    for key in ("max_jobs", "max_runs_per_job"):
        if key in doc:
            kw[key] = int_in(doc[key], 1, 64, label, key)
    if "max_runs" in doc:
        kw["max_runs"] = int_in(doc["max_runs"], 1, MAX_RUNS_LIMIT, label, "max_runs")
    if "trusted_proxies" in doc:
        kw["trusted_proxies"] = _proxies(doc["trusted_proxies"], label)
    if "domain_base" in doc:
        kw["domain_base"] = int_in(doc["domain_base"], 0, DOMAIN_ID_MAX, label, "domain_base")
    for key in ("upload_limit_mb", "min_free_mb"):
        if key in doc:
            kw[key] = _number(doc[key], label, key)
    if "reads" in doc:
        if doc["reads"] not in READS:
            raise ConfigError(
                f"{label}: reads must be one of {', '.join(READS)}, got {doc['reads']!r}"
            )
        kw["reads"] = doc["reads"]
    if "secure_cookies" in doc:
        if not isinstance(doc["secure_cookies"], bool):
            raise ConfigError(f"{label}: secure_cookies must be true or false")
        kw["secure_cookies"] = doc["secure_cookies"]
    if "library" in doc:
        if not isinstance(doc["library"], str) or not doc["library"]:
            raise ConfigError(f"{label}: library must be a folder path")
        lib = Path(doc["library"]).expanduser()
        kw["library"] = (lib if lib.is_absolute() else data / lib).resolve()
    if "algorithms" in doc:
        kw["algorithms"] = _algorithms(doc["algorithms"], label, data)
    return ServiceSettings(data=data, **kw)


def _algorithms(value: Any, label: str, data: Path) -> list[dict[str, Any]]:
    if not isinstance(value, list):
        raise ConfigError(f"{label}: algorithms must be a list of config-file algorithm entries")
    out = []
    for i, entry in enumerate(value):
        if not isinstance(entry, dict) or "command" not in entry:
            raise ConfigError(
                f"{label}: algorithms[{i}] must be a mapping with 'name' and"
                " 'command' (the built-ins need no entry)"
            )
        name = entry.get("name")
        if not isinstance(name, str) or not ALGORITHM_NAME_RE.fullmatch(name):
            raise ConfigError(
                f"{label}: algorithms[{i}].name {name!r} must be letters, digits, '_', '-' or '.'"
            )
        out.append(dict(entry))
    # Checked now by the config file's own rules (executable found, keys known), so a mistake
    # stops the service at start rather than every job that names the algorithm.
    parse_config(
        {"sequences": [{"name": "check", "synthetic": {}}], "algorithms": out},
        base_dir=data,
        label=label,
    )
    return out


def _proxies(value: Any, label: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ConfigError(f"{label}: trusted_proxies must be a list of IP addresses or networks")
    out = []
    for i, entry in enumerate(value):
        try:
            out.append(str(ipaddress.ip_network(str(entry), strict=False)))
        except ValueError:
            raise ConfigError(
                f"{label}: trusted_proxies[{i}] {entry!r} is not an IP address or network"
                " (such as 127.0.0.1 or 10.0.0.0/8)"
            ) from None
    return tuple(out)


def _number(value: Any, label: str, key: str) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not value > 0
        or value != value
        or value == float("inf")
    ):
        raise ConfigError(f"{label}: {key} must be a finite number > 0, got {value!r}")
    return float(value)
