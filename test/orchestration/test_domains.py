"""The ROS_DOMAIN_ID pool: concurrent runs never share a domain."""

from __future__ import annotations

import threading
import time

import pytest

from slam_bench.orchestration.domains import DomainPool


def test_domain_pool_never_hands_out_an_id_twice() -> None:
    pool = DomainPool(50, 3)
    held: list[int] = []
    in_use: set[int] = set()
    lock = threading.Lock()
    clashes: list[int] = []

    def worker() -> None:
        for _ in range(50):
            with pool.borrowed() as d:
                with lock:
                    if d in in_use:
                        clashes.append(d)
                    in_use.add(d)
                    held.append(d)
                time.sleep(0.0005)
                with lock:
                    in_use.discard(d)

    threads = [threading.Thread(target=worker) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not clashes and set(held) == {50, 51, 52}
    d = pool.acquire()
    assert d is not None
    assert pool.acquire(timeout=0) is not None and pool.acquire(timeout=0) is not None
    assert pool.acquire(timeout=0.01) is None
    with pytest.raises(ValueError):
        pool.release(49)
    pool.release(d)
    with pytest.raises(ValueError):
        pool.release(d)
