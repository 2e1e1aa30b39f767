"""The gate's thresholds file: how much worse the candidate may be, per metric.

    alpha: 0.05                  # significance level (optional)
    thresholds:
      - metric: ate_rmse         # a compared key (dotted path into metrics/resources.json)
        relative: 0.10           # worse by more than 10 % of the baseline mean fails ...
        absolute: 0.02           # ... unless within 0.02 (both given: the larger allowance)
      - metric: cpu_seconds
        algorithm: tiny_slam     # only this algorithm (also: sequence; both: that cell)
        relative: 0.5
        significant: true        # fail only when the difference is also significant
      - metric: harness_cpu_seconds
        direction: lower         # needed where the metric has no known better side

Each check is one (sequence, algorithm, metric); the most specific entry that matches it
applies (sequence + algorithm, then algorithm, then sequence, then neither), so a file can set a
general limit and loosen it for one noisy algorithm. Every mistake is one ConfigError line
naming the file and the key, like the benchmark config (orchestration/config.py).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from slam_bench.compare.keys import HIGHER, LOWER, info
from slam_bench.compare.significance import ALPHA
from slam_bench.core.input_files import check_input
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError

__all__ = ["Threshold", "Thresholds", "load_thresholds", "parse_thresholds"]

TOP_KEYS = ("alpha", "thresholds")
ENTRY_KEYS = ("metric", "sequence", "algorithm", "absolute", "relative", "direction", "significant")
DIRECTIONS = (LOWER, HIGHER)


@dataclass(frozen=True)
class Threshold:
    metric: str
    direction: str | None  # LOWER or HIGHER: which way is better (None: to be refused, below)
    absolute: float | None = None  # allowed worsening in the metric's units
    relative: float | None = None  # allowed worsening as a fraction of the baseline mean
    sequence: str | None = None
    algorithm: str | None = None
    significant: bool = False  # also require a significant difference to fail
    where: str = ""  # "FILE: thresholds[i]", for messages

    @property
    def specificity(self) -> int:
        return (2 if self.algorithm is not None else 0) + (1 if self.sequence is not None else 0)

    def matches(self, sequence: str, algorithm: str, metric: str) -> bool:
        return (
            self.metric == metric
            and self.sequence in (None, sequence)
            and self.algorithm in (None, algorithm)
        )

    def allowance(self, baseline_mean: float) -> float:
        """How much worse than the baseline mean the candidate mean may be."""
        limits = []
        if self.absolute is not None:
            limits.append(self.absolute)
        if self.relative is not None:
            limits.append(self.relative * abs(baseline_mean))
        return max(limits)

    def describe(self) -> str:
        parts = []
        if self.relative is not None:
            parts.append(f"{self.relative * 100:g} %")
        if self.absolute is not None:
            parts.append(f"{self.absolute:g}")
        better = "lower" if self.direction == LOWER else "higher"  # checked: never None
        sig = ", and significant" if self.significant else ""
        return f"worse by at most {' or '.join(parts)} ({better} is better{sig})"


@dataclass(frozen=True)
class Thresholds:
    source: Path | None
    entries: tuple[Threshold, ...] = ()
    alpha: float = ALPHA

    def for_check(self, sequence: str, algorithm: str, metric: str) -> Threshold | None:
        found = [t for t in self.entries if t.matches(sequence, algorithm, metric)]
        return max(found, key=lambda t: t.specificity) if found else None

    @property
    def metrics(self) -> list[str]:
        return list(dict.fromkeys(t.metric for t in self.entries))

    def check_names(self, metrics: set[str], sequences: set[str], algorithms: set[str]) -> None:
        """A metric, sequence or algorithm that neither results folder has is a typo."""
        for t in self.entries:
            for key, value, known in (
                ("metric", t.metric, metrics),
                ("sequence", t.sequence, sequences),
                ("algorithm", t.algorithm, algorithms),
            ):
                if value is not None and value not in known:
                    close = difflib.get_close_matches(value, sorted(known), n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise ConfigError(
                        f"{t.where}.{key}: {value!r} is in neither results folder{hint}"
                    )
        self.check_directions()

    def check_directions(self) -> None:
        """A metric without a known better side needs `direction` (checked after the names,
        so a misspelt metric is reported as such, not as a missing direction)."""
        for t in self.entries:
            if t.direction is None:
                raise ConfigError(
                    f"{t.where}.direction: {t.metric!r} has no known better side:"
                    " say 'direction: lower' or 'direction: higher'"
                )


def load_thresholds(path: str | Path) -> Thresholds:
    path = Path(path)
    label = str(path)
    check_input(path, "thresholds file", error=ConfigError)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{label}: cannot read thresholds file ({exc})") from None
    return parse_thresholds(load_yaml(text, label, ConfigError), label, path)


def parse_thresholds(
    data: Any, label: str = "thresholds", source: Path | None = None
) -> Thresholds:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{label}: expected a mapping with 'thresholds' at the top level")
    _known(data, TOP_KEYS, label, "top level")
    alpha = ALPHA
    if "alpha" in data:
        alpha = _number(data["alpha"], f"{label}: alpha")
        if not 0 < alpha < 1:
            raise ConfigError(f"{label}: alpha must be between 0 and 1, got {alpha!r}")
    entries = data.get("thresholds", [])
    if not isinstance(entries, list):
        raise ConfigError(f"{label}: thresholds must be a list of entries")
    parsed = [_entry(e, f"{label}: thresholds[{i}]") for i, e in enumerate(entries)]
    seen: dict[tuple[str, str | None, str | None], str] = {}
    for t in parsed:
        key = (t.metric, t.sequence, t.algorithm)
        if key in seen:
            raise ConfigError(
                f"{t.where}: the same metric, sequence and algorithm as {seen[key].split(': ')[-1]}"
            )
        seen[key] = t.where
    return Thresholds(source, tuple(parsed), alpha)


def _entry(entry: Any, where: str) -> Threshold:
    if not isinstance(entry, dict):
        raise ConfigError(f"{where} must be a mapping, got {type(entry).__name__}")
    _known(entry, ENTRY_KEYS, where, "entry")
    if "metric" not in entry:
        raise ConfigError(f"{where} is missing 'metric'")
    metric = _name(entry["metric"], f"{where}.metric")
    if "absolute" not in entry and "relative" not in entry:
        raise ConfigError(f"{where} needs a limit: 'absolute' and/or 'relative'")
    absolute = relative = None
    if "absolute" in entry:
        absolute = _non_negative(entry["absolute"], f"{where}.absolute")
    if "relative" in entry:
        relative = _non_negative(entry["relative"], f"{where}.relative")
    direction = entry.get("direction", info(metric).direction)
    if direction is not None and direction not in DIRECTIONS:
        raise ConfigError(
            f"{where}.direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}"
        )
    significant = entry.get("significant", False)
    if not isinstance(significant, bool):
        raise ConfigError(f"{where}.significant must be true or false, got {significant!r}")
    return Threshold(
        metric=metric,
        direction=direction,
        absolute=absolute,
        relative=relative,
        sequence=_name(entry["sequence"], f"{where}.sequence") if "sequence" in entry else None,
        algorithm=(
            _name(entry["algorithm"], f"{where}.algorithm") if "algorithm" in entry else None
        ),
        significant=significant,
        where=where,
    )


def _known(mapping: dict, allowed: tuple[str, ...], where: str, what: str) -> None:
    for key in mapping:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"{where}: unknown key {key!r} in {what}{hint}")


def _name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{where} must be a non-empty string, got {value!r}")
    return value


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _non_negative(value: Any, where: str) -> float:
    v = _number(value, where)
    if v < 0:
        raise ConfigError(f"{where} must be >= 0, got {value!r}")
    return v
