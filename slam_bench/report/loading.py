"""Read a results folder into plain records, the only input the report has.

results.json is the source of truth (a missing or corrupt one is an InputError). Per-run files
are secondary: a run folder with missing or corrupt files is recorded as such on the run, so
the report shows it instead of crashing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slam_bench.errors import InputError
from slam_bench.results import layout

RUN_FILES = (
    layout.RUN_JSON,
    layout.TRAJECTORY,
    layout.FINAL_MAP_PGM,
    layout.FINAL_MAP_YAML,
    layout.MAP_GIF,
    layout.METRICS_JSON,
    layout.RESOURCES_JSON,
    layout.OCCUPIED_TXT,
    layout.CORNERS_TXT,
    layout.ENCLOSED_TXT,
)


@dataclass
class SequenceInfo:
    name: str
    sources: list[dict[str, Any]] = field(default_factory=list)
    has_reference: bool = False
    has_relations: bool = False
    floorplan: Path | None = None  # map YAML of the ground-truth floor plan
    reference: Path | None = None  # TUM file
    error: str | None = None  # why the sequence could not be prepared


@dataclass
class RunRecord:
    sequence: str
    algorithm: str
    iteration: int
    status: str
    reason: str | None
    dir: Path
    metrics: dict[str, Any]
    resources: dict[str, Any]
    wall_time_s: float | None
    run_json: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)  # missing or unreadable run files
    raw: dict[str, Any] = field(default_factory=dict)  # the results.json entry as written

    @property
    def ok(self) -> bool:
        return self.status == layout.STATUS_OK

    @property
    def label(self) -> str:
        return f"{self.sequence} / {self.algorithm} / run-{self.iteration}"

    def file(self, name: str) -> Path | None:
        """The run's file `name` if it exists, else None."""
        p = self.dir / name
        return p if p.is_file() else None

    def metric(self, key: str) -> float | None:
        v = self.metrics.get(key)
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


@dataclass
class Results:
    root: Path
    created: str
    updated: str
    config: Any
    config_hash: str
    machine: Any
    software: Any
    sequences: dict[str, SequenceInfo]
    runs: list[RunRecord]

    @property
    def algorithms(self) -> list[str]:
        """Algorithms in the order they first appear among the runs (stable colours)."""
        seen: dict[str, None] = {}
        for r in self.runs:
            seen.setdefault(r.algorithm, None)
        return list(seen)

    @property
    def sequence_names(self) -> list[str]:
        seen: dict[str, None] = dict.fromkeys(self.sequences)
        for r in self.runs:
            seen.setdefault(r.sequence, None)
        return list(seen)

    def cell(self, sequence: str, algorithm: str) -> list[RunRecord]:
        runs = [r for r in self.runs if r.sequence == sequence and r.algorithm == algorithm]
        return sorted(runs, key=lambda r: r.iteration)


def load_results(results_dir: Path) -> Results:
    """Parse DIR/results.json and every run folder it names."""
    root = Path(results_dir)
    path = root / layout.RESULTS_JSON
    doc = _read_json_required(path)
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a JSON object at the top level")
    for key in ("sequences", "runs"):
        if key not in doc:
            raise InputError(f"{path}: missing key '{key}'")
    if not isinstance(doc["sequences"], dict):
        raise InputError(f"{path}: 'sequences' must be an object of sequence name -> info")
    if not isinstance(doc["runs"], list):
        raise InputError(f"{path}: 'runs' must be a list")
    sequences = {name: _sequence(root, name, info, path) for name, info in doc["sequences"].items()}
    runs = [_run(root, i, entry, path) for i, entry in enumerate(doc["runs"])]
    for r in runs:
        sequences.setdefault(r.sequence, SequenceInfo(r.sequence))
    return Results(
        root=root,
        created=str(doc.get("created", "")),
        updated=str(doc.get("updated", "")),
        config=doc.get("config"),
        config_hash=str(doc.get("config_hash", "")),
        machine=doc.get("machine"),
        software=doc.get("software"),
        sequences=sequences,
        runs=runs,
    )


def resolve(root: Path, value: Any) -> Path | None:
    """A path from results.json: absolute, or relative to the results folder."""
    if not value:
        return None
    p = Path(str(value))
    if p.is_absolute():
        return p
    return root / p


def read_json_optional(path: Path, problems: list[str]) -> Any:
    """JSON content of `path`, or None with a line in `problems` when absent or corrupt."""
    if not path.is_file():
        problems.append(f"{path.name} is missing")
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        problems.append(f"{path.name} is unreadable ({type(exc).__name__}: {exc})")
        return None


def _read_json_required(path: Path) -> Any:
    if not path.is_file():
        raise InputError(f"{path}: results file not found (is this a slam_bench results folder?)")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None


def _sequence(root: Path, name: str, info: Any, path: Path) -> SequenceInfo:
    if not isinstance(info, dict):
        raise InputError(f"{path}: sequences['{name}'] must be an object")
    sources = info.get("sources") or []
    if not isinstance(sources, list):
        raise InputError(f"{path}: sequences['{name}'].sources must be a list")
    return SequenceInfo(
        name=str(name),
        sources=[s if isinstance(s, dict) else {"path": str(s)} for s in sources],
        has_reference=bool(info.get("has_reference")),
        has_relations=bool(info.get("has_relations")),
        floorplan=resolve(root, info.get("floorplan")),
        reference=resolve(root, info.get("reference")),
        error=None if not info.get("error") else str(info["error"]),
    )


def _run(root: Path, index: int, entry: Any, path: Path) -> RunRecord:
    where = f"{path}: runs[{index}]"
    if not isinstance(entry, dict):
        raise InputError(f"{where} must be an object")
    for key in ("sequence", "algorithm", "iteration", "status"):
        if key not in entry:
            raise InputError(f"{where}: missing key '{key}'")
    try:
        iteration = int(entry["iteration"])
    except (TypeError, ValueError):
        raise InputError(f"{where}: 'iteration' must be an integer") from None
    seq, alg = str(entry["sequence"]), str(entry["algorithm"])
    run_dir = _run_dir(root, entry.get("dir"), seq, alg, iteration)
    problems: list[str] = []
    if not run_dir.is_dir():
        problems.append(f"run folder {run_dir} is missing")
    metrics = entry.get("metrics") if isinstance(entry.get("metrics"), dict) else None
    resources = entry.get("resources") if isinstance(entry.get("resources"), dict) else None
    file_problems: list[str] = []
    if run_dir.is_dir():
        from_file = read_json_optional(run_dir / layout.METRICS_JSON, file_problems)
        if not metrics and isinstance(from_file, dict):
            metrics = from_file
        from_file = read_json_optional(run_dir / layout.RESOURCES_JSON, file_problems)
        if not resources and isinstance(from_file, dict):
            resources = from_file
        run_json = read_json_optional(run_dir / layout.RUN_JSON, file_problems)
        for name in RUN_FILES:
            if (
                name not in (layout.METRICS_JSON, layout.RESOURCES_JSON, layout.RUN_JSON)
                and not (run_dir / name).is_file()
            ):
                file_problems.append(f"{name} is missing")
    else:
        run_json = None
    # A failed run is expected to lack outputs: only list what is missing, do not alarm.
    problems.extend(file_problems)
    wall = entry.get("wall_time_s")
    return RunRecord(
        sequence=seq,
        algorithm=alg,
        iteration=iteration,
        status=str(entry["status"]),
        reason=None if entry.get("reason") in (None, "") else str(entry.get("reason")),
        dir=run_dir,
        metrics=metrics or {},
        resources=resources or {},
        wall_time_s=float(wall) if isinstance(wall, (int, float)) else None,
        run_json=run_json if isinstance(run_json, dict) else None,
        problems=problems,
        raw=entry,
    )


def _run_dir(root: Path, value: Any, seq: str, alg: str, iteration: int) -> Path:
    """The run folder: results.json's `dir` if it exists, else the layout's place for it."""
    given = resolve(root, value)
    if given is not None and given.is_dir():
        return given
    return layout.run_dir(root, seq, alg, iteration)
