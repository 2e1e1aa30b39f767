"""The comparison as one HTML page in the report's style (report/html.py, its stylesheet):
the gate, both sides' final maps side by side at one scale, and every metric of every
(sequence, algorithm). Opens from file:// like the report; its images sit in img/ beside it."""

from __future__ import annotations

from pathlib import Path

from slam_bench.compare import text
from slam_bench.compare.comparison import FAILED, Cell, Comparison, MetricRow
from slam_bench.report import aggregate as agg
from slam_bench.report import file_cache
from slam_bench.report.html import Markup, el, href, page
from slam_bench.report.map_images import MapInfo, crop_known, row_scale, save_png, scaled_image
from slam_bench.report.paths import run_page
from slam_bench.results import layout
from slam_bench.results.atomic import write_text

__all__ = ["write_html"]

SIDES = ("baseline", "candidate")
_HEAD = ("metric", "baseline", "candidate", "difference", "significance", "gate")


def write_html(comparison: Comparison, out_dir: Path) -> Path:
    index = out_dir / "index.html"
    verdict = "failed" if comparison.exit_code else "passed"
    body = [
        el(
            "p",
            el("strong", text.headline(comparison)),
            id="verdict",
            class_=f"status-{'failed' if comparison.exit_code else 'ok'}",
            data_verdict=verdict,
        ),
        el("p", text.METHOD_NOTE, class_="note"),
        _sources(comparison, out_dir),
        _section("gate", "Gated checks", _gate_table(comparison)),
        _section("maps", "Final maps", _maps(comparison, out_dir)),
        _section("metrics", "Metrics", *[_cell_metrics(c) for c in comparison.cells]),
    ]
    write_text(
        index,
        page(
            "slam_bench comparison",
            body,
            subtitle=f"{len(comparison.cells)} sequence × algorithm cells",
        ),
    )
    return index


def _section(anchor: str, title: str, *content: object) -> Markup:
    return el("section", el("h2", title), *content, id=anchor)


def _sources(comparison: Comparison, out_dir: Path) -> Markup:
    items = []
    for name, results in zip(SIDES, (comparison.baseline, comparison.candidate)):
        report = results.root / layout.REPORT_DIR / "index.html"
        link = el("a", "report", href=href(out_dir, report)) if report.is_file() else "no report"
        items += [
            el("dt", name),
            el(
                "dd",
                el("code", str(results.root)),
                " · created ",
                results.created or "?",
                " · ",
                link,
            ),
        ]
    return el("dl", items, class_="kv")


def _gate_table(comparison: Comparison) -> Markup:
    verdicts = comparison.verdicts
    if not verdicts:
        return el(
            "p", "No thresholds file: nothing is gated (compare --thresholds FILE).", class_="note"
        )
    rows = [
        el(
            "tr",
            el("td", cell.sequence),
            el("td", cell.algorithm),
            el("td", row.key),
            el("td", text.side(row, "baseline"), class_="num"),
            el("td", text.side(row, "candidate"), class_="num"),
            el("td", text.difference(row), class_="num"),
            el("td", v.message),
            el("td", text.verdict_word(row), class_=_status_class(row)),
            class_="failed" if v.status == FAILED else None,
            data_metric=row.key,
            data_status=v.status,
        )
        for cell, row, v in verdicts
    ]
    head = el(
        "tr",
        [
            el("th", h)
            for h in (
                "sequence",
                "algorithm",
                "metric",
                "baseline",
                "candidate",
                "difference",
                "threshold",
                "result",
            )
        ],
    )
    return el("table", el("thead", head), el("tbody", rows), id="gate-table")


def _status_class(row: MetricRow) -> str | None:
    if row.verdict is None:
        return None
    return "status-failed" if row.verdict.status == FAILED else "status-ok"


def _maps(comparison: Comparison, out_dir: Path) -> Markup:
    rows = []
    for cell in comparison.cells:
        loaded: dict[str, MapInfo] = {}
        notes: dict[str, object] = {}
        for name, results in zip(SIDES, (comparison.baseline, comparison.candidate)):
            run = agg.representative_run(results, cell.sequence, cell.algorithm)
            if run is None:
                notes[name] = (
                    "no ok run" if results.cell(cell.sequence, cell.algorithm) else "not run"
                )
                continue
            m, why = file_cache.map_file(run.file(layout.FINAL_MAP_YAML))
            if m is None:
                notes[name] = why or "no final map"
                continue
            loaded[name] = MapInfo(crop_known(m.grid))
            page_path = run_page(results.root / layout.REPORT_DIR, run)
            label = f"run-{run.iteration}"
            notes[name] = (
                el("a", label, href=href(out_dir, page_path)) if page_path.is_file() else label
            )
        mpp = row_scale(list(loaded.values()))  # both sides at one scale: sizes compare
        cells = []
        for name in SIDES:
            if name not in loaded:
                cells.append(el("td", notes.get(name, "—"), class_="none"))
                continue
            path = out_dir / "img" / "maps" / cell.sequence / f"{cell.algorithm}-{name}.png"
            w, h = save_png(scaled_image(loaded[name].grid, mpp), path)
            cells.append(
                el(
                    "td",
                    el(
                        "img",
                        src=href(out_dir, path),
                        width=w,
                        height=h,
                        alt=f"{name} final map of {cell.algorithm} on {cell.sequence}",
                        data_side=name,
                    ),
                    el("div", notes[name], " (median ATE run, else first ok run)", class_="note"),
                )
            )
        scale = f"1 px = {mpp * 100:.3g} cm" if loaded else ""
        rows.append(
            el("tr", el("th", cell.label, el("div", scale, class_="note"), scope="row"), cells)
        )
    head = el("tr", el("th", "sequence / algorithm"), [el("th", s) for s in SIDES])
    return el("table", el("thead", head), el("tbody", rows), class_="maps", id="maps-table")


def _cell_metrics(cell: Cell) -> Markup:
    def table(rows: list[MetricRow]) -> Markup:
        body = [
            el(
                "tr",
                el("td", text.metric_name(r)),
                el("td", text.side(r, "baseline"), class_="num"),
                el("td", text.side(r, "candidate"), class_="num"),
                el("td", text.difference(r), class_="num"),
                el("td", r.significance.text()),
                el("td", text.verdict_word(r), class_=_status_class(r)),
                data_metric=r.key,
            )
            for r in rows
        ]
        return el(
            "table",
            el("thead", el("tr", [el("th", h) for h in _HEAD])),
            el("tbody", body),
            class_="compare-metrics",
        )

    both = [r for r in cell.rows if r.on_both_sides or r.verdict is not None]
    main = [r for r in both if r.info.headline or r.verdict is not None]
    other = [r for r in both if r not in main]
    parts: list[object] = [el("h3", cell.label)]
    if not cell.candidate_runs or not cell.baseline_runs:
        parts.append(
            el(
                "p",
                "only in the " + ("baseline" if cell.baseline_runs else "candidate"),
                class_="note",
            )
        )
    if cell.parameter_changes:
        parts.append(
            el(
                "p",
                "metric parameters differ, so those metrics are not comparable: ",
                "; ".join(cell.parameter_changes),
                class_="note failed",
            )
        )
    if main:
        parts.append(table(main))
    if other:
        parts.append(
            el("details", el("summary", f"every other metric ({len(other)})"), table(other))
        )
    only_b, only_c = cell.one_sided()
    for who, keys in (("baseline", only_b), ("candidate", only_c)):
        if keys:
            parts.append(el("p", f"only the {who} has: {', '.join(keys)}", class_="note"))
    return el(
        "div", *parts, class_="cell", data_sequence=cell.sequence, data_algorithm=cell.algorithm
    )
