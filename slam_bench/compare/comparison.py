"""Two results folders side by side: runs matched by (sequence, algorithm), every metric both
have summarised over each side's iterations, the difference, its significance, and the gate.

Both folders are read by report/loading.py, the one reader of results folders, and summarised
by report/stats.py, so a number here is the number the two reports show. As there, only ok runs
give values and n counts every run; `ok_fraction` (the share of ok runs) is compared as a metric
of its own, so a change that makes runs fail is seen even where the survivors look fine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from slam_bench.compare.keys import HEADLINE, LOWER, OK_FRACTION, MetricInfo, info, run_values
from slam_bench.compare.significance import Significance, significance
from slam_bench.compare.thresholds import Threshold, Thresholds
from slam_bench.report.loading import Results, RunRecord, load_results
from slam_bench.report.stats import Summary, summarize

__all__ = [
    "PASSED",
    "FAILED",
    "SKIPPED",
    "Cell",
    "Comparison",
    "MetricRow",
    "Verdict",
    "compare_results",
    "load_pair",
]

PASSED, FAILED, SKIPPED = "passed", "failed", "skipped"
_HEADLINE_ORDER = {m.key: i for i, m in enumerate(HEADLINE)}


@dataclass(frozen=True)
class Verdict:
    threshold: Threshold
    status: str  # PASSED, FAILED or SKIPPED
    message: str  # one line, for the JUnit failure and the tables


@dataclass(frozen=True)
class MetricRow:
    key: str
    info: MetricInfo
    baseline: Summary
    candidate: Summary
    significance: Significance
    verdict: Verdict | None = None  # None: not gated

    @property
    def difference(self) -> float | None:
        if self.baseline.mean is None or self.candidate.mean is None:
            return None
        return self.candidate.mean - self.baseline.mean

    @property
    def relative(self) -> float | None:
        d = self.difference
        if d is None or not self.baseline.mean:
            return None
        return d / abs(self.baseline.mean)

    @property
    def worse(self) -> bool | None:
        """True when the candidate is worse (by the metric's better side), None without one."""
        d, direction = self.difference, self.info.direction
        if d is None or direction is None or d == 0:
            return None if d is None or direction is None else False
        return d > 0 if direction == LOWER else d < 0

    @property
    def on_both_sides(self) -> bool:
        return self.baseline.n > 0 and self.candidate.n > 0


@dataclass
class Cell:
    sequence: str
    algorithm: str
    baseline_runs: list[RunRecord]
    candidate_runs: list[RunRecord]
    rows: list[MetricRow] = field(default_factory=list)
    # metric parameters that differ between the sides ("ate.alignment: se2 → none"): the same
    # metric computed another way is not comparable, so the outputs say so next to the numbers
    parameter_changes: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        return f"{self.sequence} / {self.algorithm}"

    @property
    def gated(self) -> list[MetricRow]:
        return [r for r in self.rows if r.verdict is not None]

    def one_sided(self) -> tuple[list[str], list[str]]:
        """Keys only the baseline has, and keys only the candidate has (not gated ones)."""
        only_b = [r.key for r in self.rows if r.baseline.n and not r.candidate.n]
        only_c = [r.key for r in self.rows if r.candidate.n and not r.baseline.n]
        return only_b, only_c


@dataclass
class Comparison:
    baseline: Results
    candidate: Results
    thresholds: Thresholds
    cells: list[Cell]

    @property
    def verdicts(self) -> list[tuple[Cell, MetricRow, Verdict]]:
        return [(c, r, r.verdict) for c in self.cells for r in c.rows if r.verdict is not None]

    def count(self, status: str) -> int:
        return sum(v.status == status for _, _, v in self.verdicts)

    @property
    def exit_code(self) -> int:
        """1 when any threshold is crossed, else 0 (bad input never gets this far: 2)."""
        return 1 if self.count(FAILED) else 0


def load_pair(baseline_dir: Path, candidate_dir: Path) -> tuple[Results, Results]:
    return load_results(Path(baseline_dir)), load_results(Path(candidate_dir))


def compare_results(baseline: Results, candidate: Results, thresholds: Thresholds) -> Comparison:
    pairs = _pairs(baseline, candidate)
    cells = [_cell(baseline, candidate, seq, alg, thresholds) for seq, alg in pairs]
    known_metrics = {r.key for c in cells for r in c.rows}
    thresholds.check_names(
        known_metrics,
        set(baseline.sequence_names) | set(candidate.sequence_names),
        set(baseline.algorithms) | set(candidate.algorithms),
    )
    return Comparison(baseline, candidate, thresholds, cells)


def _pairs(baseline: Results, candidate: Results) -> list[tuple[str, str]]:
    """(sequence, algorithm) of either side: the baseline's order, then what only the
    candidate has."""
    seen: dict[tuple[str, str], None] = {}
    for results in (baseline, candidate):
        for r in results.runs:
            seen.setdefault((r.sequence, r.algorithm), None)
    return list(seen)


def _cell(
    baseline: Results, candidate: Results, seq: str, alg: str, thresholds: Thresholds
) -> Cell:
    cell = Cell(seq, alg, baseline.cell(seq, alg), candidate.cell(seq, alg))
    cell.parameter_changes = _parameter_changes(cell)
    base_values = [run_values(r) for r in cell.baseline_runs if r.ok]
    cand_values = [run_values(r) for r in cell.candidate_runs if r.ok]
    keys = {k for values in (*base_values, *cand_values) for k in values}
    if cell.baseline_runs or cell.candidate_runs:
        keys.add(OK_FRACTION)
    for key in sorted(keys, key=lambda k: (_HEADLINE_ORDER.get(k, len(_HEADLINE_ORDER)), k)):
        b = _summary(key, cell.baseline_runs, base_values)
        c = _summary(key, cell.candidate_runs, cand_values)
        sig = significance(b.values, c.values, thresholds.alpha)
        row = MetricRow(key, info(key), b, c, sig)
        threshold = thresholds.for_check(seq, alg, key)
        if threshold is not None:
            row = MetricRow(key, row.info, b, c, sig, _verdict(row, threshold, cell))
        cell.rows.append(row)
    return cell


def _parameter_changes(cell: Cell) -> list[str]:
    """Differences of metrics.json `parameters` between the first ok run of each side."""
    sides = []
    for runs in (cell.baseline_runs, cell.candidate_runs):
        first = next((r for r in runs if r.ok), None)
        if first is None:
            return []
        params = first.metrics.get("parameters")
        sides.append(_leaves(params if isinstance(params, dict) else {}, ""))
    base, cand = sides
    return [
        f"{k}: {base.get(k, '—')} → {cand.get(k, '—')}"
        for k in sorted(set(base) | set(cand))
        if base.get(k) != cand.get(k)
    ]


def _leaves(obj: dict, prefix: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for k, v in obj.items():
        if isinstance(v, dict):
            out.update(_leaves(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = repr(v)
    return out


def _summary(key: str, runs: list[RunRecord], ok_values: list[dict[str, float]]) -> Summary:
    if key == OK_FRACTION:
        return summarize([1.0 if r.ok else 0.0 for r in runs]) if runs else summarize([])
    return summarize([v.get(key) for v in ok_values], n_total=len(runs))


def _verdict(row: MetricRow, t: Threshold, cell: Cell) -> Verdict:
    b, c = row.baseline, row.candidate
    if not cell.candidate_runs:
        return Verdict(t, FAILED, "not run in the candidate")
    if b.mean is None:
        return Verdict(t, SKIPPED, f"the baseline has no value ({b.n} of {b.n_total} runs)")
    if c.mean is None:
        return Verdict(t, FAILED, f"the candidate has no value ({c.n} of {c.n_total} runs)")
    worse_by = (c.mean - b.mean) * (1.0 if t.direction == LOWER else -1.0)
    allowed = t.allowance(b.mean)
    # rounding of means of identical runs must not fail an allowance of 0
    tolerance = 1e-12 * max(1.0, abs(b.mean), abs(c.mean))
    crossed = worse_by > allowed + tolerance
    limit = (
        f"worse by {worse_by:.4g} (allowed {allowed:.4g}: {t.describe()})"
        if crossed
        else f"within the limit: {t.describe()}"
    )
    if crossed and t.significant and row.significance.significant is not True:
        return Verdict(
            t,
            PASSED,
            f"worse by {worse_by:.4g} (beyond {allowed:.4g}) but not "
            f"significant: {row.significance.text()}",
        )
    return Verdict(t, FAILED if crossed else PASSED, limit)
