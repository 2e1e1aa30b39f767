"""Parameter sweeps of an algorithm entry (`sweep:`, `sweep_mode:`, `samples:`, `seed:`).

Each swept parameter is an Axis: a list of values, or a range `{from, to, step}` /
`{from, to, count, scale}` (in random mode also `{from, to[, scale]}`: a continuous draw). The
entry becomes one variant per combination (grid) or per seeded draw (random), each an ordinary
algorithm whose name depends on its own values only, so that a widened sweep keeps the names,
folders and run hashes of the variants it already had (--resume reuses them).

Sizes are counted before anything is built: a sweep of 10^9 combinations is refused by the
matrix bound without a list of 10^9 values ever existing.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from decimal import Decimal
from typing import Any

import numpy as np

from slam_bench.orchestration import config_values as v

__all__ = ["SCALES", "SWEEP_MODES", "Axis", "Sweep", "format_value", "parse_axes", "variant_name"]

SWEEP_MODES = ("grid", "random")
SCALES = ("linear", "log")
RANGE_KEYS = ("from", "to", "step", "count", "scale")
SIGNIFICANT = 12  # digits a generated float keeps: 0.1 + 2 * 0.1 is 0.3, not 0.30000000000000004
DRAW_SIGNIFICANT = 4  # digits of a continuous random draw (below the range's own resolution)
HASH_LEN = 8  # hex digits of the suffix that keeps a shortened name unique
SEPARATOR = "__"  # between the entry's name and each `parameter-value`
SAFE_WORD = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")  # a string value shown as it is
UNSAFE_CHAR = re.compile(r"[^A-Za-z0-9_.-]")

Scalar = bool | int | float | str


def clean(x: float) -> float:
    """A generated float as its shortest stable form (12 significant digits)."""
    return float(f"{x:.{SIGNIFICANT}g}")


@dataclass(frozen=True)
class Axis:
    """One swept parameter. `integer`: the values are integers (the built-in's parameter is
    one, or a step range has integer bounds and step)."""

    name: str
    values: tuple[Scalar, ...] | None = None  # a list as given
    lo: float = 0.0
    hi: float = 0.0
    step: Decimal | None = None
    count: int | None = None
    scale: str = "linear"
    integer: bool = False

    @property
    def kind(self) -> str:
        """`list`, `linear` or `log` (the report's x axis)."""
        return "list" if self.values is not None else self.scale

    def size(self) -> int | None:
        """How many values it has, counted; None for a continuous range (random mode)."""
        if self.values is not None:
            return len(self.values)
        if self.step is not None:
            return int((Decimal(repr(self.hi)) - Decimal(repr(self.lo))) // self.step) + 1
        return self.count

    def value_at(self, i: int) -> Scalar:
        """The i-th value, computed alone (no list of all values is built)."""
        if self.values is not None:
            return self.values[i]
        if self.step is not None:
            exact = Decimal(repr(self.lo)) + i * self.step
            return self._typed(float(exact))
        n = self.count or 1
        if n == 1 or i == 0:
            return self._typed(self.lo)
        if i == n - 1:
            return self._typed(self.hi)
        f = i / (n - 1)
        if self.scale == "log":
            return self._typed(self.lo * (self.hi / self.lo) ** f)
        return self._typed(self.lo + f * (self.hi - self.lo))

    def grid(self) -> list[Scalar]:
        """Every value, in order, each once (rounding to integers may merge neighbours)."""
        return list(dict.fromkeys(self.value_at(i) for i in range(self.size() or 0)))

    def draw(self, rng: np.random.Generator) -> Scalar:
        """One seeded draw: a value of a list or a discrete range, else uniform (log-uniform)
        over the range, kept to DRAW_SIGNIFICANT digits."""
        n = self.size()
        if n is not None:
            return self.value_at(int(rng.integers(n)))
        u = float(rng.random())
        if self.scale == "log":
            x = math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        else:
            x = self.lo + u * (self.hi - self.lo)
        if self.integer:
            return int(round(x))
        return float(f"{x:.{DRAW_SIGNIFICANT}g}")

    def _typed(self, x: float) -> Scalar:
        return int(round(x)) if self.integer else clean(x)


@dataclass(frozen=True)
class Sweep:
    """An entry's axes and how they combine."""

    axes: tuple[Axis, ...]
    mode: str = "grid"
    samples: int = 0
    seed: int = 0

    def count(self) -> int:
        """Variants before any is built (random: the draws; identical ones later run once)."""
        if self.mode == "random":
            return self.samples
        return math.prod(axis.size() or 0 for axis in self.axes)

    def assignments(self) -> Iterator[dict[str, Scalar]]:
        """Each variant's values, in order, each once. Random draws go sample by sample from
        one generator, so `samples: 20` begins with the variants of `samples: 10`."""
        seen: set[str] = set()
        for values in self._combinations():
            assignment = dict(zip((a.name for a in self.axes), values))
            key = _canonical(assignment)
            if key not in seen:
                seen.add(key)
                yield assignment

    def _combinations(self) -> Iterator[tuple[Scalar, ...]]:
        if self.mode == "grid":
            yield from itertools.product(*(axis.grid() for axis in self.axes))
            return
        rng = np.random.default_rng(self.seed)
        for _ in range(self.samples):
            yield tuple(axis.draw(rng) for axis in self.axes)

    def kinds(self) -> dict[str, str]:
        return {axis.name: axis.kind for axis in self.axes}


# ---------------------------------------------------------------------------------------------
# names


def _canonical(assignment: Mapping[str, Scalar]) -> str:
    return json.dumps(assignment, sort_keys=True, separators=(",", ":"))


def format_value(value: Scalar) -> tuple[str, bool]:
    """(text, exact): how a value reads in a name; exact False when the text loses something
    (a string with characters a folder name may not hold)."""
    if isinstance(value, bool):
        return ("true" if value else "false"), True
    if isinstance(value, int):
        return str(value), True
    if isinstance(value, float):
        return repr(value).replace("+", ""), True  # 1e+20 -> 1e20: '+' is no folder character
    safe = SAFE_WORD.fullmatch(value) and ".." not in value and SEPARATOR not in value
    if safe and value not in ("true", "false"):
        return value, True
    return UNSAFE_CHAR.sub("_", value).replace("..", "_") or "_", False


def variant_name(base: str, assignment: Mapping[str, Scalar]) -> str:
    """`tiny_slam__sigma_xy-0.05__quality-20`: the entry's name and each parameter-value, in
    the sweep's order, of the characters a folder name may hold (results/layout, the service's
    path rule: no '[', '=' or ','). Longer than NAME_MAX_LEN, or not exact: the parameters that
    fit and a hash of all values (`...__3fa2c1d0`), the same for the same values whatever
    else the sweep holds."""
    parts, exact = [], True
    for key, value in assignment.items():
        text, ok = format_value(value)
        key_ok = re.fullmatch(r"[A-Za-z0-9_]+", key) is not None and SEPARATOR not in key
        exact &= ok and key_ok
        parts.append(f"{key if key_ok else UNSAFE_CHAR.sub('_', key)}-{text}")
    full = SEPARATOR.join([base, *parts])
    if exact and len(full) <= v.NAME_MAX_LEN:
        return full
    digest = hashlib.sha256(_canonical(assignment).encode()).hexdigest()[:HASH_LEN]
    room = v.NAME_MAX_LEN - len(SEPARATOR) - HASH_LEN
    kept = base[:room]
    for part in parts:
        if len(kept) + len(SEPARATOR) + len(part) > room:
            break
        kept += SEPARATOR + part
    return f"{kept.rstrip('._-')}{SEPARATOR}{digest}"


# ---------------------------------------------------------------------------------------------
# the config's words


def parse_axes(
    value: Any, known: Mapping[str, Any] | None, owner: str, random: bool
) -> tuple[Axis, ...]:
    """`sweep:` checked; `known`: the built-in's parameters and defaults (None: an external
    command, whose parameters are not known). Raises config_values.Invalid naming the key."""
    section = v.mapping(value)
    if not section:
        raise v.Invalid(" is empty: name at least one parameter")
    axes = []
    for key, spec in section.items():
        if not isinstance(key, str) or not key:
            raise v.Invalid(f": parameter names must be non-empty strings, got {key!r}")
        default = None
        if known is not None:
            if key not in known:
                raise v.Invalid(
                    f".{key}: {owner} has no parameter {key!r}{v.suggest(key, tuple(known))}"
                )
            default = known[key]
            if not isinstance(default, (bool, int, float, str)):
                raise v.Invalid(f".{key}: {owner}'s {key} is not a number, string or boolean")
        axes.append(_axis(key, spec, default, random))
    return tuple(axes)


def _axis(key: str, spec: Any, default: Scalar | None, random: bool) -> Axis:
    if isinstance(spec, list):
        return Axis(key, values=_values(key, spec, default))
    if not isinstance(spec, dict):
        raise v.Invalid(
            f".{key} must be a list of values or a range {{from, to, step}} or"
            f" {{from, to, count, scale}}, got {v.kind(spec)}"
        )
    where = f".{key}"
    unknown = [k for k in spec if k not in RANGE_KEYS]
    if unknown:
        hint = v.suggest(str(unknown[0]), RANGE_KEYS)
        raise v.Invalid(f"{where}{hint}", before=f"unknown key '{unknown[0]}' in ")
    for bound in ("from", "to"):
        if bound not in spec:
            raise v.Invalid(f"{where} is missing '{bound}'")
    lo, hi = (_bound(where, b, spec[b]) for b in ("from", "to"))
    if hi < lo:
        raise v.Invalid(f"{where}: 'to' {spec['to']!r} is below 'from' {spec['from']!r}")
    if isinstance(default, (bool, str)):
        raise v.Invalid(f"{where}: a range needs a numeric parameter; give a list of values")
    scale = spec.get("scale", "linear")
    if scale not in SCALES:
        raise v.Invalid(
            f"{where}.scale must be one of {', '.join(SCALES)}, got {scale!r}"
            f"{v.suggest(str(scale), SCALES)}"
        )
    if scale == "log" and lo <= 0:
        raise v.Invalid(f"{where}: scale log needs 'from' and 'to' > 0, got {spec['from']!r}")
    has_step, has_count = "step" in spec, "count" in spec
    if has_step and has_count:
        raise v.Invalid(f"{where} needs one of 'step' or 'count', not both")
    if not (has_step or has_count) and not random:
        raise v.Invalid(f"{where} needs 'step' or 'count' (or sweep_mode: random)")
    int_param = isinstance(default, int) and not isinstance(default, bool)
    if has_step:
        if scale == "log":
            raise v.Invalid(f"{where}: a step is linear; give 'count' with scale log")
        step = _bound(f"{where}", "step", spec["step"])
        if step <= 0:
            raise v.Invalid(f"{where}.step must be > 0, got {spec['step']!r}")
        ints = all(isinstance(spec[k], int) for k in ("from", "to", "step"))
        integer = int_param or (default is None and ints)
        return Axis(key, lo=lo, hi=hi, step=Decimal(repr(step)), scale=scale, integer=integer)
    if has_count:
        count = spec["count"]
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise v.Invalid(f"{where}.count must be a positive integer, got {count!r}")
        return Axis(key, lo=lo, hi=hi, count=count, scale=scale, integer=int_param)
    return Axis(key, lo=lo, hi=hi, scale=scale, integer=int_param)


def _bound(where: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise v.Invalid(f"{where}.{name} must be a finite number, got {value!r}")
    return float(value)


def _values(key: str, items: list[Any], default: Scalar | None) -> tuple[Scalar, ...]:
    """A list's values, typed as the built-in's parameter (1 where it is a float is 1.0), or
    as a parameters file writes a list (ints and floats mixed: all floats)."""
    if not items:
        raise v.Invalid(f".{key} is an empty list: give at least one value")
    for i, item in enumerate(items):
        if isinstance(item, float) and not math.isfinite(item):
            raise v.Invalid(f".{key}[{i}] must be a finite number, got {item!r}")
        if not isinstance(item, (bool, int, float, str)) or item == "":
            raise v.Invalid(
                f".{key}[{i}] must be a number, string or boolean, got {v.kind(item)} {item!r}"
            )
        if default is not None and not _fits(item, default):
            raise v.Invalid(
                f".{key}[{i}] must be {v.kind(default)} like the parameter's default"
                f" {default!r}, got {item!r}"
            )
    typed = [_typed_as(item, default) for item in items]
    numbers = [x for x in typed if isinstance(x, (int, float)) and not isinstance(x, bool)]
    if default is None and any(isinstance(x, float) for x in numbers):
        typed = [float(x) if isinstance(x, int) and not isinstance(x, bool) else x for x in typed]
    seen: set[str] = set()
    for item in typed:
        text = json.dumps(item)
        if text in seen:
            raise v.Invalid(f".{key} lists {item!r} twice")
        seen.add(text)
    return tuple(typed)


def _fits(item: Scalar, default: Scalar) -> bool:
    if isinstance(default, bool) or isinstance(item, bool):
        return isinstance(default, bool) and isinstance(item, bool)
    if isinstance(default, str) or isinstance(item, str):
        return isinstance(default, str) and isinstance(item, str)
    if isinstance(default, int):
        return float(item).is_integer()
    return True


def _typed_as(item: Scalar, default: Scalar | None) -> Scalar:
    if default is None or isinstance(item, (bool, str)):
        return item
    if isinstance(default, float):
        return float(item)
    return int(item)
