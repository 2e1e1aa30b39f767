"""CPU time of one normal-equation solve of cartographer_slam's pose graph: SuperLU (natural
order, what the optimiser used before) against the Schur-complement solve of the arrowhead
(optimizer.solve_arrowhead), on a graph the size of intel-raw-part's at the end (2,500 nodes in
a chain, 29 submaps, 6,000 submap-node constraints at random), and that both give one answer.

    .venv/bin/python benchmarks/bench_pose_graph_solve.py [--nodes 2500] [--submaps 29]

Prints one JSON line: cpu_s of each, their ratio, the largest difference of the solutions.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slam_bench.slam.cartographer import optimizer  # noqa: E402


def normal_equations(nodes: int, submaps: int, loops: int, seed: int = 0):
    """J^T J (+ LM damping) and a gradient of a chain of nodes bordered by submaps, the first
    submap fixed, in the optimiser's order (nodes first)."""
    rng = np.random.default_rng(seed)
    x = np.zeros((nodes + submaps, 3))
    x[:nodes, 0] = 0.2 * np.arange(nodes)
    x[nodes:, 0] = 17.0 * np.arange(submaps)
    chain = np.arange(nodes - 1)
    sub = nodes + rng.integers(0, submaps, loops)
    node = rng.integers(0, nodes, loops)
    i, j = np.r_[chain, sub], np.r_[chain + 1, node]
    k = len(i)
    res = optimizer.Residuals(
        i=i,
        j=j,
        z=rng.normal(0.0, 0.01, (k, 3)),
        w_t=np.full(k, 1e4),
        w_r=np.full(k, 1e5),
        robust=np.arange(k) >= nodes - 1,
    )
    free = np.ones(3 * len(x), dtype=bool)
    free[3 * nodes : 3 * nodes + 3] = False
    jac = optimizer._jacobian(x, res, np.ones(k), len(x))[:, free]
    jtj = (jac.T @ jac).tocsc()
    a = (jtj + sp.diags(1e-4 * np.maximum(jtj.diagonal(), 1e-9), format="csc")).tocsc()
    return a, rng.normal(size=a.shape[0]), 3 * nodes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nodes", type=int, default=2500)
    ap.add_argument("--submaps", type=int, default=29)
    ap.add_argument("--loops", type=int, default=6000)
    args = ap.parse_args()
    a, g, nc = normal_equations(args.nodes, args.submaps, args.loops)
    c0 = time.process_time()
    slow = spsolve(a, g, permc_spec="NATURAL")
    c1 = time.process_time()
    fast = optimizer.solve_arrowhead(a, g, nc)
    c2 = time.process_time()
    if fast is None:
        raise SystemExit("solve_arrowhead declined the system")
    print(
        json.dumps(
            {
                "unknowns": a.shape[0],
                "superlu_cpu_s": round(c1 - c0, 4),
                "arrowhead_cpu_s": round(c2 - c1, 4),
                "ratio": round((c1 - c0) / max(c2 - c1, 1e-9), 1),
                "max_abs_difference": float(np.abs(fast - slow).max()),
            }
        )
    )


if __name__ == "__main__":
    main()
