"""Split a range of rows (or chunks of rows) between one thread a core, for the kernels that
release the GIL (map_kernels.py): the calling thread takes the first part itself."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

__all__ = ["MAX_THREADS", "in_parts"]

MAX_THREADS = 4
T = TypeVar("T")


def in_parts(run: Callable[[int, int], T], n: int, max_parts: int = MAX_THREADS) -> list[T]:
    """run(a, b) over consecutive parts [a, b) of range(n), at most one a core and
    `max_parts`, in order of the parts."""
    parts = max(1, min(os.cpu_count() or 1, max_parts, n))
    bounds = [n * i // parts for i in range(parts + 1)]
    if parts == 1:
        return [run(0, n)]
    with ThreadPoolExecutor(max_workers=parts - 1) as pool:
        others = [pool.submit(run, a, b) for a, b in zip(bounds[1:-1], bounds[2:])]
        return [run(bounds[0], bounds[1])] + [part.result() for part in others]
