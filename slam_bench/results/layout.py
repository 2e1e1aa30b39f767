"""Where every result file lives. The report reads only what this module names.

DIR/
  results.json                      aggregate of every run (schema below)
  runs.sqlite                       run index (status, config hash, input sha256s, metrics)
  report/index.html                 the HTML report (+ report/runs/<seq>/<alg>/run-<k>.html)
  compare/                          `slam-bench compare`'s outputs (index.html, junit.xml,
                                    compare.md) when this folder was the candidate
  sequences/<sequence>/             prepared inputs (e.g. the synthetic bag, floorplan.yaml/pgm,
                                    reference.tum)
  .orchestrate.lock                 flock'd by the orchestrator writing the folder (its PID)
  <sequence>/<algorithm>/run-<k>/   one run (k starts at 1):
    run.json                        status, reason, exit codes, timings, command lines
    trajectory.tum                  estimated pose per scan (TUM: t x y z qx qy qz qw)
    trajectory_final.tum            only if the SLAM published one: its final trajectory (the
                                    whole sequence as it sees it at the end, e.g. after a
                                    graph SLAM's final optimisation), same format
    maps/map_<NNNN>.png + .yaml     the /map updates (map_server conventions, stamp in YAML;
                                    lossless PNG), thinned evenly to the run's byte budget
                                    (map_budget.py; run.json recorder.map_storage says how)
    map.pgm + map.yaml              the final map
    map_evolution.gif
    rmse.txt                        only where a reference exists (ATE RMSE, metres)
    occupied_proportion.txt, corners.txt, enclosed_areas.txt   (each just the number)
    occupied_proportion_all_cells.txt   the occupied proportion over every cell, unknown as free
                                    (the paper's reading; docs/metrics.md §2.1)
    metrics.json                    every metric with its parameters (keys below)
    resources.json                  CPU s, peak RSS, cpu % series, per-scan latency, RTF
    logs/<process>.stdout.log, logs/<process>.stderr.log, logs/fastdds-loopback.xml (the
                                    Fast DDS profile of the run's processes, child_env.py)

metrics.json keys: ate_rmse (float|null), ate {rmse, mean, median, std, max, n_matched,
alignment}, rpe {...}|null, relations {translation_mean, translation_std, rotation_mean,
rotation_std, n_used, n_outside}|null, occupied_proportion (over the known cells),
occupied_proportion_all_cells (over every cell, unknown as free), corners, enclosed_areas,
final_trajectory {ate_rmse, ate, rpe, relations}|null (the same trajectory metrics of
trajectory_final.tum; null when the SLAM published none), parameters {<metric>: {...}},
notes [str].

resources.json keys: wall_time_s, cpu_seconds, peak_rss_bytes, cpu_percent [[t, pct]...],
per_scan_latency_ms {median, p95, n}, scans_processed, sequence_duration_s, real_time_factor,
harness_cpu_seconds.

results.json: {schema: 1, created, config, config_hash, machine, software,
  sequences: {name: {sources: [{path, sha256}], has_reference, has_relations, floorplan,
                     reference}},
  runs: [{sequence, algorithm, iteration, status: "ok"|"failed"|"timeout", reason, dir,
          metrics, resources, wall_time_s}]}
"""

from __future__ import annotations

from pathlib import Path

RESULTS_JSON = "results.json"
RUN_INDEX_DB = "runs.sqlite"
REPORT_DIR = "report"
SEQUENCES_DIR = "sequences"
COMPARE_DIR = "compare"  # `slam-bench compare`'s outputs, when the candidate is this folder
OUTPUT_LOCK = ".orchestrate.lock"  # held (flock) by the one orchestrator writing this folder
# Sequence folders sit beside these at the top of the results folder, so no sequence may be
# named like one of them (compared ignoring case: a case-insensitive file system would mix
# them too). SQLite's companion files of runs.sqlite are included; every other top-level name
# the harness writes starts with a dot, which a sequence name cannot.
RESERVED_TOP_LEVEL = frozenset(
    n.lower()
    for n in (
        RESULTS_JSON,
        RUN_INDEX_DB,
        f"{RUN_INDEX_DB}-wal",
        f"{RUN_INDEX_DB}-shm",
        f"{RUN_INDEX_DB}-journal",
        REPORT_DIR,
        SEQUENCES_DIR,
        COMPARE_DIR,
    )
)

RUN_JSON = "run.json"
TRAJECTORY = "trajectory.tum"
FINAL_TRAJECTORY = "trajectory_final.tum"
MAPS_DIR = "maps"
MAP_UPDATE_FORMAT = "png"  # image format of maps/ (the final map stays PGM, the paper's format)
# in LOGS_DIR: one line per /map update received, kept or thinned (index, stamp, width, height,
# bytes written), so a thinned run still tells what every update was
MAP_UPDATES_LOG = "recorder.maps.tsv"
FINAL_MAP_PGM = "map.pgm"
FINAL_MAP_YAML = "map.yaml"
MAP_GIF = "map_evolution.gif"
RMSE_TXT = "rmse.txt"
OCCUPIED_TXT = "occupied_proportion.txt"
OCCUPIED_ALL_CELLS_TXT = "occupied_proportion_all_cells.txt"
CORNERS_TXT = "corners.txt"
ENCLOSED_TXT = "enclosed_areas.txt"
METRICS_JSON = "metrics.json"
RESOURCES_JSON = "resources.json"
LOGS_DIR = "logs"
# The files the harness processes hand each other inside LOGS_DIR are named in protocol.py.

STATUS_OK = "ok"
STATUS_FAILED = "failed"
STATUS_TIMEOUT = "timeout"


def is_reserved_top_level(name: str) -> bool:
    """True for a name the results folder already uses at its top (see RESERVED_TOP_LEVEL)."""
    return name.lower() in RESERVED_TOP_LEVEL or name.startswith(".")


def run_dir(root: Path, sequence: str, algorithm: str, iteration: int) -> Path:
    return Path(root) / sequence / algorithm / f"run-{iteration}"


def map_update_name(index: int) -> str:
    return f"map_{index:04d}"
