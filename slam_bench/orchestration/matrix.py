"""The benchmark matrix: sequences x algorithms x iterations, as RunSpecs.

Each run carries a config hash over exactly what can change its outcome (the sequence's reader
options and time window, the algorithm's command, parameters, remappings and outputs, the
playback rate, the metric parameters, and the sha256 of every input file). `--resume` reuses a
finished run only when that hash is unchanged. Not in it: iterations, jobs, executor, output
folder and the limits (a longer time limit does not change a run that already finished).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from slam_bench.orchestration.config import BenchmarkConfig, SequenceConfig
from slam_bench.orchestration.prepare import PreparedSequence
from slam_bench.orchestration.run_spec import AlgorithmSpec, RunResult, RunSpec, SequenceSpec
from slam_bench.protocol import Topics
from slam_bench.results import layout

UNASSIGNED_DOMAIN = -1  # a RunSpec's domain id before an executor gives it a free one


@dataclass(frozen=True)
class MatrixEntry:
    """One run to execute, or (error set) one that fails because its sequence is unusable."""

    spec: RunSpec
    error: str | None = None

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.spec.sequence.name, self.spec.algorithm.name, self.spec.iteration)

    @property
    def label(self) -> str:
        return f"{self.key[0]}/{self.key[1]}/run-{self.key[2]}"


def canonical_hash(obj: Any) -> str:
    """sha256 of a canonical JSON form (sorted keys, no whitespace), as hex."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def run_hash(
    cfg: BenchmarkConfig, seq: SequenceConfig, input_sha256: dict[str, str], alg: AlgorithmSpec
) -> str:
    """What the run's result depends on; file contents by digest, not by path."""
    return canonical_hash(
        {
            "sequence": {
                "name": seq.name,
                "reader_options": seq.reader_options(),
                "synthetic": seq.synthetic,
                "start_offset": seq.start_offset,
                "duration": seq.duration,
                "inputs": sorted(input_sha256.values()),
                # only when perturbed, so configs from before it keep their hash
                **({"perturb": seq.perturb} if seq.perturb else {}),
            },
            "algorithm": {
                "command": alg.builtin or alg.command,  # a builtin's path may differ per machine
                "parameters": alg.parameters,
                "remappings": alg.remappings,
                "pose": [alg.pose_topic, alg.pose_type],
                "map_topic": alg.map_topic,
                "env": alg.env,
                # only where it is not the default, so configs from before it keep their hash
                **(
                    {}
                    if alg.final_trajectory_topic == Topics.FINAL_TRAJECTORY
                    else {"final_trajectory_topic": alg.final_trajectory_topic}
                ),
            },
            "rate": cfg.rate,
            "metrics": cfg.metrics,
        }
    )


def expand(
    cfg: BenchmarkConfig, prepared: dict[str, PreparedSequence], output_dir: Path
) -> list[MatrixEntry]:
    """Every run in order sequence, algorithm, iteration (iterations of one cell adjacent, so
    with --jobs N they run side by side)."""
    entries: list[MatrixEntry] = []
    for seq in cfg.sequences:
        prep = prepared[seq.name]
        seq_spec = replace(
            prep.spec
            or SequenceSpec(
                name=seq.name, path=str(seq.path or ""), reader_options=seq.reader_options()
            ),
            perturb=seq.perturb,
        )
        for alg in cfg.algorithms:
            digest = run_hash(cfg, seq, seq_spec.input_sha256, alg)
            for k in range(1, cfg.iterations_of(alg) + 1):
                spec = RunSpec(
                    sequence=seq_spec,
                    algorithm=alg,
                    iteration=k,
                    output_dir=str(
                        layout.run_dir(Path(output_dir).resolve(), seq.name, alg.name, k)
                    ),
                    domain_id=UNASSIGNED_DOMAIN,
                    rate=cfg.rate,
                    start_offset_s=seq.start_offset,
                    duration_s=seq.duration,
                    seed=k,
                    limits=cfg.limits,
                    metric_parameters=dict(cfg.metrics),
                    config_hash=digest,
                    network=cfg.network,
                    map_budget_bytes=cfg.map_budget_bytes,
                )
                entries.append(MatrixEntry(spec=spec, error=prep.error))
    return entries


def with_domain(spec: RunSpec, domain_id: int) -> RunSpec:
    return replace(spec, domain_id=domain_id)


def failed_result(spec: RunSpec, reason: str) -> RunResult:
    """A run that failed before (or outside) its own supervision: bad input, harness error."""
    return RunResult(
        sequence=spec.sequence.name,
        algorithm=spec.algorithm.name,
        iteration=spec.iteration,
        status=layout.STATUS_FAILED,
        reason=reason,
        dir=spec.output_dir,
    )
