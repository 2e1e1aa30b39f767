"""Sparse pose adjustment of submap and node poses (Hess et al. Sec. V-A, after Konolige
et al. 2010; cartographer's OptimizationProblem2D).

Every residual block is a relative pose between two poses i (start) and j (end), weighted
per translation and rotation as cartographer's SpaCostFunction2D: e = [w_t (z_xy - R_i^T
(t_j - t_i)), w_r wrap(z_th - (th_j - th_i))]. Blocks flagged robust (loop closures) go
through a Huber loss of scale `huber_scale` on the squared block norm (ceres::HuberLoss),
handled by iteratively reweighting the block (its weight sqrt(rho'(s))), which has the same
minimum. Levenberg-Marquardt on the sparse normal equations; one pose is held fixed (the
first submap, as cartographer fixes it).

The pose graph's normal equations are an arrowhead: the nodes, first, form a chain (only
consecutive nodes share a block), bordered by the few submaps. Given `chain` (the number of
chain poses), each step is solved through the Schur complement of the submaps: a banded
Cholesky of the chain (bandwidth 5) with the border's columns as right-hand sides, then a
dense solve of the small submap system: 7.8x less CPU than SuperLU in natural order on a graph
the size of intel-raw-part's (benchmarks/bench_pose_graph_solve.py: 0.16 s against 1.24 s per
solve of 7,584 unknowns), the same answer. Whatever is not such a graph (or not positive
definite) goes to SuperLU as before.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded, solve
from scipy.sparse.linalg import spsolve

CHAIN_BANDWIDTH = 5  # 3x3 blocks of consecutive poses: entries at most 5 off the diagonal


@dataclass
class Residuals:
    """Relative-pose blocks: indices i, j into the pose array, measured z (k, 3), weights
    (k,) for translation and rotation, and a robust flag."""

    i: np.ndarray
    j: np.ndarray
    z: np.ndarray
    w_t: np.ndarray
    w_r: np.ndarray
    robust: np.ndarray


@dataclass
class Summary:
    iterations: int
    initial_cost: float
    final_cost: float


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _errors(x: np.ndarray, res: Residuals) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unweighted errors (k, 3), and h's parts the Jacobian needs."""
    a, b = x[res.i], x[res.j]
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    h0 = c * dx + s * dy
    h1 = -s * dx + c * dy
    e = np.stack(
        [res.z[:, 0] - h0, res.z[:, 1] - h1, _wrap(res.z[:, 2] - (b[:, 2] - a[:, 2]))], axis=1
    )
    return e, np.stack([h0, h1], axis=1), np.stack([c, s], axis=1)


def _robust_weights(
    r: np.ndarray, robust: np.ndarray, delta: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-block IRLS weight rho'(s) and the cost rho(s) of squared norms s (Huber)."""
    s = np.sum(r * r, axis=1)
    big = robust & (s > delta * delta)
    w = np.ones_like(s)
    root = np.sqrt(s[big])
    w[big] = delta / root
    rho = s.copy()
    rho[big] = 2.0 * delta * root - delta * delta
    return w, rho


def cost(x: np.ndarray, res: Residuals, delta: float) -> float:
    e, _, _ = _errors(x, res)
    r = e * np.stack([res.w_t, res.w_t, res.w_r], axis=1)
    return float(0.5 * np.sum(_robust_weights(r, res.robust, delta)[1]))


def _jacobian(x: np.ndarray, res: Residuals, sw: np.ndarray, n: int) -> sp.csr_matrix:
    """d(weighted residual)/d(poses), (3k, 3n), rows scaled by the IRLS weights sw."""
    _, h, cs = _errors(x, res)
    c, s = cs[:, 0], cs[:, 1]
    wt, wr = res.w_t * sw, res.w_r * sw
    k = len(res.i)
    z = np.zeros(k)
    # blocks of d e / d pose_i and d e / d pose_j (rows: e0, e1, e2; cols: x, y, th)
    da = np.stack(
        [
            np.stack([c * wt, s * wt, -h[:, 1] * wt], axis=1),
            np.stack([-s * wt, c * wt, h[:, 0] * wt], axis=1),
            np.stack([z, z, wr], axis=1),
        ],
        axis=1,
    )
    db = np.stack(
        [
            np.stack([-c * wt, -s * wt, z], axis=1),
            np.stack([s * wt, -c * wt, z], axis=1),
            np.stack([z, z, -wr], axis=1),
        ],
        axis=1,
    )
    rows = np.repeat(np.arange(3 * k).reshape(k, 3, 1), 3, axis=2)
    cols_a = (3 * res.i)[:, None, None] + np.arange(3)[None, None, :] + 0 * rows
    cols_b = (3 * res.j)[:, None, None] + np.arange(3)[None, None, :] + 0 * rows
    data = np.concatenate([da.ravel(), db.ravel()])
    rr = np.concatenate([rows.ravel(), rows.ravel()])
    cc = np.concatenate([cols_a.ravel(), cols_b.ravel()])
    return sp.csr_matrix((data, (rr, cc)), shape=(3 * k, 3 * n))


def solve_arrowhead(a: sp.spmatrix, g: np.ndarray, nc: int) -> np.ndarray | None:
    """x with a x = g for a symmetric positive definite [[A, B], [B^T, C]] whose first nc
    rows (A) are banded within CHAIN_BANDWIDTH; None when a is not that."""
    a = sp.csr_matrix(a)
    if nc <= 0 or nc >= a.shape[0]:
        return None
    upper = sp.triu(a[:nc, :nc]).tocoo()
    off = upper.col - upper.row
    if len(off) and off.max() > CHAIN_BANDWIDTH:
        return None
    ab = np.zeros((CHAIN_BANDWIDTH + 1, nc))
    ab[CHAIN_BANDWIDTH - off, upper.col] = upper.data
    try:
        cb = cholesky_banded(ab, lower=False)
        border = a[:nc, nc:].toarray()
        y = cho_solve_banded((cb, False), np.column_stack([border, g[:nc]]))
        ay, ag = y[:, :-1], y[:, -1]  # A^-1 B, A^-1 g_chain
        schur = a[nc:, nc:].toarray() - border.T @ ay
        xb = solve(schur, g[nc:] - border.T @ ag, assume_a="pos")
    except (LinAlgError, ValueError):
        return None
    return np.concatenate([ag - ay @ xb, xb])


def optimize(
    poses: np.ndarray,
    res: Residuals,
    huber_scale: float,
    max_iterations: int,
    fixed: int = 0,
    chain: int = 0,
) -> tuple[np.ndarray, Summary]:
    """Poses (n, 3) minimising the SPA cost, pose `fixed` held constant; the first `chain`
    poses (none fixed) may share blocks only with their neighbours and the poses after them
    (the arrowhead above; 0: no such structure assumed)."""
    x = np.array(poses, dtype=np.float64, copy=True)
    n = len(x)
    if len(res.i) == 0 or n < 2:
        return x, Summary(0, 0.0, 0.0)
    free = np.ones(3 * n, dtype=bool)
    free[3 * fixed : 3 * fixed + 3] = False
    nc = 3 * chain if fixed >= chain else 0  # chain unknowns: the first, all free
    lam = 1e-4
    current = cost(x, res, huber_scale)
    initial = current
    it = 0
    done = False
    for it in range(1, max_iterations + 1):  # noqa: B007 (the count is reported)
        e, _, _ = _errors(x, res)
        r = e * np.stack([res.w_t, res.w_t, res.w_r], axis=1)
        w, _ = _robust_weights(r, res.robust, huber_scale)
        sw = np.sqrt(w)
        rw = (r * sw[:, None]).ravel()
        jac = _jacobian(x, res, sw, n)[:, free]
        jtj = (jac.T @ jac).tocsc()
        g = jac.T @ rw
        diag = jtj.diagonal()
        improved = False
        for _ in range(10):
            a = jtj + sp.diags(lam * np.maximum(diag, 1e-9), format="csc")
            sol = solve_arrowhead(a, g, nc) if nc else None
            step = -(sol if sol is not None else spsolve(a, g, permc_spec="NATURAL"))
            trial = x.copy()
            trial.reshape(-1)[free] += step
            trial[:, 2] = _wrap(trial[:, 2])
            new = cost(trial, res, huber_scale)
            if new < current:
                done = (current - new) <= 1e-6 * current  # ceres' function tolerance
                x, current = trial, new
                lam = max(lam / 3.0, 1e-12)
                improved = True
                break
            lam *= 10.0
        if not improved or done:
            break
    return x, Summary(it, initial, current)
