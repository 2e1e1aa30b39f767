"""The player decodes events a batch at a time (player.read_ahead): same events, same order,
never more than a batch ahead of what has been played."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from slam_bench.nodes.player import read_ahead


def test_every_event_in_order() -> None:
    assert list(read_ahead(range(1000), batch=7)) == list(range(1000))
    assert list(read_ahead([], batch=7)) == []


def test_reads_at_most_a_batch_ahead() -> None:
    pulled = []

    def source() -> Iterator[int]:
        for i in range(100):
            pulled.append(i)
            yield i

    played = read_ahead(source(), batch=10)
    for expected in range(25):
        assert next(played) == expected
        # the batch holding `expected` has been read, nothing past it
        assert len(pulled) == (expected // 10 + 1) * 10


def test_a_reader_error_comes_after_the_events_before_it() -> None:
    """A damaged record mid-batch: the events before it still play, then the error."""

    def source() -> Iterator[int]:
        yield from range(15)
        raise ValueError("damaged record")

    played = []
    with pytest.raises(ValueError, match="damaged"):
        for event in read_ahead(source(), batch=10):
            played.append(event)
    assert played == list(range(15))
