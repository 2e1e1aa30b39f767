"""math.atan2 over arrays in numba, for the TUM reader's large files.

Why not numpy.arctan2: it has its own vectorised kernel whose last bit may differ from the C
library's atan2, which math.atan2 (the line-by-line reader) calls; the two read paths must give
the same floats. A Python loop over math.atan2 gives them too but costs ~0.6 us a pose.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["atan2_each"]


@njit(cache=True, nogil=True)
def _atan2_each(num: np.ndarray, den: np.ndarray, out: np.ndarray) -> None:
    for k in range(num.size):
        out[k] = math.atan2(num[k], den[k])  # numba calls the C library's atan2


def atan2_each(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """math.atan2 of each pair, bit for bit."""
    num = np.ascontiguousarray(num, dtype=np.float64)
    den = np.ascontiguousarray(den, dtype=np.float64)
    out = np.empty(num.size, dtype=np.float64)
    _atan2_each(num, den, out)
    return out
