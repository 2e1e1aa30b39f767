"""A byte budget for a run's intermediate maps, kept by thinning them evenly while the run goes.

A long log at the default map period would write tens of GB of maps per run. The run's length
is not known while it goes, so the thinning is decided online, on a stride of 2^k updates: the
maps folder holds update 0 (the first), every update whose index is a multiple of the stride,
and the latest update. When the maps kept exceed the budget, the stride doubles and the maps
off the new stride are deleted (every other one), as often as it takes to fit, or until only
the first and the latest are left (then the budget cannot be met: `over_budget` says so). What
is kept is always evenly spaced; the first and the latest update are never deleted, so the last
one of a run (the final map) always stays.

`MapBudget.add(index, files)` is called once per update, after its files are written, and
deletes whatever thinning asks for; `summary()` is what run.json and the report show.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_BUDGET_BYTES", "MapBudget"]

DEFAULT_BUDGET_BYTES = 200 * 1000 * 1000  # 200 MB per run; 0 or None = keep every map


class MapBudget:
    """The intermediate maps kept so far and the stride they are kept on."""

    def __init__(self, budget_bytes: int | None) -> None:
        if budget_bytes is not None and budget_bytes < 0:
            raise ValueError(f"map budget must be >= 0 bytes (0: no limit), got {budget_bytes}")
        self.budget = int(budget_bytes) if budget_bytes else None
        self.stride = 1
        self.received = 0
        self._kept: dict[int, tuple[list[Path], int]] = {}  # index -> (files, bytes)
        self._latest: int | None = None
        self._bytes = 0

    @property
    def kept_indices(self) -> list[int]:
        return sorted(self._kept)

    @property
    def bytes(self) -> int:
        return self._bytes

    def add(self, index: int, files: list[Path], size: int | None = None) -> list[int]:
        """Account the update `index` (its files already on disk, `size` bytes in all if the
        caller knows); returns the indices of the updates deleted to keep the budget (their
        files are gone)."""
        files = [Path(f) for f in files]
        if size is None:
            size = sum(f.stat().st_size for f in files if f.exists())
        removed: list[int] = []
        previous = self._latest
        self._latest = index
        self.received += 1
        if previous is not None and not self._on_stride(previous):
            removed.append(self._delete(previous))
        self._kept[index] = (files, size)
        self._bytes += size
        while self.budget is not None and self._bytes > self.budget:
            if not any(i != self._latest and i != 0 for i in self._kept):
                break  # only the first and the latest are left: over budget, say so
            self.stride *= 2
            removed += [self._delete(i) for i in self.kept_indices if not self._on_stride(i)]
        return removed

    def summary(self) -> dict[str, Any]:
        """For run.json: how many updates were kept of how many, on what stride, in bytes."""
        return {
            "budget_bytes": self.budget,
            "received": self.received,
            "kept": len(self._kept),
            "stride": self.stride,
            "bytes": self._bytes,
            "thinned": len(self._kept) < self.received,
            "over_budget": self.budget is not None and self._bytes > self.budget,
        }

    def _on_stride(self, index: int) -> bool:
        return index % self.stride == 0 or index == self._latest  # 0 is on every stride

    def _delete(self, index: int) -> int:
        files, size = self._kept.pop(index)
        for f in files:
            f.unlink(missing_ok=True)
        self._bytes -= size
        return index
