"""Trajectory figures: per sequence the reference and each algorithm's median run (by ATE),
per run its own track; over the ground-truth floor plan where the sequence has one, else (run
pages) over the run's own final map, which shares the estimate's frame. A run that wrote a
final trajectory (trajectory_final.tum: a graph SLAM's whole sequence after its final
optimisation) gets it drawn too, dash-dotted in the run's colour beside the per-scan one, each
placed by its own ATE alignment: the two differ most where the per-scan poses jumped or
drifted before a loop closure, which is what the figure should show."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from slam_bench.core.types import Trajectory
from slam_bench.errors import InputError
from slam_bench.metrics.trajectory import ate
from slam_bench.protocol import FINAL_TRAJECTORY_SECTION
from slam_bench.report import aggregate as agg
from slam_bench.report import file_cache
from slam_bench.report.loading import Results, RunRecord, SequenceInfo
from slam_bench.report.map_images import crop_known
from slam_bench.report.plots import TrackLine, align_for_display, trajectory_plot
from slam_bench.results import layout

REFERENCE_COLOUR = "#000000"


def read_reference(info: SequenceInfo) -> tuple[Trajectory | None, str | None]:
    if info.reference is None:
        return None, None
    reference, why = file_cache.trajectory_file(info.reference)
    return reference, (f"reference unreadable: {why}" if why else None)


FINAL_STYLE = "-."  # a final trajectory: the run's colour, dash-dotted


def run_track(
    run: RunRecord, reference: Trajectory | None, final: bool = False
) -> tuple[np.ndarray | None, str]:
    """(xy of the run in the reference frame where it can be aligned, how it was placed); with
    final, of its final trajectory (aligned by the final trajectory's own ATE transform)."""
    name = layout.FINAL_TRAJECTORY if final else layout.TRAJECTORY
    est, why = file_cache.trajectory_file(run.file(name))
    if est is None:
        return None, why or f"no {name}"
    if reference is None:
        return align_for_display(est, None)[:, :2], "map frame (no reference)"
    section = run.metrics.get(FINAL_TRAJECTORY_SECTION) if final else run.metrics
    ate_metrics = section.get("ate") if isinstance(section, dict) else None
    recorded: dict[str, Any] = ate_metrics if isinstance(ate_metrics, dict) else {}
    method = recorded.get("alignment", "se2")
    if method == "none":
        return align_for_display(est, None)[:, :2], "unaligned (alignment: none)"
    tf = recorded.get("transform")
    if isinstance(tf, dict) and all(isinstance(tf.get(k), (int, float)) for k in ("x", "y", "yaw")):
        return align_for_display(est, np.array([tf["x"], tf["y"], tf["yaw"]]))[
            :, :2
        ], "SE(2)-aligned with the ATE transform"
    try:  # metrics.json lacks the transform (an older or failed evaluation): redo the ATE fit
        transform = ate(est, reference, alignment="se2").transform
    except InputError as exc:
        return align_for_display(est, None)[:, :2], f"unaligned ({exc})"
    return align_for_display(est, transform)[:, :2], "SE(2)-aligned onto the reference"


def sequence_plot(results: Results, sequence: str, path: Path) -> list[str]:
    """Write the sequence's trajectory figure; returns notes for the caption."""
    info = results.sequences[sequence]
    reference, ref_note = read_reference(info)
    notes = [ref_note] if ref_note else []
    floor, floor_note = file_cache.map_file(info.floorplan) if info.floorplan else (None, None)
    if floor_note:
        notes.append(f"floor plan unreadable: {floor_note}")
    lines: list[TrackLine] = []
    if reference is not None:
        lines.append(TrackLine("reference", reference.xy, REFERENCE_COLOUR, "--", 1.6))
    colours = agg.colours(results.algorithms)
    for alg in results.algorithms:
        run = agg.representative_run(results, sequence, alg)
        if run is None:
            if results.cell(sequence, alg):
                notes.append(f"{alg}: no ok run to draw")
            continue
        xy, how = run_track(run, reference)
        if xy is None:
            notes.append(f"{alg} run-{run.iteration}: {how}")
            continue
        pick = "median ATE" if run.metric("ate_rmse") is not None else "first ok"
        lines.append(TrackLine(f"{alg} (run-{run.iteration}, {pick})", xy, colours[alg]))
        final = final_line(run, reference, colours[alg], f"{alg} final", notes)
        if final is not None:
            lines.append(final)
    where = "over the ground-truth floor plan" if floor is not None else "no floor plan"
    frame = (
        "estimates SE(2)-aligned onto the reference"
        if reference is not None
        else "estimates in their own map frames (no reference)"
    )
    trajectory_plot(
        lines,
        floor.grid if floor else None,
        f"{sequence}: trajectories ({where})",
        path,
        note=frame + ("; " + "; ".join(notes) if notes else ""),
    )
    return notes


def run_plot(results: Results, run: RunRecord, path: Path) -> tuple[bool, str]:
    """Write one run's trajectory figure: (written, how it is drawn or why it is not)."""
    info = results.sequences[run.sequence]
    reference, _ = read_reference(info)
    xy, how = run_track(run, reference)
    if xy is None:
        return False, how
    colour = agg.colours(results.algorithms)[run.algorithm]
    lines = [TrackLine(f"{run.algorithm} run-{run.iteration}", xy, colour)]
    notes: list[str] = []
    final = final_line(run, reference, colour, "final trajectory", notes)
    if final is not None:
        lines.append(final)
        how += "; dash-dotted: the final trajectory"
    how += "".join(f"; {n}" for n in notes)
    if reference is not None:
        lines.insert(0, TrackLine("reference", reference.xy, REFERENCE_COLOUR, "--", 1.6))
    floor = None
    if info.floorplan is not None and reference is not None:
        m, _ = file_cache.map_file(info.floorplan)
        floor = m.grid if m else None
    if floor is None and reference is None:
        own, _ = file_cache.map_file(run.file(layout.FINAL_MAP_YAML))
        floor = crop_known(own.grid) if own else None
        how += "; over the run's own final map" if own else ""
    trajectory_plot(lines, floor, f"{run.label}: trajectory", path, note=how)
    return True, how


def final_line(
    run: RunRecord, reference: Trajectory | None, colour: str, label: str, notes: list[str]
) -> TrackLine | None:
    """The run's final trajectory as a line, or None where it wrote none (most SLAMs); an
    unreadable one is a note, not a failure."""
    if run.file(layout.FINAL_TRAJECTORY) is None:
        return None
    xy, how = run_track(run, reference, final=True)
    if xy is None:
        notes.append(f"{run.algorithm} run-{run.iteration} final trajectory: {how}")
        return None
    return TrackLine(label, xy, colour, FINAL_STYLE, 1.1)
