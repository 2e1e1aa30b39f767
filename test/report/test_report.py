"""The HTML report on a realistic results folder (test/support/report_fixture.py): the tables hold
the means, stds and intervals of results.json, failed runs are listed and counted, missing or
corrupt files are shown (or are one-line InputErrors), and the report is self-contained."""

from __future__ import annotations

import json
import math
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import report_fixture as fx

from slam_bench.cli.main import main as cli_main
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.errors import InputError
from slam_bench.metrics.maps.io import load_map
from slam_bench.report import aggregate as agg
from slam_bench.report.build import build_report
from slam_bench.report.loading import load_results
from slam_bench.report.map_images import crop_known, grid_image
from slam_bench.report.stats import summarize
from slam_bench.results import layout


class _Tables(HTMLParser):
    """Cells of every <table id=...>: {id: [[(text, attrs), ...] per row]}; plus every
    src/href in the page."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[list[tuple[str, dict]]]] = {}
        self.links: list[str] = []
        self._table: str | None = None
        self._cell: list[str] | None = None
        self._attrs: dict = {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            if a.get(key):
                self.links.append(a[key])
        if tag == "table" and a.get("id"):
            self._table = a["id"]
            self.tables[self._table] = []
        elif tag == "tr" and self._table:
            self.tables[self._table].append([])
        elif tag in ("td", "th") and self._table:
            self._cell, self._attrs = [], a

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._table and self._cell is not None:
            self.tables[self._table][-1].append(("".join(self._cell).strip(), self._attrs))
            self._cell = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def parse(path: Path) -> _Tables:
    p = _Tables()
    p.feed(path.read_text(encoding="utf-8"))
    return p


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, Path]:
    root = fx.write_results(tmp_path_factory.mktemp("results"))
    return root, build_report(root)


def _values(root: Path, seq: str, alg: str, key: str) -> tuple[list[float], int]:
    doc = json.loads((root / layout.RESULTS_JSON).read_text())
    runs = [r for r in doc["runs"] if r["sequence"] == seq and r["algorithm"] == alg]
    return [r["metrics"][key] for r in runs if r["status"] == "ok"], len(runs)


def test_summary_is_mean_sample_std_and_student_t_interval():
    s = summarize([1.0, 2.0, 3.0, None], n_total=4)
    assert (s.n, s.n_total, s.mean, s.std) == (3, 4, 2.0, 1.0)
    # t(0.975, df=2) = 4.3027 (printed tables): half width 4.3027 / sqrt(3)
    assert s.ci_low == pytest.approx(2.0 - 4.3027 / math.sqrt(3), abs=1e-3)
    assert s.ci_high == pytest.approx(2.0 + 4.3027 / math.sqrt(3), abs=1e-3)
    one = summarize([5.0], n_total=3)
    assert (one.n, one.mean, one.std, one.ci_low) == (1, 5.0, None, None)
    assert summarize([], n_total=2).mean is None


def test_map_crop_keeps_world_coordinates_and_unknown_is_white():
    data = np.full((100, 80), -1, dtype=np.int8)
    data[40:50, 30:35] = 0
    data[45, 32] = 100
    grid = OccupancyGrid(data, resolution=0.1, origin_x=-2.0, origin_y=3.0)
    crop = crop_known(grid, margin_m=0.5)
    assert crop.data.shape == (20, 15)
    r, c = np.argwhere(crop.data == 100)[0]
    assert crop.origin_x + c * 0.1 == pytest.approx(-2.0 + 32 * 0.1)
    assert crop.origin_y + r * 0.1 == pytest.approx(3.0 + 45 * 0.1)
    img = grid_image(crop)
    assert img[0, 0] == 255 and img.min() == 0  # unknown white, occupied black
    assert img[crop.height - 1 - r, c] == 0  # image rows run from the highest y down


def test_rmse_table_holds_mean_std_n_of_results_json(built):
    root, index = built
    rows = parse(index).tables["rmse-table"]
    header = [t for t, _ in rows[0]]
    assert header == ["sequence", *fx.ALGORITHMS]
    body = rows[1:]
    assert [r[0][0] for r in body] == [fx.SEQ_REF]  # the sequence without reference is absent
    means = {}
    for alg, (text, attrs) in zip(fx.ALGORITHMS, body[0][1:]):
        vals, total = _values(root, fx.SEQ_REF, alg, "ate_rmse")
        m = re.fullmatch(r"([\d.]+) ± ([\d.]+) \(n (\d+)/(\d+)\)", text.replace(" ★", ""))
        assert m, text
        decimals = len(m.group(1).split(".")[1])
        assert float(m.group(1)) == pytest.approx(np.mean(vals), abs=0.51 * 10**-decimals)
        assert float(m.group(2)) == pytest.approx(np.std(vals, ddof=1), abs=0.51 * 10**-decimals)
        assert (int(m.group(3)), int(m.group(4))) == (len(vals), total)
        assert float(attrs["data-mean"]) == pytest.approx(np.mean(vals), rel=1e-12)
        means[alg] = (np.mean(vals), "best" in attrs.get("class", ""))
    best = min(means, key=lambda a: means[a][0])
    assert [a for a, (_, is_best) in means.items() if is_best] == [best]


def test_relation_tables_and_degrees(built):
    root, index = built
    tables = parse(index).tables
    doc = json.loads((root / layout.RESULTS_JSON).read_text())
    rot = [
        math.degrees(r["metrics"]["relations"]["rotation_mean"])
        for r in doc["runs"]
        if r["sequence"] == fx.SEQ_REF and r["algorithm"] == "tiny_slam"
    ]
    cell = tables["relations-rotation-table"][1][1 + fx.ALGORITHMS.index("tiny_slam")]
    assert float(cell[1]["data-mean"]) == pytest.approx(np.mean(rot))
    assert "relations-translation-table" in tables
    rpe = [
        r["metrics"]["rpe"]["translation"]["rmse"]
        for r in doc["runs"]
        if r["sequence"] == fx.SEQ_REF and r["algorithm"] == "odom_slam"
    ]
    cell = tables["rpe-translation-table"][1][1 + fx.ALGORITHMS.index("odom_slam")]
    assert float(cell[1]["data-mean"]) == pytest.approx(np.mean(rpe))
    assert [row[0][0] for row in tables["rpe-translation-table"][1:]] == [fx.SEQ_REF]


def test_final_trajectory_tables_beside_the_per_scan_ones(built):
    """Only the SLAMs with a final trajectory get a column; the values are its metrics'."""
    root, index = built
    tables = parse(index).tables
    doc = json.loads((root / layout.RESULTS_JSON).read_text())
    final = [
        r["metrics"]["final_trajectory"]
        for r in doc["runs"]
        if r["sequence"] == fx.SEQ_REF and r["algorithm"] == fx.FINAL_ALGORITHM
    ]
    for table, get in (
        ("final-rmse-table", lambda f: f["ate_rmse"]),
        ("final-relations-translation-table", lambda f: f["relations"]["translation_mean"]),
        ("final-relations-rotation-table", lambda f: math.degrees(f["relations"]["rotation_mean"])),
        ("final-rpe-translation-table", lambda f: f["rpe"]["translation"]["rmse"]),
    ):
        rows = tables[table]
        assert [t for t, _ in rows[0]] == ["sequence", fx.FINAL_ALGORITHM], table
        assert float(rows[1][1][1]["data-mean"]) == pytest.approx(
            np.mean([get(f) for f in final])
        ), table
    per_scan = tables["rmse-table"][1][1 + fx.ALGORITHMS.index(fx.FINAL_ALGORITHM)]
    assert float(per_scan[1]["data-mean"]) == pytest.approx(
        2 * float(tables["final-rmse-table"][1][1][1]["data-mean"])
    )
    page = root / layout.REPORT_DIR / "runs" / fx.SEQ_REF / fx.FINAL_ALGORITHM / "run-1.html"
    run_rows = {t[0][0]: t[1][0] for t in parse(page).tables["run-metrics"] if len(t) == 2}
    assert float(run_rows["final trajectory: ATE RMSE [m]"]) == pytest.approx(
        final[0]["ate_rmse"], rel=1e-5
    )
    other = root / layout.REPORT_DIR / "runs" / fx.SEQ_REF / "tiny_slam" / "run-1.html"
    assert not any(t[0][0].startswith("final") for t in parse(other).tables["run-metrics"])


def test_trajectory_figures_draw_the_final_trajectory_where_a_run_wrote_one(tmp_path, monkeypatch):
    """A run's trajectory_final.tum is drawn dash-dotted beside its per-scan track (run page
    and sequence figure); runs without one get no extra line."""
    from slam_bench.report import trajectories

    root = fx.write_results(tmp_path / "results")
    results = load_results(root)
    drawn: dict[str, list] = {}
    monkeypatch.setattr(
        trajectories,
        "trajectory_plot",
        lambda lines, _bg, _title, path, note=None: drawn.update({path.name: lines}),
    )
    reference, _ = trajectories.read_reference(results.sequences[fx.SEQ_REF])
    assert reference is not None
    run = next(
        r
        for r in results.runs
        if r.sequence == fx.SEQ_REF and r.algorithm == fx.FINAL_ALGORITHM and r.ok
    )
    written, how = trajectories.run_plot(results, run, tmp_path / "final_run.png")
    assert written and "final trajectory" in how
    per_scan, final = drawn["final_run.png"][1:]
    assert final.style == trajectories.FINAL_STYLE and final.colour == per_scan.colour

    def err(xy):
        return float(np.mean(np.linalg.norm(xy - reference.xy, axis=1)))

    assert err(final.xy) < err(per_scan.xy)  # the fixture's final track is half as far off
    other = next(
        r for r in results.runs if r.sequence == fx.SEQ_REF and r.algorithm == "tiny_slam" and r.ok
    )
    trajectories.run_plot(results, other, tmp_path / "other_run.png")
    assert len(drawn["other_run.png"]) == 2  # reference and the per-scan track
    trajectories.sequence_plot(results, fx.SEQ_REF, tmp_path / "sequence.png")
    labels = [ln.label for ln in drawn["sequence.png"]]
    assert f"{fx.FINAL_ALGORITHM} final" in labels
    assert sum(ln.style == trajectories.FINAL_STYLE for ln in drawn["sequence.png"]) == 1
    (run.dir / layout.FINAL_TRAJECTORY).write_text("1.0 oops\n")
    _, how = trajectories.run_plot(results, run, tmp_path / "garbled.png")
    assert len(drawn["garbled.png"]) == 2 and "final trajectory:" in how


def test_no_final_trajectory_no_final_tables(tmp_path):
    root = fx.write_results(tmp_path / "results")
    doc = json.loads((root / layout.RESULTS_JSON).read_text())
    for r in doc["runs"]:
        r["metrics"].pop("final_trajectory", None)
    (root / layout.RESULTS_JSON).write_text(json.dumps(doc))
    tables = parse(build_report(root)).tables
    assert "rmse-table" in tables
    assert not [t for t in tables if t.startswith("final-")]


def test_failed_run_is_listed_and_counted_not_averaged(built):
    root, index = built
    failures = parse(index).tables["failures-table"]
    seq, alg, it = fx.FAILED
    assert len(failures) == 2
    texts = [t for t, _ in failures[1]]
    assert texts[:4] == [seq, alg, f"run-{it}", "failed"]
    assert "SIGSEGV" in texts[4]
    results = load_results(root)
    s = agg.cell_summary(results, seq, alg, agg.metric("corners"))
    vals, total = _values(root, seq, alg, "corners")
    assert (s.n, s.n_total, s.mean) == (2, 3, pytest.approx(np.mean(vals)))
    res_rows = parse(index).tables["resources-table"]
    hector_noref = [
        r for r in res_rows if any(t == seq for t, _ in r) and any(t == "2/3" for t, _ in r)
    ]
    assert hector_noref, "the resource table must say 2/3 runs ok for the failed cell"
    page = root / "report" / "runs" / seq / alg / f"run-{it}.html"
    text = page.read_text()
    assert "Segmentation fault (core dumped)" in text and "SIGSEGV" in text


def test_maps_share_one_scale_per_row(built):
    root, index = built
    rows = parse(index).tables["maps-table"]
    html = index.read_text()
    results = load_results(root)
    for seq in (fx.SEQ_REF, fx.SEQ_NOREF):
        scales = []
        for alg in fx.ALGORITHMS:
            run = agg.representative_run(results, seq, alg)
            img = f"img/maps/{seq}/{alg}.png"
            m = re.search(re.escape(img) + r'" width="(\d+)"', html)
            assert m, img
            assert run is not None
            grid = crop_known(load_map(run.dir / layout.FINAL_MAP_YAML))
            scales.append(grid.width * grid.resolution / int(m.group(1)))
        assert max(scales) / min(scales) < 1.01, scales
    assert len(rows) == 3


def test_report_is_self_contained_and_every_link_resolves(built):
    root, index = built
    report = index.parent
    pages = [index, *sorted((report / "runs").rglob("*.html"))]
    assert len(pages) == 1 + len(fx.ALGORITHMS) * 2 * fx.ITERATIONS
    for page in pages:
        for link in parse(page).links:
            assert not re.match(r"^[a-z]+://", link), f"{page}: absolute link {link}"
            if link.startswith("#"):
                continue
            target = (page.parent / link.split("#")[0]).resolve()
            assert target.is_file(), f"{page}: {link} does not resolve"
            assert report.resolve() in target.parents, f"{page}: {link} leaves report/"
    run_page = report / "runs" / fx.SEQ_REF / "odom_slam" / "run-1.html"
    text = run_page.read_text()
    assert "map_evolution.gif" in text and "trajectory.png" in text
    assert "log_sigma" in text and "harris_k" in text  # metric parameters are shown


def test_metric_plots_exist_for_the_four_metrics(built):
    """The occupied proportion twice: over the known cells and over all cells."""
    _, index = built
    for key in (
        "ate_rmse",
        "occupied_proportion",
        "occupied_proportion_all_cells",
        "corners",
        "enclosed_areas",
    ):
        png = index.parent / "img" / f"metric_{key}.png"
        assert png.stat().st_size > 5000
    assert (index.parent / "img" / "trajectories" / f"{fx.SEQ_REF}.png").is_file()


def test_missing_and_corrupt_run_files_are_shown_not_fatal(tmp_path):
    root = fx.write_results(tmp_path / "r")
    broken = layout.run_dir(root, fx.SEQ_REF, "tiny_slam", 1)
    (broken / layout.FINAL_MAP_YAML).unlink()
    (broken / layout.METRICS_JSON).write_text("{ not json")
    garbled = layout.run_dir(root, fx.SEQ_REF, "odom_slam", 2)
    (garbled / layout.TRAJECTORY).write_text("1.0 2.0 oops\n")
    (garbled / layout.FINAL_MAP_PGM).write_bytes(b"P5\n10 10\n255\n\x00")  # truncated
    (garbled / layout.RESOURCES_JSON).write_text("[1, 2")
    gone = layout.run_dir(root, fx.SEQ_NOREF, "odom_slam", 3)
    shutil.rmtree(gone)
    doc = json.loads((root / layout.RESULTS_JSON).read_text())
    doc["runs"][0]["reason"] = "<script>alert(1)</script>"
    doc["runs"][0]["status"] = "timeout"
    doc["sequences"][fx.SEQ_NOREF]["error"] = "intel.clf:12: FLASER line has 3 fields"
    (root / layout.RESULTS_JSON).write_text(json.dumps(doc))
    index = build_report(root)
    html = index.read_text()
    assert "<script>alert(1)" not in html and "&lt;script&gt;alert(1)" in html
    assert "intel.clf:12: FLASER line has 3 fields" in html  # a sequence that failed to prepare
    incomplete = parse(index).tables["incomplete-table"]
    problems = {row[0][0]: row[1][0] for row in incomplete[1:]}
    assert "map.yaml is missing" in problems[f"{fx.SEQ_REF} / tiny_slam / run-1"]
    assert "metrics.json is unreadable" in problems[f"{fx.SEQ_REF} / tiny_slam / run-1"]
    assert "is missing" in problems[f"{fx.SEQ_NOREF} / odom_slam / run-3"]
    assert "resources.json is unreadable" in problems[f"{fx.SEQ_REF} / odom_slam / run-2"]
    garbled_page = (index.parent / "runs" / fx.SEQ_REF / "odom_slam" / "run-2.html").read_text()
    assert "No trajectory to draw" in garbled_page and "trajectory.tum:1:" in garbled_page
    assert "Final map:" in garbled_page
    page = index.parent / "runs" / fx.SEQ_NOREF / "odom_slam" / "run-3.html"
    assert "run folder" in page.read_text()
    rmse = parse(index).tables["rmse-table"][1]
    first = rmse[1 + fx.ALGORITHMS.index(doc["runs"][0]["algorithm"])][0]
    assert "(n 2/3)" in first  # the timed-out run is counted in n total


def test_results_json_missing_or_corrupt_is_one_line_input_error(tmp_path, capsys):
    with pytest.raises(InputError, match="results.json: results file not found"):
        build_report(tmp_path)
    (tmp_path / layout.RESULTS_JSON).write_text('{"runs": [}')
    with pytest.raises(InputError, match="not valid JSON"):
        build_report(tmp_path)
    (tmp_path / layout.RESULTS_JSON).write_text('{"sequences": {}}')
    assert cli_main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "missing key 'runs'" in err


def test_cli_rebuilds_and_drops_stale_pages(tmp_path, capsys):
    root = fx.write_results(tmp_path / "r")
    doc = json.loads((root / layout.RESULTS_JSON).read_text())
    stale = root / "report" / "runs" / "old-seq"
    stale.mkdir(parents=True)
    doc["runs"] = [r for r in doc["runs"] if r["algorithm"] != "hector_slam"]
    (root / layout.RESULTS_JSON).write_text(json.dumps(doc))
    assert cli_main(["report", str(root)]) == 0
    out = capsys.readouterr().out.strip()
    assert out == str(root / "report" / "index.html")
    assert not stale.exists()
    assert not (root / "report" / "runs" / fx.SEQ_REF / "hector_slam").exists()
    assert not list(root.glob(".report-*"))


def test_map_storage_note_says_how_maps_were_kept(tmp_path):
    """The run page's map storage note (run.json recorder.map_storage): all kept, thinned to the
    budget, the first and last alone over it, and a run.json from before the budget."""
    from slam_bench.report.loading import RunRecord
    from slam_bench.report.run_page import map_storage_note

    maps = tmp_path / layout.MAPS_DIR
    maps.mkdir()
    for i in (0, 4, 9):
        (maps / f"map_{i:04d}.yaml").write_text("image: x.png\n")

    def note(storage):
        run_json = None if storage is None else {"recorder": {"map_storage": storage}}
        return map_storage_note(
            RunRecord("s", "a", 1, layout.STATUS_OK, None, tmp_path, {}, {}, 1.0, run_json=run_json)
        )

    full = {
        "budget_bytes": 200_000_000,
        "received": 3,
        "kept": 3,
        "stride": 1,
        "bytes": 10,
        "thinned": False,
        "over_budget": False,
    }
    assert note(full) == "3 of 3 map updates kept in maps/."
    thinned = {**full, "received": 10, "stride": 4, "thinned": True, "budget_bytes": 1_500_000}
    assert note(thinned) == (
        "3 of 10 map updates kept in maps/, thinned evenly to one update "
        "in 4 (and the last) to stay within the run's map budget of 1.5 MB."
    )
    over = {**thinned, "kept": 2, "stride": 8, "over_budget": True}
    assert note(over).endswith("MB; the first and the last alone exceed the budget.")
    assert note(None) == "3 map updates recorded in maps/."  # no map_storage: count the files
