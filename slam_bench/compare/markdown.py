"""The comparison as Markdown, sized for a pull-request comment: the gate's result, the gated
checks, the headline metrics of every (sequence, algorithm), the other metrics folded away."""

from __future__ import annotations

from slam_bench.compare import text
from slam_bench.compare.comparison import FAILED, Cell, Comparison, MetricRow

__all__ = ["markdown"]

# GitHub refuses a comment over 65,536 characters; past this the folded table of the other
# metrics is left to the HTML page (it is the part a reviewer needs least).
MAX_CHARS = 60_000
_HEAD = ("sequence", "algorithm", "metric", "baseline", "candidate", "difference", "significance")


def markdown(comparison: Comparison) -> str:
    mark = "❌" if comparison.exit_code else "✅"
    lines = [
        f"## slam-bench compare: {mark} {text.headline(comparison)}",
        "",
        f"Baseline `{comparison.baseline.root}` · candidate `{comparison.candidate.root}`",
    ]
    if comparison.thresholds.source is not None:
        lines[-1] += f" · thresholds `{comparison.thresholds.source}`"
    lines += ["", text.METHOD_NOTE, ""]
    verdicts = comparison.verdicts
    if verdicts:
        lines += [
            "### Gated checks",
            "",
            _row((*_HEAD, "threshold", "result")),
            _row(("---",) * (len(_HEAD) + 2)),
        ]
        failed_first = sorted(verdicts, key=lambda v: v[2].status != FAILED)
        for cell, row, verdict in failed_first:
            lines.append(
                _row((*_cells(cell, row), verdict.message, f"**{text.verdict_word(row)}**"))
            )
        lines.append("")
    lines += _unmatched(comparison)
    head = [(c, r) for c in comparison.cells for r in c.rows if r.info.headline and r.on_both_sides]
    if head:
        lines += ["### Headline metrics", "", _row(_HEAD), _row(("---",) * len(_HEAD))]
        lines += [_row(_cells(c, r)) for c, r in head]
        lines.append("")
    others = [
        (c, r) for c in comparison.cells for r in c.rows if not r.info.headline and r.on_both_sides
    ]
    main = "\n".join(lines).rstrip() + "\n"
    if not others:
        return main
    folded = "\n".join(
        [
            "",
            f"<details><summary>Every other metric both sides have ({len(others)})</summary>",
            "",
            _row(_HEAD),
            _row(("---",) * len(_HEAD)),
            *(_row(_cells(c, r)) for c, r in others),
            "",
            "</details>",
            "",
        ]
    )
    if len(main) + len(folded) > MAX_CHARS:
        return main + (
            f"\n{len(others)} more metrics both sides have are on the HTML page "
            "(index.html beside this file): all of them would make this too long "
            "for a comment.\n"
        )
    return main + folded


def _cells(cell: Cell, row: MetricRow) -> tuple[str, ...]:
    return (
        cell.sequence,
        cell.algorithm,
        text.metric_name(row),
        text.side(row, "baseline"),
        text.side(row, "candidate"),
        text.difference(row),
        row.significance.text(),
    )


def _unmatched(comparison: Comparison) -> list[str]:
    """Cells one side lacks, and metrics one side lacks: said, never silently dropped."""
    out = []
    for cell in comparison.cells:
        if not cell.candidate_runs:
            out.append(f"- {cell.label}: only in the baseline (not run in the candidate)")
        elif not cell.baseline_runs:
            out.append(f"- {cell.label}: only in the candidate (no baseline to compare with)")
        else:
            if cell.parameter_changes:
                out.append(
                    f"- {cell.label}: metric parameters differ, so those metrics are "
                    f"not comparable: {'; '.join(cell.parameter_changes)}"
                )
            only_b, only_c = cell.one_sided()
            if only_b:
                out.append(f"- {cell.label}: only the baseline has {', '.join(only_b)}")
            if only_c:
                out.append(f"- {cell.label}: only the candidate has {', '.join(only_c)}")
    return ["### Not compared, or not alike", "", *out, ""] if out else []


def _row(cells: tuple[str, ...]) -> str:
    return "| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |"
