"""Summary statistics over the iterations of one (sequence, algorithm) cell.

The paper reports mean ± standard deviation and plots confidence intervals over runs; with 2-10
iterations a normal interval would be too narrow, so the interval is Student's t.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy import stats as _st

CI_LEVEL = 0.95


@dataclass(frozen=True)
class Summary:
    """mean, sample std (ddof=1) and a t-interval of the values that exist, out of n_total runs."""

    n: int
    n_total: int
    mean: float | None
    std: float | None  # None when n < 2
    ci_low: float | None  # None when n < 2
    ci_high: float | None
    level: float = CI_LEVEL
    values: tuple[float, ...] = ()


def summarize(
    values: Iterable[float | None], n_total: int | None = None, level: float = CI_LEVEL
) -> Summary:
    """Summarise the finite values; None/NaN (a run without that metric) are not counted in n."""
    raw = list(values)
    vals = [float(v) for v in raw if v is not None and math.isfinite(float(v))]
    total = len(raw) if n_total is None else int(n_total)
    n = len(vals)
    if n == 0:
        return Summary(0, total, None, None, None, None, level, ())
    arr = np.asarray(vals, dtype=np.float64)
    mean = float(arr.mean())
    if n < 2:
        return Summary(1, total, mean, None, None, None, level, tuple(vals))
    # Identical runs (deterministic SLAMs) give a std of rounding noise (3e-17): that is 0.
    if np.all(arr == arr[0]):
        return Summary(n, total, vals[0], 0.0, vals[0], vals[0], level, tuple(vals))
    std = float(arr.std(ddof=1))
    half = float(_st.t.ppf(0.5 + level / 2.0, df=n - 1)) * std / math.sqrt(n)
    return Summary(n, total, mean, std, mean - half, mean + half, level, tuple(vals))


def median_index(values: list[float]) -> int:
    """Index of the run whose value is the median (the lower middle one for an even count)."""
    if not values:
        raise ValueError("median_index of an empty list")
    order = sorted(range(len(values)), key=lambda i: values[i])
    return order[(len(order) - 1) // 2]
