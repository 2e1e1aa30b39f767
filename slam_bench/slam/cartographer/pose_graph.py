"""Global SLAM: the pose graph of nodes (inserted scans) and submaps, its loop-closure
searches and its optimisation, on a background thread (cartographer's PoseGraph2D).

The scan thread only adds a node and its intra-submap constraints (cheap) and queues work;
one worker thread runs the loop-closure searches of each new node against the finished
submaps, the searches of every older node against each newly finished submap, and an
optimisation every optimize_every_n_nodes nodes, so scans keep flowing while it runs (the
numba kernels release the GIL). Global poses of nodes added after an optimisation started
follow from their local poses through the local-to-global transform of the newest optimised
submap, as cartographer's ComputeLocalToGlobalTransform.

Order of the work (here; cartographer runs one FIFO queue on a pool of 4 threads, which the 2
shared cores here do not have): the searches of new nodes and the optimisations go first, in
order; the searches of older nodes against a newly finished submap (the bulk of the work on a
small, often revisited floor: every node within max_constraint_distance) run, in chunks,
whenever nothing newer waits; and a new node's searches that have waited for more than
max_search_lag_nodes newer nodes go behind them too. So when the worker cannot keep up,
what falls behind is the refinement of the past, not the correction of the robot's current
pose. Nothing is dropped while scans come; at the end finish() waits for the queued searches
before the final optimisation, for at most its budget (the node passes finish_search_budget_s:
a harness run waits only so long for the final map, and an unpaced run of a long, often
revisited log can leave minutes of searches queued), and drops the rest, counted.
"""

from __future__ import annotations

import functools
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from slam_bench.core.geometry import compose, inverse, relative
from slam_bench.slam.cartographer.constraints import Constraint, ConstraintBuilder
from slam_bench.slam.cartographer.optimizer import Residuals, optimize
from slam_bench.slam.cartographer.params import CartographerParams
from slam_bench.slam.cartographer.submaps import Submap


@dataclass
class Node:
    id: int
    stamp: float
    local_pose: np.ndarray
    global_pose: np.ndarray
    points: np.ndarray  # tracking-frame points kept for loop closure
    odom: np.ndarray | None
    submaps: list[int]


@dataclass
class OptimizationRecord:
    nodes: int
    submaps: int
    constraints: int
    iterations: int
    seconds: float


@dataclass
class GraphStats:
    optimizations: list[OptimizationRecord] = field(default_factory=list)
    # new nodes' searches that waited past max_search_lag_nodes and were put behind
    deferred_node_searches: int = 0
    # queued tasks dropped at the end of the sequence (finish() past its budget)
    dropped_tasks: int = 0


OLD_NODE_CHUNK = 16  # older nodes searched per background task (so newer work can go first)


class PoseGraph:
    def __init__(self, p: CartographerParams) -> None:
        self.p = p
        self.lock = threading.RLock()
        self.nodes: list[Node] = []
        self.submaps: dict[int, Submap] = {}
        self.submap_global: dict[int, np.ndarray] = {}
        self.constraints: list[Constraint] = []
        self.local_to_global = np.zeros(3)
        self.builder = ConstraintBuilder(p)
        self.stats = GraphStats()
        self.optimizing = threading.Event()  # set while an optimisation runs (benchmarks)
        self._since_optimization = 0
        self._optimization_queued = threading.Event()
        self._background = p.background_optimization
        self._max_lag = p.max_search_lag_nodes
        self._cv = threading.Condition()
        self._urgent: deque[Callable[[], None]] = deque()  # new nodes' searches, optimisations
        self._later: deque[Callable[[], None]] = deque()  # older nodes vs new submaps
        self._busy = False
        self._stop = False
        self._error: BaseException | None = None
        self._worker: threading.Thread | None = None
        if self._background:
            self._worker = threading.Thread(target=self._run, name="pose-graph", daemon=True)
            self._worker.start()

    # --- scan thread ---------------------------------------------------------------------
    def add_node(
        self,
        stamp: float,
        local_pose: np.ndarray,
        points: np.ndarray,
        odom: np.ndarray | None,
        inserted: list[Submap],
        finished: Submap | None,
    ) -> None:
        if self._error is not None:
            raise RuntimeError("pose-graph thread failed") from self._error
        with self.lock:
            node = Node(
                len(self.nodes),
                stamp,
                local_pose.copy(),
                compose(self.local_to_global, local_pose),
                points,
                odom,
                [s.id for s in inserted],
            )
            self.nodes.append(node)
            for s in inserted:
                if s.id not in self.submaps:
                    self.submaps[s.id] = s
                    self.submap_global[s.id] = compose(self.local_to_global, s.local_pose)
                s.node_ids.append(node.id)
                self.constraints.append(
                    Constraint(
                        submap=s.id,
                        node=node.id,
                        z=relative(s.local_pose, local_pose),
                        w_t=self.p.matcher_translation_weight,
                        w_r=self.p.matcher_rotation_weight,
                        loop=False,
                    )
                )
        self._submit(lambda: self._constraints_for_node(node))
        if finished is not None:
            self._submit(lambda: self._constraints_for_submap(finished))
        self._since_optimization += 1
        if (
            self._since_optimization >= self.p.optimize_every_n_nodes
            and not self._optimization_queued.is_set()
        ):
            # one queued optimisation at a time: when the searches fall behind, the next
            # one covers every node added meanwhile (a second would redo the same work)
            self._since_optimization = 0
            self._optimization_queued.set()
            self._submit(self._queued_optimization)

    def global_pose(self, local_pose: np.ndarray) -> np.ndarray:
        with self.lock:
            return compose(self.local_to_global, local_pose)

    def finish(self, budget_s: float | None = None) -> None:
        """Wait for the queued work (at most budget_s of wall time; what has not started by
        then is dropped and counted), then the final optimisation (max_num_final_iterations)."""
        self.wait(budget_s)
        self.run_optimization(self.p.max_num_final_iterations)

    def wait(self, budget_s: float | None = None) -> None:
        """Until the queues are empty and the worker idle; with budget_s, the tasks not
        started within it are dropped (stats.dropped_tasks)."""
        if self._background:
            deadline = None if budget_s is None else time.monotonic() + budget_s
            with self._cv:
                while self._urgent or self._later or self._busy:
                    left = None if deadline is None else deadline - time.monotonic()
                    if left is not None and left <= 0:
                        self.stats.dropped_tasks += len(self._urgent) + len(self._later)
                        self._urgent.clear()
                        self._later.clear()
                        deadline = None  # and wait for the running task
                        continue
                    self._cv.wait(left)
        if self._error is not None:
            raise RuntimeError("pose-graph thread failed") from self._error

    def backlog(self) -> int:
        """Tasks queued and not started (benchmarks, tests)."""
        with self._cv:
            return len(self._urgent) + len(self._later)

    def close(self) -> None:
        """Stop the worker: what is still queued is dropped (shutdown must be quick)."""
        if self._worker is not None and self._worker.is_alive():
            with self._cv:
                self._urgent.clear()
                self._later.clear()
                self._stop = True
                self._cv.notify_all()
            self._worker.join(timeout=30.0)

    def submap_poses(self) -> list[tuple[Submap, np.ndarray]]:
        """Each submap with its global pose (of its local frame's origin: G = global ⊕
        local⁻¹, so a local point q is at G ⊕ q)."""
        with self.lock:
            return [
                (s, compose(self.submap_global[i], inverse(s.local_pose)))
                for i, s in sorted(self.submaps.items())
            ]

    # --- worker ---------------------------------------------------------------------------
    def _submit(self, task: Callable[[], None], urgent: bool = True) -> None:
        if not self._background:
            task()
            return
        with self._cv:
            (self._urgent if urgent else self._later).append(task)
            self._cv.notify_all()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not (self._urgent or self._later or self._stop):
                    self._cv.wait()
                if self._stop:
                    return
                task = (self._urgent or self._later).popleft()
                self._busy = True
            try:
                if self._error is None:
                    task()
            except BaseException as e:  # surfaced on the scan thread at the next node
                self._error = e
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()

    def _constraints_for_node(self, node: Node) -> None:
        if self._background and len(self.nodes) - 1 - node.id > self._max_lag:
            # stale: the robot is far past this node; search it after the newer work
            self.stats.deferred_node_searches += 1
            self._submit(lambda: self._search_node(node), urgent=False)
            return
        self._search_node(node)

    def _search_node(self, node: Node) -> None:
        with self.lock:
            targets = [
                (s, self.submap_global[s.id].copy())
                for s in self.submaps.values()
                if s.finished and node.id not in s.node_ids
            ]
            node_global = node.global_pose.copy()
        self._search(node, node_global, targets)

    def _constraints_for_submap(self, submap: Submap) -> None:
        """Queue the searches of every node older than the submap's own against it, in
        chunks behind newer work (each chunk reads the poses current when it runs)."""
        with self.lock:
            members = set(submap.node_ids)
            older = [n for n in self.nodes if n.id not in members]
        for k in range(0, len(older), OLD_NODE_CHUNK):
            self._submit(
                functools.partial(self._search_old_nodes, submap, older[k : k + OLD_NODE_CHUNK]),
                urgent=not self._background,
            )

    def _search_old_nodes(self, submap: Submap, nodes: list[Node]) -> None:
        with self.lock:
            sg = self.submap_global[submap.id].copy()
            poses = [n.global_pose.copy() for n in nodes]
        for n, ng in zip(nodes, poses):
            self._search(n, ng, [(submap, sg)])

    def _search(
        self, node: Node, node_global: np.ndarray, targets: list[tuple[Submap, np.ndarray]]
    ) -> None:
        for s, sg in targets:
            c = self.builder.maybe_constraint(s, sg, node.id, node.points, node_global)
            if c is not None:
                with self.lock:
                    self.constraints.append(c)

    def _queued_optimization(self) -> None:
        self._optimization_queued.clear()
        self.run_optimization(self.p.optimizer_max_iterations)

    def run_optimization(self, max_iterations: int) -> None:
        """Sparse pose adjustment over everything in the graph now; nodes and submaps added
        while it runs are carried over by the new local-to-global transform."""
        with self.lock:
            sub_ids = sorted(self.submaps)
            nodes = list(self.nodes)
            constraints = list(self.constraints)
            # nodes first, submaps last: the normal equations are then an arrowhead (a
            # block-tridiagonal chain bordered by the few submaps), factorised with no fill
            # beyond the border in natural order
            x0 = np.array([n.global_pose for n in nodes] + [self.submap_global[i] for i in sub_ids])
        if not sub_ids or not nodes:
            return
        self.optimizing.set()
        t0 = time.perf_counter()
        try:
            res = self._residuals(sub_ids, nodes, constraints)
            x, summary = optimize(
                x0,
                res,
                self.p.huber_scale,
                max_iterations,
                fixed=len(nodes),
                chain=len(nodes),
            )
        finally:
            self.optimizing.clear()
        seconds = time.perf_counter() - t0
        ns, nn = len(sub_ids), len(nodes)
        with self.lock:
            for k, i in enumerate(sub_ids):
                self.submap_global[i] = x[nn + k]
            for k, n in enumerate(nodes):
                n.global_pose = x[k]
            last = self.submaps[sub_ids[-1]]
            self.local_to_global = compose(x[nn + ns - 1], inverse(last.local_pose))
            for n in self.nodes[len(nodes) :]:
                n.global_pose = compose(self.local_to_global, n.local_pose)
            for i, s in self.submaps.items():
                if i not in sub_ids:
                    self.submap_global[i] = compose(self.local_to_global, s.local_pose)
            self.stats.optimizations.append(
                OptimizationRecord(len(nodes), ns, len(constraints), summary.iterations, seconds)
            )

    def _residuals(
        self, sub_ids: list[int], nodes: list[Node], constraints: list[Constraint]
    ) -> Residuals:
        nn = len(nodes)
        sub_index = {s: nn + k for k, s in enumerate(sub_ids)}
        node_index = {n.id: k for k, n in enumerate(nodes)}
        ii, jj, zz, wt, wr, rob = [], [], [], [], [], []
        for c in constraints:
            if c.node not in node_index or c.submap not in sub_index:
                continue
            ii.append(sub_index[c.submap])
            jj.append(node_index[c.node])
            zz.append(c.z)
            wt.append(c.w_t)
            wr.append(c.w_r)
            rob.append(c.loop)
        # consecutive nodes: their local SLAM relative pose, and odometry's where enabled
        ids = np.array([n.id for n in nodes])
        consecutive = np.flatnonzero(ids[1:] == ids[:-1] + 1)
        local = np.array([n.local_pose for n in nodes])
        blocks = [
            (
                consecutive,
                relative(local[consecutive], local[consecutive + 1]),
                self.p.local_slam_pose_translation_weight,
                self.p.local_slam_pose_rotation_weight,
            )
        ]
        if self.p.odometry_constraints:
            with_odom = [
                k
                for k in consecutive
                if nodes[k].odom is not None and nodes[k + 1].odom is not None
            ]
            if with_odom:
                k = np.array(with_odom)
                odom = np.array([nodes[int(i)].odom for i in k])
                odom_next = np.array([nodes[int(i) + 1].odom for i in k])
                blocks.append(
                    (
                        k,
                        relative(odom, odom_next),
                        self.p.odometry_translation_weight,
                        self.p.odometry_rotation_weight,
                    )
                )
        i_all = [np.array(ii, dtype=np.int64)] + [k for k, _, _, _ in blocks]
        j_all = [np.array(jj, dtype=np.int64)] + [k + 1 for k, _, _, _ in blocks]
        z_all = [np.array(zz, dtype=np.float64).reshape(-1, 3)] + [z for _, z, _, _ in blocks]
        wt_all = [np.array(wt, dtype=np.float64)] + [np.full(len(k), w) for k, _, w, _ in blocks]
        wr_all = [np.array(wr, dtype=np.float64)] + [np.full(len(k), w) for k, _, _, w in blocks]
        rob_all = [np.array(rob, dtype=bool)] + [np.zeros(len(k), dtype=bool) for k, *_ in blocks]
        return Residuals(
            i=np.concatenate(i_all),
            j=np.concatenate(j_all),
            z=np.concatenate(z_all),
            w_t=np.concatenate(wt_all),
            w_r=np.concatenate(wr_all),
            robust=np.concatenate(rob_all),
        )
