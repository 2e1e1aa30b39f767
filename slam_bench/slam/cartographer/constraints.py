"""Loop-closure constraints between a node and a finished submap (cartographer's
ConstraintBuilder2D): only within max_constraint_distance of the current estimate, only a
sampled fraction per submap, branch-and-bound within the search window, accepted at or
above min_score, then refined by the least-squares matcher with the loop-closure weights."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from slam_bench.core.geometry import compose, inverse, relative
from slam_bench.slam.cartographer.branch_and_bound import PrecomputationStack, match_full
from slam_bench.slam.cartographer.params import CartographerParams
from slam_bench.slam.cartographer.scan_matching import refine
from slam_bench.slam.cartographer.submaps import Submap


class FixedRatioSampler:
    """Cartographer's common::FixedRatioSampler: pass a pulse while samples/pulses < ratio."""

    def __init__(self, ratio: float) -> None:
        self.ratio = float(ratio)
        self.pulses = 0
        self.samples = 0

    def pulse(self) -> bool:
        self.pulses += 1
        if self.samples / self.pulses < self.ratio:
            self.samples += 1
            return True
        return False


@dataclass(frozen=True)
class Constraint:
    """Pose of node `node` in the frame of submap `submap` (z), with its weights; `loop`
    constraints (between a node and a submap it was not inserted into) get the Huber loss."""

    submap: int
    node: int
    z: np.ndarray
    w_t: float
    w_r: float
    loop: bool


@dataclass
class SearchStats:
    """Wall time of every branch-and-bound search (s) and how many were accepted."""

    seconds: list[float] = field(default_factory=list)
    accepted: int = 0


class ConstraintBuilder:
    def __init__(self, p: CartographerParams) -> None:
        self.p = p
        self.samplers: dict[int, FixedRatioSampler] = {}
        self.stacks: dict[int, PrecomputationStack] = {}
        self.stats = SearchStats()

    def stack(self, submap: Submap) -> PrecomputationStack:
        """The submap's max-grids, computed once, when it is first searched."""
        st = self.stacks.get(submap.id)
        if st is None:
            st = PrecomputationStack(submap.prob, self.p.branch_and_bound_depth)
            self.stacks[submap.id] = st
        return st

    def maybe_constraint(
        self,
        submap: Submap,
        submap_global: np.ndarray,
        node_id: int,
        points: np.ndarray,
        node_global: np.ndarray,
    ) -> Constraint | None:
        """A loop-closure constraint, or None when out of range, not sampled or no match."""
        initial_rel = relative(submap_global, node_global)
        max_distance = self.p.max_constraint_distance
        if float(np.hypot(initial_rel[0], initial_rel[1])) > max_distance:
            return None
        sampler = self.samplers.setdefault(submap.id, FixedRatioSampler(self.p.sampling_ratio))
        if not sampler.pulse():
            return None
        return self.compute(submap, node_id, points, compose(submap.local_pose, initial_rel))

    def compute(
        self, submap: Submap, node_id: int, points: np.ndarray, initial_local: np.ndarray
    ) -> Constraint | None:
        """Search around `initial_local` (the node's pose guess in the submap's local frame)."""
        t0 = time.perf_counter()
        found = match_full(
            self.stack(submap),
            submap.origin,
            submap.resolution,
            points,
            initial_local,
            self.p.bb_linear_search_window,
            self.p.bb_angular_search_window,
            self.p.min_score,
        )
        pose = None
        if found is not None:
            best, _ = found
            pose = refine(
                submap,
                points,
                best[:2],
                best,
                self.p.lc_ceres_occupied_space_weight,
                self.p.lc_ceres_translation_weight,
                self.p.lc_ceres_rotation_weight,
                self.p.lc_ceres_max_iterations,
            )
        self.stats.seconds.append(time.perf_counter() - t0)
        if pose is None:
            return None
        self.stats.accepted += 1
        z = compose(inverse(submap.local_pose), pose)
        return Constraint(
            submap=submap.id,
            node=node_id,
            z=z,
            w_t=self.p.loop_closure_translation_weight,
            w_r=self.p.loop_closure_rotation_weight,
            loop=True,
        )
