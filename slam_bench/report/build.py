"""build_report: the whole HTML report from a results folder alone.

The report is built in a fresh sibling folder and swapped in at the end, so a crash mid-build
leaves the previous report intact and a rebuild never keeps stale pages of removed runs.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from slam_bench.report import aggregate as agg
from slam_bench.report import sweeps, tables, trajectories
from slam_bench.report.html import Markup, el, href, page
from slam_bench.report.loading import Results, load_results
from slam_bench.report.maps_table import maps_table
from slam_bench.report.paths import images_dir
from slam_bench.report.plots import METRIC_PLOTS, metric_plot
from slam_bench.report.run_page import write_run_page
from slam_bench.results import layout
from slam_bench.results.atomic import write_text

SECTIONS = (
    ("accuracy", "Accuracy"),
    ("maps", "Maps"),
    ("metrics", "Map metrics"),
    ("sweeps", "Parameter sweeps"),  # only where the config swept a parameter
    ("trajectories", "Trajectories"),
    ("resources", "Resources"),
    ("failures", "Failed runs"),
    ("runs", "All runs"),
    ("provenance", "Provenance"),
)


def build_report(results_dir: Path) -> Path:
    """Regenerate RESULTS_DIR/report/ and return the path of its index.html."""
    root = Path(results_dir)
    results = load_results(root)
    final = root / layout.REPORT_DIR
    work = Path(tempfile.mkdtemp(prefix=".report-build-", dir=root))
    work.chmod(0o755)  # mkdtemp makes it private; the report is meant to be shared
    try:
        _write(results, work)
        old = root / ".report-old"
        if old.exists():
            shutil.rmtree(old)
        if final.exists():
            final.rename(old)
        work.rename(final)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return final / "index.html"


def _write(results: Results, report_dir: Path) -> None:
    index = report_dir / "index.html"
    here = index.parent
    for run in results.runs:
        write_run_page(results, run, report_dir)
    n_ok = sum(r.ok for r in results.runs)
    swept = _sweep_figures(results, report_dir)
    shown = [(a, t) for a, t in SECTIONS if a != "sweeps" or swept is not None]
    body = [
        el("nav", [el("a", title, href=f"#{anchor}") for anchor, title in shown], class_="toc"),
        _section(
            "accuracy",
            "Accuracy",
            el("h3", "Trajectory RMSE (ATE)"),
            tables.rmse_section(results),
            el("h3", "Relative pose error (RPE)"),
            tables.rpe_section(results),
            el("h3", "Kümmerle relation error"),
            tables.relations_section(results),
        ),
        _section("maps", "Final maps", maps_table(results, here, report_dir)),
        _section(
            "metrics", "Map metrics and RMSE over the runs", _metric_figures(results, report_dir)
        ),
        swept and _section("sweeps", "Parameter sweeps", swept),
        _section("trajectories", "Trajectories", _trajectory_figures(results, report_dir)),
        _section("resources", "Resources", tables.resources_table(results)),
        _section(
            "failures",
            "Failed and timed-out runs",
            tables.failures_section(results, here, report_dir),
        ),
        _section("runs", "All runs", tables.run_index(results, here, report_dir)),
        _section("provenance", "Provenance", tables.provenance_section(results)),
    ]
    subtitle = (
        f"{_count(len(results.sequence_names), 'sequence')} × "
        f"{_count(len(results.algorithms), 'algorithm')} · "
        f"{_count(len(results.runs), 'run')}, {n_ok} ok · created {results.created or '?'}"
    )
    write_text(index, page("slam_bench report", body, subtitle=subtitle))


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _section(anchor: str, title: str, *content: object) -> Markup:
    return el("section", el("h2", title), *content, id=anchor)


def _metric_figures(results: Results, report_dir: Path) -> Markup:
    here = report_dir
    figs = []
    for spec in METRIC_PLOTS:
        path = images_dir(report_dir) / f"metric_{spec.key}.png"
        if metric_plot(results, spec, path):
            figs.append(
                el(
                    "figure",
                    el("img", src=href(here, path), alt=spec.title),
                    el(
                        "figcaption",
                        f"{spec.title}: each point is the mean over the ok "
                        "runs with its 95 % Student-t confidence interval; "
                        "small dots are single runs.",
                    ),
                )
            )
        else:
            figs.append(el("p", f"{spec.title}: no sequence to plot.", class_="note"))
    legend = [
        el("span", el("span", class_="swatch", style=f"background:{c}"), alg, " ")
        for alg, c in agg.colours(results.algorithms).items()
    ]
    return Markup(el("p", "Colours: ", legend, class_="note") + "".join(figs))


def _sweep_figures(results: Results, report_dir: Path) -> Markup | None:
    """Per swept algorithm: the metrics against each parameter, and for two parameters a heat
    map per sequence (report/sweeps.py). None without a sweep."""
    found = sweeps.families(results)
    if not found:
        return None
    out = []
    for fam in found:
        folder = images_dir(report_dir) / "sweeps" / fam.name
        folder.mkdir(parents=True, exist_ok=True)
        figs = []
        for param in fam.params:
            path = folder / f"{param}.png"
            if sweeps.parameter_plot(results, fam, param, path):
                figs.append(
                    _figure(
                        report_dir,
                        path,
                        f"{fam.name}: each headline metric against {param}; a point is the mean"
                        " over the ok runs with its 95 % Student-t interval (hollow: one run)",
                    )
                )
        for seq in results.sequence_names:
            path = folder / f"heat-{seq}.png"
            if sweeps.heat_map(results, fam, seq, path):
                figs.append(
                    _figure(
                        report_dir,
                        path,
                        f"{fam.name} on {seq}: the mean of each metric per pair of"
                        f" {' and '.join(fam.params)}",
                    )
                )
        if not figs:
            figs.append(el("p", f"{fam.name}: no ok run has a headline metric.", class_="note"))
        out.append(
            el(
                "h3",
                f"{fam.name}: {len(fam.variants)} variants of {', '.join(fam.params)}",
                class_="sweep",
            )
        )
        out += figs
    return Markup("".join(out))


def _figure(report_dir: Path, path: Path, caption: str) -> Markup:
    return el(
        "figure", el("img", src=href(report_dir, path), alt=caption), el("figcaption", caption)
    )


def _trajectory_figures(results: Results, report_dir: Path) -> Markup:
    figs = []
    for seq in results.sequence_names:
        path = images_dir(report_dir) / "trajectories" / f"{seq}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        trajectories.sequence_plot(results, seq, path)
        if results.sequences[seq].has_reference:
            caption = f"{seq}: the reference (dashed) and each algorithm's median run by ATE"
        else:
            caption = f"{seq}: no reference; each algorithm's first ok run, in its own map frame"
        figs.append(
            el(
                "figure",
                el("img", src=href(report_dir, path), alt=f"trajectories {seq}"),
                el("figcaption", caption),
            )
        )
    return Markup("".join(figs))
