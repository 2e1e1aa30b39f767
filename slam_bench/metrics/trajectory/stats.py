"""Summary statistics of an error vector, the same set for ATE, RPE and relations.

std is the population standard deviation (ddof=0), as evo and the TUM tools report it, so our
figures can be compared with theirs directly.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class ErrorStats:
    rmse: float
    mean: float
    median: float
    std: float
    max: float
    min: float
    n: int

    def as_dict(self) -> dict[str, float | int]:
        return asdict(self)


def error_stats(errors: np.ndarray) -> ErrorStats:
    e = np.asarray(errors, dtype=np.float64).reshape(-1)
    if len(e) == 0:
        raise ValueError("error_stats: no errors to summarise")
    return ErrorStats(
        rmse=float(np.sqrt(np.mean(e * e))),
        mean=float(np.mean(e)),
        median=float(np.median(e)),
        std=float(np.std(e)),
        max=float(np.max(e)),
        min=float(np.min(e)),
        n=int(len(e)),
    )
