"""What reading and checking a benchmark config costs (orchestration/config.py), in CPU time
(the machine may be shared): one load_config in a warm process, best of several repeats, and a
fresh process's first (imports included).

    .venv/bin/python benchmarks/bench_config_load.py [config/default.yaml]
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import timeit

COLD = (
    "import time; t = time.process_time();"
    "from slam_bench.orchestration.config import load_config; load_config({path!r});"
    "print(time.process_time() - t)"
)


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else "config/default.yaml"
    os.environ.pop("SLAM_BENCH_DOMAIN_BASE", None)
    cold = min(
        float(subprocess.check_output([sys.executable, "-c", COLD.format(path=path)], text=True))
        for _ in range(5)
    )
    from slam_bench.orchestration.config import load_config

    load_config(path)
    n = 200
    runs = timeit.repeat(lambda: load_config(path), number=n, repeat=5, timer=time.process_time)
    warm = min(runs) / n
    print(f"{path}: load_config {warm * 1e3:.2f} ms CPU warm (best of 5 x {n}),")
    print(f"  {cold * 1e3:.0f} ms CPU in a fresh process, imports included (best of 5)")


if __name__ == "__main__":
    main()
