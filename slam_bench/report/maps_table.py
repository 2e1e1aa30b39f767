"""The table of final maps: one row per sequence, one column per algorithm, every map of a row
at the same metres per pixel; a click opens the run page with the full-size map and its GIF."""

from __future__ import annotations

from pathlib import Path

from slam_bench.report import aggregate as agg
from slam_bench.report import file_cache
from slam_bench.report.html import Markup, el, href
from slam_bench.report.loading import Results
from slam_bench.report.map_images import (
    MapInfo,
    crop_known,
    row_scale,
    save_png,
    scaled_image,
)
from slam_bench.report.paths import images_dir, run_page
from slam_bench.results import layout


def maps_table(results: Results, index_dir: Path, report_dir: Path) -> Markup:
    algs = results.algorithms
    rows = []
    for seq in results.sequence_names:
        picks = {a: agg.representative_run(results, seq, a) for a in algs}
        loaded = {}
        problems = {}
        for alg, run in picks.items():
            if run is None:
                continue
            m, why = file_cache.map_file(run.file(layout.FINAL_MAP_YAML))
            if m is None:
                problems[alg] = why or "no final map"
            else:
                loaded[alg] = MapInfo(crop_known(m.grid))
        mpp = row_scale(list(loaded.values()))
        cells = []
        for alg in algs:
            run = picks[alg]
            cell_runs = results.cell(seq, alg)
            if not cell_runs:
                cells.append(el("td", "not run", class_="none"))
                continue
            if run is None:
                reasons = "; ".join(sorted({r.reason or r.status for r in cell_runs}))
                cells.append(
                    el("td", f"no ok run ({len(cell_runs)} failed): {reasons}", class_="failed")
                )
                continue
            page = href(index_dir, run_page(report_dir, run))
            if alg not in loaded:
                cells.append(
                    el(
                        "td",
                        el("a", f"run-{run.iteration}", href=page),
                        ": ",
                        problems.get(alg, "no map"),
                        class_="failed",
                    )
                )
                continue
            img_path = images_dir(report_dir) / "maps" / seq / f"{alg}.png"
            w, h = save_png(scaled_image(loaded[alg].grid, mpp), img_path)
            pick = "median ATE" if run.metric("ate_rmse") is not None else "first ok run"
            others = [
                el(
                    "a",
                    str(r.iteration),
                    href=href(index_dir, run_page(report_dir, r)),
                    class_=f"status-{r.status}",
                )
                for r in cell_runs
            ]
            cells.append(
                el(
                    "td",
                    el(
                        "a",
                        el(
                            "img",
                            src=href(index_dir, img_path),
                            width=w,
                            height=h,
                            alt=f"final map of {alg} on {seq}",
                        ),
                        href=page + "#map",
                        title="open the full-size map and its evolution",
                    ),
                    el(
                        "div",
                        f"run-{run.iteration} ({pick}), {loaded[alg].grid.resolution:g} m/cell",
                        class_="note",
                    ),
                    el("div", "runs: ", Markup(" · ".join(others)), class_="note"),
                )
            )
        scale = f"1 px = {mpp * 100:.3g} cm" if loaded else ""
        rows.append(el("tr", el("th", seq, el("div", scale, class_="note"), scope="row"), cells))
    return Markup(
        el(
            "table",
            el("thead", el("tr", el("th", "sequence"), [el("th", a) for a in algs])),
            el("tbody", rows),
            class_="maps",
            id="maps-table",
        )
        + el(
            "p",
            "Final map of each algorithm's median run (by ATE; without a reference, its "
            "first ok run). Every map of a row is drawn at the same metres per pixel; free "
            "and unknown cells are white, the darker the more likely occupied (as the "
            "paper). Maps are cropped to their mapped area (+1 m). Click a map for its full "
            "size and the GIF of its evolution.",
            class_="note",
        )
    )
