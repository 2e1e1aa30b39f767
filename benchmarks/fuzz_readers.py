"""Fuzz every reader and parser: cases and failures per reader.

    .venv/bin/python benchmarks/fuzz_readers.py [--cases 10000] [--only tum carmen ...]
        [--seed N] [--show 5]

The same targets, seeds and mutations as test/datasets/test_fuzz_readers.py
(test/support/fuzz_targets.py), but random rather than derandomised, and every case runs: a failure
is counted and classified instead of stopping the run, so one defect does not hide the next. A
failure is any exception other than slam_bench's own one-line SlamBenchError naming the file.
Prints, per reader, the cases run, the failures, the time and the slowest case, then the most
frequent failure kinds with one reproducing input each (saved under --keep when given).
Exit code 1 if any reader failed.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout, no install
sys.path.insert(0, str(ROOT / "test" / "support"))  # the fuzz targets live with the tests

from fuzz_targets import TARGETS, Case  # noqa: E402
from hypothesis import HealthCheck, Phase, given, seed, settings  # noqa: E402


def fuzz(case: Case, cases: int, rng_seed: int) -> tuple[int, Counter, dict[str, bytes], float]:
    """(cases run, failure kinds with counts, one input per kind, slowest case in s)."""
    kinds: Counter = Counter()
    examples: dict[str, bytes] = {}
    ran = [0]
    slowest = [0.0]

    @seed(rng_seed)
    @settings(
        max_examples=cases,
        deadline=None,
        database=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(case.strategy())
    def one(data: bytes) -> None:
        ran[0] += 1
        t0 = time.perf_counter()
        failure = case.run(data)
        slowest[0] = max(slowest[0], time.perf_counter() - t0)
        if failure is not None:
            kind = failure[:160]
            kinds[kind] += 1
            examples.setdefault(kind, data)

    one()
    return ran[0], kinds, examples, slowest[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000, help="cases per reader")
    ap.add_argument("--only", nargs="*", choices=sorted(TARGETS), help="these readers only")
    ap.add_argument("--seed", type=int, default=0, help="random seed of the mutations")
    ap.add_argument("--show", type=int, default=5, help="failure kinds shown per reader")
    ap.add_argument("--keep", type=Path, help="folder to save one failing input per kind")
    args = ap.parse_args()
    try:
        import cv2

        cv2.setLogLevel(0)  # type: ignore[attr-defined]  # broken PNGs: expected noise
    except (ImportError, AttributeError):
        pass
    names = args.only or list(TARGETS)
    total_fail = 0
    rows = []
    with tempfile.TemporaryDirectory(prefix="slam_bench_fuzz_") as tmp:
        for name in names:
            case = Case(TARGETS[name], Path(tmp) / name)
            t0 = time.perf_counter()
            ran, kinds, examples, slowest = fuzz(case, args.cases, args.seed)
            took = time.perf_counter() - t0
            failures = sum(kinds.values())
            total_fail += failures
            rows.append((name, ran, failures, took, slowest))
            print(
                f"{name:14s} {ran:6d} cases  {failures:5d} failures  {took:7.1f} s"
                f"  slowest case {slowest * 1000:.0f} ms",
                flush=True,
            )
            for i, (kind, count) in enumerate(kinds.most_common(args.show)):
                print(f"    {count:5d} x {kind}")
                if args.keep is not None:
                    args.keep.mkdir(parents=True, exist_ok=True)
                    out = args.keep / f"{name}-{i}{case.path.suffix}"
                    out.write_bytes(examples[kind])
                    print(f"            input saved: {out}")
    print(f"\n{'reader':14s} {'cases':>6s} {'failures':>8s}")
    for name, ran, failures, _took, _slow in rows:
        print(f"{name:14s} {ran:6d} {failures:8d}")
    return 1 if total_fail else 0


if __name__ == "__main__":
    sys.exit(main())
