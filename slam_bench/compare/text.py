"""The comparison's numbers as text, shared by the Markdown, JUnit and HTML outputs so the
three say the same thing (the report's own formatting: report/tables.py)."""

from __future__ import annotations

from dataclasses import replace

from slam_bench.compare.comparison import FAILED, PASSED, SKIPPED, Comparison, MetricRow
from slam_bench.compare.significance import MANN_WHITNEY, WELCH, WELCH_MIN_N
from slam_bench.report.stats import Summary
from slam_bench.report.tables import fmt, mean_std

__all__ = ["METHOD_NOTE", "difference", "headline", "metric_name", "side", "verdict_word"]

METHOD_NOTE = (
    f"Values: mean ± sample std over the ok runs of each side (n ok/total). Significance: "
    f"{WELCH} where both sides have ≥ {WELCH_MIN_N} ok runs, else the exact two-sided "
    f"{MANN_WHITNEY} (no normality assumed; with few runs it cannot reach small p: 2 + 2 runs "
    f"give at best p = 0.33). A gated metric fails when the candidate is worse than the "
    f"baseline by more than its threshold."
)


def _scaled(s: Summary, scale: float) -> Summary:
    if scale == 1.0:
        return s

    def mul(v: float | None) -> float | None:
        return None if v is None else v * scale

    return replace(
        s,
        mean=mul(s.mean),
        std=mul(s.std),
        ci_low=mul(s.ci_low),
        ci_high=mul(s.ci_high),
        values=tuple(v * scale for v in s.values),
    )


def side(row: MetricRow, which: str) -> str:
    """'mean ± std (n ok/total)' of the baseline or the candidate, in the metric's unit."""
    s = row.baseline if which == "baseline" else row.candidate
    if s.n_total == 0 and s.n == 0:
        return "—"
    return f"{mean_std(_scaled(s, row.info.scale))} (n {s.n}/{s.n_total})"


def difference(row: MetricRow) -> str:
    """'+0.012 (+8.1 %)', with ▲ worse / ▼ better where the metric has a better side."""
    d = row.difference
    if d is None:
        return "—"
    text = f"{'+' if d > 0 else ''}{fmt(d * row.info.scale)}"
    if row.relative is not None:
        text += f" ({row.relative * 100:+.1f} %)"
    worse = row.worse
    if worse is not None and d != 0:
        text += " worse" if worse else " better"
    return text


def metric_name(row: MetricRow) -> str:
    unit = f" [{row.info.unit}]" if row.info.unit else ""
    return f"{row.info.label}{unit}"


def verdict_word(row: MetricRow) -> str:
    if row.verdict is None:
        return ""
    return {PASSED: "pass", FAILED: "FAIL"}.get(row.verdict.status, "skipped")


def headline(comparison: Comparison) -> str:
    """One line: the gate's result."""
    n = len(comparison.verdicts)
    failed = comparison.count(FAILED)
    if n == 0:
        return "no thresholds: nothing gated"
    skipped = comparison.count(SKIPPED)
    tail = f", {skipped} skipped" if skipped else ""
    if failed:
        return f"{failed} of {n} gated checks failed{tail}"
    return f"all {n - skipped} gated checks passed{tail}"
