"""Kümmerle et al. 2009 relation files: `t1 t2 x y z roll pitch yaw` per line, the pose at
t2 in the frame of the pose at t1. Planar: z, roll and pitch are read and dropped."""

from __future__ import annotations

from pathlib import Path

from slam_bench.core.types import Relation
from slam_bench.datasets._text import numeric_rows
from slam_bench.errors import InputError


def read_relations(path: Path | str) -> list[Relation]:
    """All relations in file order."""
    path = Path(path)
    out = [
        Relation(t1, t2, x, y, yaw)
        for _lineno, (t1, t2, x, y, _z, _roll, _pitch, yaw) in numeric_rows(path, 8, "relations")
    ]
    if not out:
        raise InputError(f"{path}: relations file holds no relations")
    return out
