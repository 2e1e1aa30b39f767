"""ROS_DOMAIN_ID allocation: runs that overlap in time must never share a domain, or their
nodes would hear each other on the same topic names. A run borrows an id for its whole life
and gives it back when its processes are gone."""

from __future__ import annotations

import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager


class DomainPool:
    """`slots` ids starting at `base` (or exactly `ids`, e.g. the ones leased machine-wide,
    see domain_lease.py); acquire blocks until one is free."""

    def __init__(self, base: int, slots: int, ids: Sequence[int] | None = None) -> None:
        if slots < 1:
            raise ValueError("slots must be >= 1")
        self.ids = frozenset(ids if ids is not None else range(base, base + slots))
        if len(self.ids) != slots:
            raise ValueError(f"{slots} slots but {len(self.ids)} distinct ids")
        self.base = min(self.ids)
        self.slots = slots
        self._free = sorted(self.ids)
        self._cond = threading.Condition()

    @classmethod
    def of(cls, ids: Sequence[int]) -> DomainPool:
        return cls(min(ids), len(ids), ids)

    def acquire(self, timeout: float | None = None) -> int | None:
        """The lowest free id, or None after `timeout` seconds without one."""
        with self._cond:
            if not self._cond.wait_for(lambda: bool(self._free), timeout=timeout):
                return None
            self._free.sort()
            return self._free.pop(0)

    def release(self, domain_id: int) -> None:
        with self._cond:
            if domain_id not in self.ids:
                raise ValueError(f"domain id {domain_id} is not from this pool")
            if domain_id in self._free:
                raise ValueError(f"domain id {domain_id} released twice")
            self._free.append(domain_id)
            self._cond.notify()

    @contextmanager
    def borrowed(self) -> Iterator[int]:
        domain_id = self.acquire()
        assert domain_id is not None  # no timeout: acquire waits
        try:
            yield domain_id
        finally:
            self.release(domain_id)
