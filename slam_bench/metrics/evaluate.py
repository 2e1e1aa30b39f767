"""Evaluate one run's files: the final map and/or the trajectory against a reference and/or
Kümmerle relations (either may be absent, not both), or several trajectories against one
reference (evaluate_trajectories). Shared by `slam-bench evaluate` and the ROS evaluator node,
so a run's metrics are the same whichever way they were computed.

Every input is read before anything is written: a missing or malformed file raises InputError
(naming the file) and leaves DIR as it was. A metric that cannot be computed on valid input
(too few poses in common with the reference, an all-unknown map) is reported as null with a
note, and the other metrics are still written.

A SLAM's final trajectory (`final_trajectory`: the whole sequence as it sees it at the end,
docs/slam-contract.md §4.3) gets the same trajectory metrics with the same parameters, as the
separate section "final_trajectory" of metrics.json (null without one); the per-scan
trajectory's metrics stay where they were, the headline.

Parameters (`params`, every group and key optional; defaults in DEFAULT_PARAMS) have the
shape of metrics.json "parameters", so a run's recorded parameters can be fed back in:
  ate:       alignment "se2"|"none", max_gap_s (s: longest estimate gap to interpolate over)
  rpe:       delta, delta_unit "m"|"frames", all_pairs, max_gap_s
  relations: max_gap_s
  occupied_proportion, corners, enclosed_areas: passed to
             slam_bench.metrics.maps.compute_map_metrics (which validates them)
"""

from __future__ import annotations

import copy
import math
import numbers
from pathlib import Path
from typing import Any

from slam_bench.core.types import Relation, Trajectory
from slam_bench.errors import ConfigError, SlamBenchError
from slam_bench.metrics.trajectory import DEFAULT_MAX_GAP_S, ate, relation_errors, rpe
from slam_bench.metrics.trajectory.alignment import ALIGNMENTS
from slam_bench.metrics.trajectory.rpe import DELTA_UNITS
from slam_bench.protocol import (
    FINAL_TRAJECTORY_SECTION,
    MAP_METRIC_VALUES,
    MAP_METRICS,
    OCCUPIED_ALL_CELLS,
)
from slam_bench.results import layout
from slam_bench.results.atomic import (
    NON_FINITE_KEY,
    ensure_dir,
    finite_or_null,
    write_json,
    write_text,
)

DEFAULT_PARAMS: dict[str, dict[str, Any]] = {
    "ate": {"alignment": "se2", "max_gap_s": DEFAULT_MAX_GAP_S},
    "rpe": {"delta": 1.0, "delta_unit": "m", "all_pairs": True, "max_gap_s": DEFAULT_MAX_GAP_S},
    "relations": {"max_gap_s": DEFAULT_MAX_GAP_S},
}
NO_MAP_NOTE = "no map given: no map metric"
_TEXT_FILES = {
    "ate_rmse": layout.RMSE_TXT,
    "occupied_proportion": layout.OCCUPIED_TXT,
    OCCUPIED_ALL_CELLS: layout.OCCUPIED_ALL_CELLS_TXT,
    "corners": layout.CORNERS_TXT,
    "enclosed_areas": layout.ENCLOSED_TXT,
}


def merge_params(params: dict | None) -> dict[str, dict[str, Any]]:
    """DEFAULT_PARAMS overlaid with `params` (map groups kept as given); unknown or ill-typed
    trajectory keys are a ConfigError."""
    merged: dict[str, dict[str, Any]] = copy.deepcopy(DEFAULT_PARAMS)
    known = (*merged, *MAP_METRICS)
    for group, values in (params or {}).items():
        if group not in known:
            raise ConfigError(
                f"evaluate params: unknown group {group!r} (known: {', '.join(known)})"
            )
        if not isinstance(values, dict):
            raise ConfigError(f"evaluate params: {group!r} must be a mapping")
        if group in MAP_METRICS:
            merged[group] = dict(values)
            continue
        unknown = set(values) - set(merged[group])
        if unknown:
            raise ConfigError(f"evaluate params: unknown key(s) {sorted(unknown)} in {group!r}")
        merged[group].update(values)
    if merged["ate"]["alignment"] not in ALIGNMENTS:
        raise ConfigError(f"evaluate params: ate.alignment must be one of {ALIGNMENTS}")
    if merged["rpe"]["delta_unit"] not in DELTA_UNITS:
        raise ConfigError(f"evaluate params: rpe.delta_unit must be one of {DELTA_UNITS}")
    for group in ("ate", "rpe", "relations"):
        gap = merged[group]["max_gap_s"]
        if not _finite(gap) or gap < 0:
            raise ConfigError(
                f"evaluate params: {group}.max_gap_s must be a finite number >= 0, got {gap!r}"
            )
    delta = merged["rpe"]["delta"]
    if not _finite(delta) or delta <= 0:
        raise ConfigError(f"evaluate params: rpe.delta must be a finite number > 0, got {delta!r}")
    if merged["rpe"]["delta_unit"] == "frames" and float(delta) != int(delta):
        raise ConfigError("evaluate params: rpe.delta in frames must be an integer")
    return merged


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_params(params: dict | None) -> None:
    """Raise ConfigError for any parameter the evaluation would reject, before a run starts
    (the orchestrator calls this while reading the config, so a typo costs no run time)."""
    from slam_bench.metrics.maps.params import SECTIONS, build

    merged = merge_params(params)
    for section, cls in SECTIONS.items():
        build(cls, merged.get(section), section)


def _trajectory_metrics(
    estimate: Trajectory,
    reference: Trajectory | None,
    relations: list[Relation] | None,
    p: dict[str, dict[str, Any]],
    notes: list[str],
) -> dict[str, Any]:
    out: dict[str, Any] = {"ate_rmse": None, "ate": None, "rpe": None, "relations": None}
    if reference is not None:
        try:
            res = ate(estimate, reference, p["ate"]["alignment"], p["ate"]["max_gap_s"])
            out["ate"], out["ate_rmse"] = res.as_dict(), res.rmse
            if res.n_unmatched:
                notes.append(
                    f"ate: {res.n_unmatched} of {len(reference)} reference poses have no estimate "
                    "pose at their time (outside its span or in a gap) and were not compared"
                )
        except SlamBenchError as exc:
            notes.append(f"ate not computed: {exc}")
        try:
            r = p["rpe"]
            out["rpe"] = rpe(
                estimate,
                reference,
                r["delta"],
                r["delta_unit"],
                bool(r["all_pairs"]),
                r["max_gap_s"],
            ).as_dict()
        except SlamBenchError as exc:
            notes.append(f"rpe not computed: {exc}")
    if relations is not None:
        try:
            rel = relation_errors(estimate, relations, p["relations"]["max_gap_s"])
            out["relations"] = rel.as_dict()
            if rel.n_outside:
                notes.append(
                    f"relations: {rel.n_outside} of {len(relations)} relations have an endpoint "
                    "outside the estimate's time span (or in a gap) and were not evaluated"
                )
        except SlamBenchError as exc:
            notes.append(f"relations not computed: {exc}")
    return out


def _map_metrics(grid: Any, map_params: dict, notes: list[str]) -> tuple[dict[str, Any], dict]:
    from slam_bench.metrics import maps

    values: dict[str, Any] = dict.fromkeys(MAP_METRIC_VALUES)
    try:
        res = maps.compute_map_metrics(grid, map_params or None)
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - keep the trajectory metrics; say why in notes
        notes.append(f"map metrics not computed: {type(exc).__name__}: {exc}")
        return values, dict(map_params)
    for k in MAP_METRIC_VALUES:
        values[k] = res.get(k)
        if values[k] is None:
            notes.append(f"{k} not computed")
    notes.extend(str(n) for n in res.get("notes", []))
    return values, dict(res.get("parameters", {}))


def _number_text(value: float | int) -> str:
    """Just the number: counts as integers (numpy's too), the rest as round-trip floats."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return f"{int(value)}\n"
    return f"{float(value)!r}\n"


def evaluate_files(
    map_path: Path | str | None,
    out_dir: Path | str,
    trajectory: Path | str | None = None,
    reference: Path | str | None = None,
    relations: Path | str | None = None,
    params: dict | None = None,
    final_trajectory: Path | str | None = None,
) -> dict:
    """Compute every metric the inputs allow, write the text files and metrics.json into
    out_dir, and return the metrics.json content. Any of the map and the trajectory may be
    absent, not both; a trajectory needs a reference or relations unless a map is given."""
    p = merge_params(params)
    _check_inputs(map_path, [trajectory] if trajectory is not None else [], reference, relations)
    if final_trajectory is not None and trajectory is None:
        raise ConfigError("evaluate: a final trajectory needs the per-scan trajectory too")
    # Read everything first: a bad file stops here, before anything is written.
    grid, ests, ref, rels = _read(
        map_path, [trajectory] if trajectory is not None else [], reference, relations
    )
    final = _read_final(final_trajectory)
    metrics = _compute(grid, ests[0] if ests else None, ref, rels, p, final)
    _write(Path(out_dir), metrics)
    return metrics


def evaluate_trajectories(
    trajectories: list[Path | str],
    out_dir: Path | str,
    reference: Path | str | None = None,
    relations: Path | str | None = None,
    map_path: Path | str | None = None,
    params: dict | None = None,
) -> tuple[list[tuple[str, dict]], dict | None]:
    """Several estimates against one reference and/or relations file (as evo_res tabulates):
    each into out_dir/<name>/ (name: the file's stem, made unique), the map (if any) once into
    out_dir. Returns ([(name, metrics)], the map's metrics or None); every file is read first."""
    p = merge_params(params)
    if not trajectories:
        raise ConfigError("evaluate: no trajectory given")
    if reference is None and relations is None:
        raise ConfigError("evaluate: several trajectories need a reference or relations file")
    _check_inputs(map_path, trajectories, reference, relations)
    grid, ests, ref, rels = _read(map_path, trajectories, reference, relations)
    out = Path(out_dir)
    names = unique_names(trajectories)
    map_metrics = None
    if grid is not None:
        map_metrics = _compute(grid, None, None, None, p)
    table = [(name, _compute(None, est, ref, rels, p)) for name, est in zip(names, ests)]
    for name, metrics in table:
        _write(out / name, metrics)
    if map_metrics is not None:
        _write(out, map_metrics)
    return table, map_metrics


def unique_names(paths: list[Path | str]) -> list[str]:
    """Each file's stem; a repeated stem gets -2, -3, ... (a/est.tum and b/est.tum)."""
    names: list[str] = []
    for path in paths:
        stem = Path(path).stem or "trajectory"
        name, k = stem, 1
        while name in names:
            k += 1
            name = f"{stem}-{k}"
        names.append(name)
    return names


def _check_inputs(
    map_path: Path | str | None, trajectories: list, reference: Any, relations: Any
) -> None:
    if not trajectories and (reference is not None or relations is not None):
        raise ConfigError("evaluate: a reference or relations file needs a trajectory to evaluate")
    if map_path is None and not trajectories:
        raise ConfigError("evaluate: nothing to evaluate: give a map and/or a trajectory")
    if map_path is None and reference is None and relations is None:
        raise ConfigError(
            "evaluate: a trajectory alone has no metric: give a reference or "
            "relations file (or a map)"
        )


def _read(
    map_path: Path | str | None, trajectories: list, reference: Any, relations: Any
) -> tuple[Any, list[Trajectory], Trajectory | None, list[Relation] | None]:
    from slam_bench.datasets.relations import read_relations
    from slam_bench.datasets.tum import read_tum
    from slam_bench.metrics.maps import load_map

    grid = load_map(Path(map_path)) if map_path is not None else None
    ests = [read_tum(Path(t)) for t in trajectories]
    ref = read_tum(Path(reference)) if reference is not None else None
    rels = read_relations(Path(relations)) if relations is not None else None
    return grid, ests, ref, rels


def _read_final(final_trajectory: Path | str | None) -> Trajectory | None:
    from slam_bench.datasets.tum import read_tum

    return read_tum(Path(final_trajectory)) if final_trajectory is not None else None


def _compute(
    grid: Any,
    est: Trajectory | None,
    ref: Trajectory | None,
    rels: list[Relation] | None,
    p: dict[str, dict[str, Any]],
    final: Trajectory | None = None,
) -> dict:
    notes: list[str] = []
    metrics: dict[str, Any] = {"ate_rmse": None, "ate": None, "rpe": None, "relations": None}
    if est is not None:
        if ref is None and rels is None:
            notes.append("trajectory given without a reference or relations: no trajectory metric")
        metrics.update(_trajectory_metrics(est, ref, rels, p, notes))
    metrics[FINAL_TRAJECTORY_SECTION] = None
    if final is not None and (ref is not None or rels is not None):
        final_notes: list[str] = []
        metrics[FINAL_TRAJECTORY_SECTION] = _trajectory_metrics(final, ref, rels, p, final_notes)
        notes.extend(f"final trajectory: {n}" for n in final_notes)
    map_params = {k: p[k] for k in MAP_METRICS if k in p}
    if grid is not None:
        map_values, map_parameters = _map_metrics(grid, map_params, notes)
    else:
        map_values, map_parameters = dict.fromkeys(MAP_METRIC_VALUES), {}
        notes.append(NO_MAP_NOTE)
    metrics.update(map_values)

    parameters: dict[str, Any] = {}
    if est is not None and ref is not None:
        parameters["ate"], parameters["rpe"] = dict(p["ate"]), dict(p["rpe"])
    if est is not None and rels is not None:
        parameters["relations"] = dict(p["relations"])
    parameters.update(map_parameters)
    metrics["parameters"] = parameters
    metrics, not_finite = finite_or_null(metrics)
    for where in not_finite:  # JSON has no NaN/inf: say so rather than write a bare token
        notes.append(f"{where} was not a finite number: written as null")
    metrics["notes"] = notes
    if not_finite:  # the key every strict results file lists them under (results/atomic.py)
        metrics[NON_FINITE_KEY] = not_finite
    return metrics


def _write(out_dir: Path, metrics: dict) -> None:
    out = ensure_dir(out_dir)
    try:
        for key, name in _TEXT_FILES.items():
            if metrics[key] is None:
                (out / name).unlink(missing_ok=True)  # a stale number from an earlier run
            else:
                write_text(out / name, _number_text(metrics[key]))
        write_json(out / layout.METRICS_JSON, metrics)  # last: its presence means "complete"
    except OSError as exc:
        raise ConfigError(f"{out}: cannot write the results ({exc.strerror or exc})") from None
