"""One page per run: its metrics with their parameters, trajectory, final map, the GIF of the
map's evolution and the tail of every process log, so a failure can be diagnosed from here."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from slam_bench.protocol import FINAL_TRAJECTORY_SECTION, OCCUPIED_ALL_CELLS
from slam_bench.report import file_cache, trajectories
from slam_bench.report.html import Markup, el, href, page
from slam_bench.report.loading import Results, RunRecord
from slam_bench.report.map_images import crop_known, grid_image, save_png
from slam_bench.report.paths import run_assets, run_page
from slam_bench.report.tables import fmt
from slam_bench.results import layout
from slam_bench.results.atomic import write_text

LOG_TAIL_LINES = 80
LOG_TAIL_BYTES = 64 * 1024


def tail(path: Path, lines: int = LOG_TAIL_LINES) -> str:
    """Last `lines` lines of a text file, read from its end (logs can be large)."""
    with open(path, "rb") as fh:
        fh.seek(0, 2)
        size = fh.tell()
        fh.seek(max(0, size - LOG_TAIL_BYTES))
        data = fh.read()
    text = data.decode("utf-8", errors="replace").splitlines()
    return "\n".join(text[-lines:])


def write_run_page(results: Results, run: RunRecord, report_dir: Path) -> Path:
    out = run_page(report_dir, run)
    assets = run_assets(report_dir, run)
    assets.mkdir(parents=True, exist_ok=True)
    here = out.parent
    index = report_dir / "index.html"
    body = [
        el("p", el("a", "← back to the report", href=href(here, index))),
        el(
            "dl",
            el("dt", "status"),
            el("dd", run.status, class_=f"status-{run.status}"),
            el("dt", "reason"),
            el("dd", run.reason or "—"),
            el("dt", "wall time"),
            el("dd", f"{fmt(run.wall_time_s, 4)} s"),
            el("dt", "exit codes"),
            el("dd", _exit_codes(run)),
            el("dt", "run config hash"),
            el("dd", el("code", run.raw.get("config_hash") or "—")),
            el("dt", "reused"),
            el("dd", "yes (--resume)" if run.raw.get("reused") else "no"),
            el("dt", "run folder"),
            el("dd", el("code", str(run.dir))),
            class_="kv",
        ),
    ]
    if run.problems:
        body += [
            el("h2", "Missing or unreadable files"),
            el("ul", [el("li", p) for p in run.problems], id="problems"),
        ]
    body += [el("h2", "Metrics"), _metrics(run)]
    body += [el("h2", "Resources"), _resources(run)]
    body += [el("h2", "Trajectory"), _trajectory(results, run, assets, here)]
    body += [el("h2", "Final map and its evolution", id="map"), _maps(run, assets, here)]
    if run.run_json is not None:
        body += [el("h2", "run.json"), el("pre", json.dumps(run.run_json, indent=2, default=str))]
    body += [el("h2", "Logs (tail)"), _logs(run)]
    write_text(
        out,
        page(
            f"{run.sequence} / {run.algorithm} / run-{run.iteration}",
            body,
            subtitle="slam_bench run",
        ),
    )
    return out


def _exit_codes(run: RunRecord) -> str:
    codes = run.raw.get("exit_codes")
    if not isinstance(codes, dict) and run.run_json is not None:
        codes = run.run_json.get("exit_codes")
    if not isinstance(codes, dict) or not codes:
        return "—"
    return ", ".join(f"{k}: {v}" for k, v in codes.items())


def _metrics(run: RunRecord) -> Markup:
    m = run.metrics
    if not m:
        return el("p", "No metrics recorded for this run.", class_="note")
    rows = []
    for key, label in (
        ("ate_rmse", "ATE RMSE [m]"),
        ("occupied_proportion", "occupied proportion"),
        (OCCUPIED_ALL_CELLS, "occupied proportion (all cells)"),
        ("corners", "corners"),
        ("enclosed_areas", "enclosed areas"),
    ):
        v = run.metric(key)
        rows.append(
            el("tr", el("th", label), el("td", "—" if v is None else fmt(v, 6), class_="num"))
        )
    final = m.get(FINAL_TRAJECTORY_SECTION)
    final = final if isinstance(final, dict) else {}
    if isinstance(final.get("ate_rmse"), (int, float)):
        rows.append(
            el(
                "tr",
                el("th", "final trajectory: ATE RMSE [m]"),
                el("td", fmt(final["ate_rmse"], 6), class_="num"),
            )
        )
    for label, section in (("", m), ("final trajectory: ", final)):
        for key in ("ate", "rpe", "relations"):
            if isinstance(section.get(key), dict):
                sub = ", ".join(
                    f"{k}={fmt(v, 4) if isinstance(v, float) else v}"
                    for k, v in section[key].items()
                    if not isinstance(v, dict)
                )
                rows.append(el("tr", el("th", label + key), el("td", sub)))
    parts = [el("table", el("tbody", rows), id="run-metrics")]
    if m.get("notes"):
        parts.append(el("ul", [el("li", n) for n in m["notes"]]))
    parts.append(el("h3", "Parameters"))
    parts.append(el("pre", json.dumps(m.get("parameters", {}), indent=2, default=str)))
    parts.append(
        el(
            "details",
            el("summary", "metrics.json"),
            el("pre", json.dumps(m, indent=2, default=str)),
        )
    )
    return Markup("".join(parts))


def _resources(run: RunRecord) -> Markup:
    r = run.resources
    if not r:
        return el("p", "No resource record for this run.", class_="note")
    latency = r.get("per_scan_latency_ms")
    lat: dict[str, Any] = latency if isinstance(latency, dict) else {}
    rss = r.get("peak_rss_bytes")
    items = [
        ("CPU s", r.get("cpu_seconds")),
        ("harness CPU s", r.get("harness_cpu_seconds")),
        ("peak RSS MiB", rss / 2**20 if isinstance(rss, (int, float)) else None),
        ("per-scan median ms", lat.get("median")),
        ("per-scan p95 ms", lat.get("p95")),
        ("scans processed", r.get("scans_processed")),
        ("sequence duration s", r.get("sequence_duration_s")),
        ("real-time factor", r.get("real_time_factor")),
        ("wall s", r.get("wall_time_s")),
    ]
    rows = [
        el(
            "tr",
            el("th", k),
            el("td", fmt(float(v), 4) if isinstance(v, (int, float)) else "—", class_="num"),
        )
        for k, v in items
    ]
    return el("table", el("tbody", rows), id="run-resources")


def _trajectory(results: Results, run: RunRecord, assets: Path, here: Path) -> Markup:
    img = assets / "trajectory.png"
    drawn, how = trajectories.run_plot(results, run, img)
    if not drawn:
        return el("p", f"No trajectory to draw: {how}.", class_="note")
    return el("figure", el("img", src=href(here, img), alt="trajectory"), el("figcaption", how))


def _maps(run: RunRecord, assets: Path, here: Path) -> Markup:
    parts = []
    m, why = file_cache.map_file(run.file(layout.FINAL_MAP_YAML))
    if m is not None:
        img = assets / "map.png"
        w, h = save_png(grid_image(crop_known(m.grid)), img)
        parts.append(
            el(
                "figure",
                el("a", el("img", src=href(here, img), alt="final map"), href=href(here, img)),
                el(
                    "figcaption",
                    f"final map, full size: {w}×{h} px at "
                    f"{m.grid.resolution:g} m/cell, cropped to the mapped "
                    "area (+1 m); unknown white",
                ),
            )
        )
    else:
        parts.append(el("p", f"Final map: {why}", class_="note"))
    gif = run.file(layout.MAP_GIF)
    if gif is not None:
        target = assets / layout.MAP_GIF
        shutil.copyfile(gif, target)
        parts.append(
            el(
                "figure",
                el("img", src=href(here, target), alt="map evolution"),
                el("figcaption", "map evolution (every /map update)"),
            )
        )
    else:
        parts.append(el("p", "No map evolution GIF.", class_="note"))
    parts.append(el("p", map_storage_note(run), class_="note"))
    return Markup("".join(parts))


def map_storage_note(run: RunRecord) -> str:
    """How many map updates maps/ keeps of how many arrived (run.json's recorder.map_storage),
    and why fewer: the run's byte budget (results/map_budget.py)."""
    recorder = (run.run_json or {}).get("recorder") or {}
    storage = recorder.get("map_storage") if isinstance(recorder, dict) else None
    maps = run.dir / layout.MAPS_DIR
    on_disk = len(list(maps.glob("map_*.yaml"))) if maps.is_dir() else 0
    if not isinstance(storage, dict) or not isinstance(storage.get("received"), int):
        return f"{on_disk} map updates recorded in {layout.MAPS_DIR}/."
    kept, received = storage.get("kept", on_disk), storage["received"]
    text = f"{kept} of {received} map updates kept in {layout.MAPS_DIR}/"
    budget = storage.get("budget_bytes")
    if storage.get("thinned") and isinstance(budget, (int, float)):
        text += (
            f", thinned evenly to one update in {storage.get('stride')} (and the last)"
            f" to stay within the run's map budget of {budget / 1e6:g} MB"
        )
    if storage.get("over_budget"):
        text += "; the first and the last alone exceed the budget"
    return text + "."


def _logs(run: RunRecord) -> Markup:
    logs = sorted((run.dir / layout.LOGS_DIR).glob("*.log")) if run.dir.is_dir() else []
    if not logs:
        return el("p", "No logs recorded.", class_="note")
    parts = []
    for log in logs:
        try:
            text = tail(log)
        except OSError as exc:
            text = f"(unreadable: {exc})"
        parts.append(el("h3", log.name))
        parts.append(el("pre", text or "(empty)"))
    return Markup("".join(parts))
