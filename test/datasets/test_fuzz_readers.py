"""Every reader and parser fuzzed from a valid seed (see fuzz_targets.py): a mutated input is
either read or refused with slam_bench's own one-line error naming the file, never another
exception. A few hundred cases per reader, derandomised so that CI is repeatable;
benchmarks/fuzz_readers.py runs 10,000 random ones per reader and counts failures."""

from __future__ import annotations

import os

import pytest
from fuzz_targets import TARGETS, Case
from hypothesis import HealthCheck, given, settings

CASES = int(os.environ.get("SLAM_BENCH_FUZZ_CASES", "200"))


@pytest.fixture(scope="module")
def cases(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Case]:
    root = tmp_path_factory.mktemp("fuzz")
    return {name: Case(target, root / name) for name, target in TARGETS.items()}


@pytest.mark.parametrize("name", list(TARGETS))
def test_reader_survives_mutations(cases: dict[str, Case], name: str) -> None:
    case = cases[name]

    @settings(
        max_examples=CASES,
        deadline=None,
        database=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
    )
    @given(case.strategy())
    def reads_or_refuses_in_one_line(data: bytes) -> None:
        failure = case.run(data)
        assert failure is None, f"{name}: {failure}"

    reads_or_refuses_in_one_line()


# What the fuzzer found (each a traceback before its fix), kept as fixed cases.
FOUND = [
    # yaml ReaderError from the bounded loader's constructor (its own early bug, not in main)
    ("config", b"iterations: 2\n", b"iterations: 2\x00\n"),
    ("pgm_ascii", b"\n255\n", b"\n255\n99999999999999999999 "),  # OverflowError in numpy
    # a damaged message definition the typestore cannot parse (TypesysError in the walker)
    (
        "ros1_bag",
        b"geometry_msgs/TransformStamped[] transforms",
        b"geometry_msgs/Tran\x00\x00\x00\x01mStamped[] transforms",
    ),
    # a definition whose Odometry has no 'pose' (AttributeError while converting)
    (
        "ros1_bag",
        b"geometry_msgs/PoseWithCovariance pose\n",
        b"geometry_msgs/PoseWithCovariance pnse\n",
    ),
    ("ros2_metadata", b"name: /tf\n", b"name: 0\n"),  # a topic name that is not text
]


@pytest.mark.parametrize("name, old, new", FOUND)
def test_what_the_fuzzer_found_is_one_line(
    cases: dict[str, Case], name: str, old: bytes, new: bytes
) -> None:
    case = cases[name]
    assert old in case.seed, f"{name}: the seed no longer holds {old!r}"
    assert case.run(case.seed.replace(old, new)) is None  # every copy (bags hold two)
