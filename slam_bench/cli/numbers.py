"""Numbers from the command line: argparse's float() takes "nan" and "inf" happily, and a NaN
gap or timeout then compares false with everything; refuse them in one line naming the flag."""

from __future__ import annotations

import math

from slam_bench.errors import ConfigError


def finite(
    value: float | None, flag: str, *, minimum: float | None = None, strict: bool = False
) -> float | None:
    """`value` (None passes) if finite and >= minimum (> minimum when strict)."""
    if value is None:
        return None
    if not math.isfinite(value):
        raise ConfigError(f"{flag} {value!r}: must be a finite number")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ConfigError(f"{flag} {value!r}: must be {'>' if strict else '>='} {minimum:g}")
    return value
