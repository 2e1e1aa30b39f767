"""The report's tables as HTML: accuracy (ATE RMSE, RPE, Kümmerle relations), resources,
failed runs, the run index and provenance. Numbers come from aggregate.py, the same as the plots.

Each accuracy table of the per-scan trajectory (the headline: what a robot has while it moves)
is followed by the same measure on the final trajectories, for the SLAMs that published one
(metrics.json "final_trajectory"); without any, nothing is shown."""

from __future__ import annotations

import json
import math
from pathlib import Path

from slam_bench.protocol import FINAL_TRAJECTORY_SECTION as FINAL
from slam_bench.report import aggregate as agg
from slam_bench.report.html import Markup, el, href
from slam_bench.report.loading import Results
from slam_bench.report.paths import run_page
from slam_bench.report.stats import Summary

MIB = 1.0 / 2**20


def fmt(v: float | None, digits: int = 4) -> str:
    """`digits` significant digits; scientific only outside [1e-4, 1e6), where plain
    notation would hide the digits that matter."""
    if v is None:
        return "—"
    if v != 0 and (abs(v) >= 1e6 or abs(v) < 1e-4):
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}"


def mean_std(s: Summary, digits: int = 4) -> str:
    """ "mean ± std" with the std to 3 significant digits and the mean to the same decimals."""
    if s.mean is None:
        return "—"
    if s.std is None:
        return fmt(s.mean, digits)
    if s.std == 0 or not math.isfinite(s.std):
        return f"{fmt(s.mean, digits)} ± 0"
    decimals = 2 - int(math.floor(math.log10(abs(s.std))))
    if decimals < 0 or decimals > 9 or abs(s.mean) >= 1e6:
        return f"{fmt(s.mean, digits)} ± {fmt(s.std, 3)}"
    return f"{s.mean:.{decimals}f} ± {s.std:.{decimals}f}"


def n_text(s: Summary) -> Markup:
    return el("span", f"(n {s.n}/{s.n_total})", class_="n")


def summary_cell(s: Summary, best: bool, **data: str) -> Markup:
    classes = ["num"]
    if best:
        classes.append("best")
    if s.n == 0:
        classes.append("none")
    elif s.n < s.n_total:
        classes.append("partial")
    return el(
        "td",
        mean_std(s),
        " ",
        n_text(s),
        class_=" ".join(classes),
        data_mean="" if s.mean is None else repr(s.mean),
        data_std="" if s.std is None else repr(s.std),
        data_n=s.n,
        data_total=s.n_total,
        **data,
    )


FINAL_NOTE = (
    "Final trajectory: the whole sequence as the SLAM sees it once the sequence has "
    "ended (a graph SLAM: after its final optimisation), shown only for the SLAMs "
    "that publish one. The per-scan table above is the headline: it is what a robot "
    "has while it moves, and what every SLAM has."
)


def comparison_table(
    results: Results,
    sequences: list[str],
    get: agg.Getter,
    table_id: str,
    unit: str,
    algorithms: list[str] | None = None,
) -> Markup:
    """Rows = sequences, columns = algorithms (all, or those given), best (lowest mean) per row
    marked."""
    algs = results.algorithms if algorithms is None else algorithms
    head = el("tr", el("th", "sequence"), [el("th", a) for a in algs])
    rows = []
    for seq in sequences:
        sums = {a: agg.cell_summary(results, seq, a, get) for a in algs}
        means = [s.mean for s in sums.values() if s.mean is not None]
        best = min(means) if means else None
        cells = [
            summary_cell(
                sums[a],
                best is not None and sums[a].mean == best,
                data_sequence=seq,
                data_algorithm=a,
            )
            for a in algs
        ]
        rows.append(el("tr", el("th", seq, scope="row"), cells))
    return el(
        "table",
        el("caption", f"{unit}; lower is better; ★ best in row"),
        el("thead", head),
        el("tbody", rows),
        id=table_id,
        class_="compare",
    )


def final_table(
    results: Results, sequences: list[str], get: agg.Getter, table_id: str, unit: str
) -> Markup:
    """`get` on the final trajectories, columns = the algorithms with at least one value;
    empty when there is none."""
    algs = [
        a
        for a in results.algorithms
        if any(get(r) is not None for s in sequences for r in results.cell(s, a))
    ]
    if not algs:
        return Markup("")
    return comparison_table(
        results, sequences, get, table_id, f"final trajectory: {unit}", algorithms=algs
    )


def _with_final_note(tables: Markup) -> Markup:
    return Markup(tables + el("p", FINAL_NOTE, class_="note")) if tables else tables


def rmse_section(results: Results) -> Markup:
    seqs = [n for n in results.sequence_names if results.sequences[n].has_reference]
    if not seqs:
        return el(
            "p", "No sequence has a reference trajectory, so there is no RMSE table.", class_="note"
        )
    return Markup(
        comparison_table(results, seqs, agg.metric("ate_rmse"), "rmse-table", "ATE RMSE in metres")
        + el(
            "p",
            "Cells: mean ± sample standard deviation of the runs' ATE RMSE over the ok "
            "iterations; (n ok/total) counts every run, failed and timed-out ones included. "
            "Only sequences with a reference trajectory are listed.",
            class_="note",
        )
        + _with_final_note(
            final_table(
                results, seqs, agg.deep(FINAL, "ate_rmse"), "final-rmse-table", "ATE RMSE in metres"
            )
        )
    )


def relations_section(results: Results) -> Markup:
    seqs = [n for n in results.sequence_names if results.sequences[n].has_relations]
    if not seqs:
        return el("p", "No sequence has Kümmerle relations.", class_="note")
    return Markup(
        el("h3", "Translation error")
        + comparison_table(
            results,
            seqs,
            agg.deep("relations", "translation_mean"),
            "relations-translation-table",
            "mean relation translation error, m",
        )
        + el("h3", "Rotation error")
        + comparison_table(
            results,
            seqs,
            agg.rotation_deg,
            "relations-rotation-table",
            "mean relation rotation error, degrees",
        )
        + el(
            "p",
            "Each run's value is the mean absolute error over the relations it could be "
            "evaluated on (Kümmerle et al. 2009); cells are mean ± std of that value over "
            "the ok iterations.",
            class_="note",
        )
        + _with_final_note(
            Markup(
                final_table(
                    results,
                    seqs,
                    agg.deep(FINAL, "relations", "translation_mean"),
                    "final-relations-translation-table",
                    "mean relation translation error, m",
                )
                + final_table(
                    results,
                    seqs,
                    agg.rotation_deg_in(FINAL),
                    "final-relations-rotation-table",
                    "mean relation rotation error, degrees",
                )
            )
        )
    )


def rpe_section(results: Results) -> Markup:
    """Relative pose error, where the evaluator computed it (sequences with a reference)."""
    with_rpe = [r for r in results.runs if isinstance(r.metrics.get("rpe"), dict)]
    seqs = [n for n in results.sequence_names if any(r.sequence == n for r in with_rpe)]
    if not seqs:
        return el("p", "No run has a relative pose error.", class_="note")
    rpe = with_rpe[0].metrics["rpe"]
    delta = f"{rpe.get('delta', '?')} {rpe.get('delta_unit', '')}".strip()
    return Markup(
        comparison_table(
            results,
            seqs,
            agg.deep("rpe", "translation", "rmse"),
            "rpe-translation-table",
            f"RPE translation RMSE over {delta}, m",
        )
        + comparison_table(
            results,
            seqs,
            agg.deep("rpe", "rotation_deg", "rmse"),
            "rpe-rotation-table",
            f"RPE rotation RMSE over {delta}, degrees",
        )
        + _with_final_note(
            Markup(
                final_table(
                    results,
                    seqs,
                    agg.deep(FINAL, "rpe", "translation", "rmse"),
                    "final-rpe-translation-table",
                    f"RPE translation RMSE over {delta}, m",
                )
                + final_table(
                    results,
                    seqs,
                    agg.deep(FINAL, "rpe", "rotation_deg", "rmse"),
                    "final-rpe-rotation-table",
                    f"RPE rotation RMSE over {delta}, degrees",
                )
            )
        )
    )


def resources_table(results: Results) -> Markup:
    cols = [
        ("CPU s", agg.resource("cpu_seconds"), "pm"),
        ("peak RSS MiB", agg.resource("peak_rss_bytes", scale=MIB), "max"),
        ("per-scan median ms", agg.resource("per_scan_latency_ms", "median"), "pm"),
        ("per-scan p95 ms", agg.resource("per_scan_latency_ms", "p95"), "max"),
        ("real-time factor", agg.resource("real_time_factor"), "pm"),
        ("wall s", agg.resource("wall_time_s"), "pm"),
    ]
    head = el(
        "tr",
        el("th", "algorithm"),
        el("th", "sequence"),
        el("th", "runs ok"),
        [el("th", c[0]) for c in cols],
    )
    rows = []
    for alg in results.algorithms:
        seqs = [s for s in results.sequence_names if results.cell(s, alg)]
        for i, seq in enumerate(seqs):
            cells = []
            for _, get, kind in cols:
                s = agg.cell_summary(results, seq, alg, get)
                text = mean_std(s, 3)
                if kind == "max" and s.values:
                    text += f" (max {fmt(max(s.values), 3)})"
                cells.append(el("td", text, class_="num"))
            total = len(results.cell(seq, alg))
            n_ok = sum(r.ok for r in results.cell(seq, alg))
            alg_cell = el("th", alg, rowspan=len(seqs), scope="rowgroup") if i == 0 else None
            rows.append(
                el("tr", alg_cell, el("td", seq), el("td", f"{n_ok}/{total}", class_="num"), cells)
            )
    return Markup(
        el("table", el("thead", head), el("tbody", rows), id="resources-table")
        + el(
            "p",
            "Mean ± std over the ok runs of each sequence (max: the worst run). CPU s: "
            "user + system time of the SLAM process tree; real-time factor: sequence "
            "duration / wall time (above 1 is faster than real time).",
            class_="note",
        )
    )


def failures_section(results: Results, index_dir: Path, report_dir: Path) -> Markup:
    bad = [r for r in results.runs if not r.ok]
    incomplete = [r for r in results.runs if r.ok and r.problems]
    parts: list[Markup] = []
    broken = [s for s in results.sequences.values() if s.error]
    if broken:
        parts.append(el("h3", "Sequences that could not be prepared"))
        parts.append(
            el(
                "ul",
                [el("li", el("strong", s.name), ": ", s.error) for s in broken],
                id="sequence-errors",
            )
        )
    if not bad:
        parts.append(el("p", "Every run finished with status ok.", class_="note"))
    else:
        rows = [
            el(
                "tr",
                el("td", r.sequence),
                el("td", r.algorithm),
                el(
                    "td",
                    el("a", f"run-{r.iteration}", href=href(index_dir, run_page(report_dir, r))),
                ),
                el("td", r.status, class_=f"status-{r.status}"),
                el("td", r.reason or "no reason recorded"),
                el("td", fmt(r.wall_time_s, 3), class_="num"),
            )
            for r in bad
        ]
        parts.append(
            el(
                "table",
                el(
                    "thead",
                    el(
                        "tr",
                        [
                            el("th", h)
                            for h in ("sequence", "algorithm", "run", "status", "reason", "wall s")
                        ],
                    ),
                ),
                el("tbody", rows),
                id="failures-table",
            )
        )
        parts.append(
            el(
                "p",
                "These runs count in every cell's n total and contribute no value to its mean.",
                class_="note",
            )
        )
    if incomplete:
        rows = [el("tr", el("td", r.label), el("td", "; ".join(r.problems))) for r in incomplete]
        parts.append(el("h3", "Ok runs with missing or unreadable files"))
        parts.append(
            el(
                "table",
                el("thead", el("tr", el("th", "run"), el("th", "problem"))),
                el("tbody", rows),
                id="incomplete-table",
            )
        )
    return Markup("".join(parts))


def run_index(results: Results, index_dir: Path, report_dir: Path) -> Markup:
    algs = results.algorithms
    rows = []
    for seq in results.sequence_names:
        cells = []
        for alg in algs:
            links = [
                el(
                    "a",
                    f"{r.iteration}",
                    href=href(index_dir, run_page(report_dir, r)),
                    class_=f"status-{r.status}",
                    title=f"{r.status}: {r.reason or ''}",
                )
                for r in results.cell(seq, alg)
            ]
            cells.append(el("td", _join(links, Markup(" · ")) if links else "—"))
        rows.append(el("tr", el("th", seq, scope="row"), cells))
    return el(
        "table",
        el("thead", el("tr", el("th", "sequence"), [el("th", a) for a in algs])),
        el("tbody", rows),
        id="run-index",
    )


def provenance_section(results: Results) -> Markup:
    src_rows = []
    for name in results.sequence_names:
        info = results.sequences[name]
        for s in info.sources or [{"path": "(no source recorded)"}]:
            src_rows.append(
                el(
                    "tr",
                    el("td", name),
                    el("td", el("code", s.get("path", ""))),
                    el("td", el("code", s.get("sha256", "—"))),
                )
            )
    return Markup(
        el(
            "dl",
            el("dt", "created"),
            el("dd", results.created or "—"),
            el("dt", "last updated"),
            el("dd", results.updated or "—"),
            el("dt", "config hash"),
            el("dd", el("code", results.config_hash or "—")),
            el("dt", "results folder"),
            el("dd", el("code", str(results.root.resolve()))),
            class_="kv",
        )
        + el("h3", "Inputs (sha256)")
        + el(
            "table",
            el("thead", el("tr", el("th", "sequence"), el("th", "file"), el("th", "sha256"))),
            el("tbody", src_rows),
            id="inputs",
        )
        + el("h3", "Software")
        + _kv(results.software)
        + el("h3", "Machine")
        + _kv(results.machine)
        + el("h3", "Configuration")
        + el("pre", json.dumps(results.config, indent=2, sort_keys=False, default=str))
    )


def _kv(obj: object) -> Markup:
    if isinstance(obj, dict) and obj:
        items = []
        for k, v in obj.items():
            text = v if isinstance(v, (str, int, float)) else json.dumps(v, default=str)
            if str(k).endswith("_bytes") and isinstance(v, int):
                text = f"{v} ({v / 2**30:.1f} GiB)"
            items += [el("dt", k), el("dd", text)]
        return el("dl", items, class_="kv")
    if obj in (None, {}, ""):
        return el("p", "not recorded", class_="note")
    return el("pre", json.dumps(obj, indent=2, default=str))


def _join(items: list[Markup], sep: Markup) -> Markup:
    return Markup(sep.join(items))
