"""Turn each configured sequence into a SequenceSpec the runs can replay.

A synthetic sequence is generated into OUT/sequences/<name>/ (the generator reuses it while
its options are unchanged). A recorded one is opened once here, and its first scan read, so
that an unreadable file is the reader's one-line reason (the orchestrator then refuses the
benchmark, exit 2) instead of failing every run deep inside a player. Every input file is
hashed: results name the bytes they came from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slam_bench.core.types import Sequence
from slam_bench.datasets.open import open_sequence
from slam_bench.errors import SlamBenchError
from slam_bench.orchestration.config import SequenceConfig
from slam_bench.orchestration.run_spec import SequenceSpec
from slam_bench.results import layout


@dataclass
class PreparedSequence:
    """A sequence ready to run (spec) or the reason its runs fail (error)."""

    name: str
    spec: SequenceSpec | None
    error: str | None = None
    sources: list[dict[str, str]] = field(default_factory=list)  # [{path, sha256}]
    has_reference: bool = False
    has_relations: bool = False
    floorplan: str | None = None
    reference: str | None = None
    # stamps of its scans in log order, for the live progress's totals (not in results.json)
    scan_stamps: list[float] = field(default_factory=list, repr=False)

    def window_totals(self, start_offset_s: float, duration_s: float | None) -> tuple[int, float]:
        """(scans, seconds of sequence time) a run with this window plays: a close estimate,
        the window counted from the first scan, where the player counts from the first event."""
        if not self.scan_stamps:
            return 0, 0.0
        t0 = self.scan_stamps[0] + start_offset_s
        t1 = None if duration_s is None else t0 + duration_s
        inside = [t for t in self.scan_stamps if t >= t0 and (t1 is None or t <= t1)]
        return len(inside), (max(inside) - min(inside)) if inside else 0.0

    def info(self, root: Path) -> dict[str, Any]:
        """The results.json entry (paths inside the results folder are relative to it)."""
        return {
            "sources": [
                {"path": _rel(root, s["path"]), "sha256": s["sha256"]} for s in self.sources
            ],
            "has_reference": self.has_reference,
            "has_relations": self.has_relations,
            "floorplan": _rel(root, self.floorplan),
            "reference": _rel(root, self.reference),
            "error": self.error,
        }


def _rel(root: Path, path: str | None) -> str | None:
    if path is None:
        return None
    try:
        return str(Path(path).resolve().relative_to(Path(root).resolve()))
    except ValueError:
        return str(path)


def prepare_sequence(cfg: SequenceConfig, output_dir: Path) -> PreparedSequence:
    """Never raises for bad input data: the failure is returned for the matrix to record."""
    try:
        if cfg.synthetic is not None:
            return _prepare_synthetic(cfg, Path(output_dir))
        return _prepare_recorded(cfg, Path(output_dir))
    except SlamBenchError as exc:
        return PreparedSequence(name=cfg.name, spec=None, error=str(exc))


def _prepare_synthetic(cfg: SequenceConfig, output_dir: Path) -> PreparedSequence:
    from slam_bench.datasets.synthetic import SyntheticOptions, generate

    folder = output_dir / layout.SEQUENCES_DIR / cfg.name
    out = generate(folder, SyntheticOptions.from_dict(dict(cfg.synthetic or {})))  # cached
    files = {
        "bag": str(out.bag),
        "reference": str(out.ground_truth_tum),
        "floorplan": str(out.floorplan_yaml),
        "floorplan_pgm": str(out.floorplan_pgm),
    }
    reference = str(cfg.reference) if cfg.reference else files["reference"]
    floorplan = str(cfg.floorplan) if cfg.floorplan else files["floorplan"]
    relations = str(cfg.relations) if cfg.relations else None
    inputs = [files["bag"], reference, floorplan, files["floorplan_pgm"]]
    if relations:
        inputs.append(relations)
    seq = open_sequence(files["bag"], **cfg.reader_options())
    return _finish(cfg, files["bag"], inputs, reference, relations, floorplan, seq)


def _prepare_recorded(cfg: SequenceConfig, output_dir: Path) -> PreparedSequence:
    from slam_bench.errors import InputError

    assert cfg.path is not None
    seq = open_sequence(
        cfg.path, reference=cfg.reference, relations=cfg.relations, **cfg.reader_options()
    )
    try:
        next(iter(seq.scans()))
    except StopIteration:
        raise InputError(f"{cfg.path}: no laser scans in this sequence") from None
    found = [Path(s.path) for s in seq.meta.sources]
    reference = str(cfg.reference) if cfg.reference else None
    if reference is None:
        reference = next((str(p) for p in found if p.suffix == ".tum"), None)
    if reference is None and seq.reference is not None and len(seq.reference) > 0:
        # A reference inside the bag itself: give the evaluator a TUM file of it.
        from slam_bench.datasets.tum import write_tum

        ref_path = output_dir / layout.SEQUENCES_DIR / cfg.name / "reference.tum"
        write_tum(ref_path, seq.reference)
        reference = str(ref_path)
    relations = (
        str(cfg.relations)
        if cfg.relations
        else next((str(p) for p in found if p.suffix == ".relations"), None)
    )
    floorplan = (
        str(cfg.floorplan)
        if cfg.floorplan
        else (str(seq.meta.floorplan) if seq.meta.floorplan else None)
    )
    inputs = [str(cfg.path)] + [p for p in (reference, relations, floorplan) if p]
    inputs += [str(p) for p in found]  # files the reader pulled in beside it
    return _finish(cfg, str(cfg.path), inputs, reference, relations, floorplan, seq)


def _finish(
    cfg: SequenceConfig,
    path: str,
    inputs: list[str],
    reference: str | None,
    relations: str | None,
    floorplan: str | None,
    seq: Sequence,
) -> PreparedSequence:
    from slam_bench.datasets.hashing import source_files

    laser_pose = seq.laser_pose

    unique = list(dict.fromkeys(str(Path(p).resolve()) for p in inputs))
    sources = [{"path": s.path, "sha256": s.sha256} for s in source_files(unique)]
    spec = SequenceSpec(
        name=cfg.name,
        path=str(Path(path).resolve()),
        reader_options=cfg.reader_options(),
        reference=reference,
        relations=relations,
        floorplan=floorplan,
        input_sha256={s["path"]: s["sha256"] for s in sources},
        laser_pose=(float(laser_pose.x), float(laser_pose.y), float(laser_pose.yaw)),
    )
    return PreparedSequence(
        name=cfg.name,
        spec=spec,
        sources=sources,
        has_reference=reference is not None,
        has_relations=relations is not None,
        floorplan=floorplan,
        reference=reference,
        scan_stamps=[scan.stamp for scan in seq.scans()],  # 0.1 s for the default sequence
    )
