"""The report's parameter sweeps: for each swept algorithm (a family of variants, results.json
config `algorithms[].sweep`) and each swept parameter, the report's headline metrics against the
parameter's value (mean and Student-t interval over the ok runs), and for a family of exactly two
swept parameters a heat map of each metric's mean per sequence.

A value of one parameter is met by several variants when others are swept too: its point then
pools the runs of all of them (the marginal over the other parameters; the heat map shows the
joint).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from slam_bench.report import aggregate as agg
from slam_bench.report.loading import Results
from slam_bench.report.plots import METRIC_PLOTS, MetricPlot, save_figure
from slam_bench.report.stats import CI_LEVEL, Summary, summarize

Value = bool | int | float | str
HEAT_ANNOTATE_MAX = 12  # cells per side up to which each cell prints its mean


@dataclass(frozen=True)
class Family:
    """The variants of one swept entry: algorithm name -> its swept values."""

    name: str
    params: tuple[str, ...]
    kinds: dict[str, str]  # parameter -> list | linear | log (orchestration/sweep.py)
    variants: dict[str, dict[str, Value]]


def families(results: Results) -> list[Family]:
    """The swept entries of the config, in its order, with the variants that have runs."""
    config = results.config if isinstance(results.config, dict) else {}
    entries = config.get("algorithms")
    ran = set(results.algorithms)
    found: dict[str, Family] = {}
    for entry in entries if isinstance(entries, list) else []:
        sweep = entry.get("sweep") if isinstance(entry, dict) else None
        if not isinstance(sweep, dict) or entry.get("name") not in ran:
            continue
        name, values, kinds = sweep.get("family"), sweep.get("values"), sweep.get("kinds")
        if not isinstance(name, str) or not isinstance(values, dict) or not values:
            continue
        fam = found.setdefault(
            name,
            Family(name, tuple(values), dict(kinds) if isinstance(kinds, dict) else {}, {}),
        )
        if tuple(values) == fam.params:
            fam.variants[str(entry["name"])] = dict(values)
    return list(found.values())


def _numeric(values: list[Value]) -> bool:
    return all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in values)


def _key(value: Value) -> tuple[str, Value]:
    """A value's identity: True is not 1, nor 1 1.0 (a sweep's list may hold both)."""
    return (type(value).__name__, value)


def _ordered(values: list[Value]) -> list[Value]:
    """Distinct values, numbers ascending, others in the order met."""
    distinct = list({_key(x): x for x in values}.values())
    return sorted(distinct, key=float) if _numeric(distinct) else distinct


def _sequences(results: Results, spec: MetricPlot) -> list[str]:
    return [
        s
        for s in results.sequence_names
        if not spec.reference_only or results.sequences[s].has_reference
    ]


def _pooled(results: Results, seq: str, algorithms: list[str], key: str) -> Summary:
    runs = [r for a in algorithms for r in results.cell(seq, a)]
    return summarize([r.metric(key) for r in runs if r.ok], n_total=len(runs))


def _has_values(results: Results, fam: Family, spec: MetricPlot) -> bool:
    seqs = _sequences(results, spec)
    return any(
        r.ok and r.metric(spec.key) is not None
        for a in fam.variants
        for s in seqs
        for r in results.cell(s, a)
    )


def metrics_of(results: Results, fam: Family) -> list[MetricPlot]:
    """The headline metrics (plots.METRIC_PLOTS) that some ok run of the family has."""
    return [spec for spec in METRIC_PLOTS if _has_values(results, fam, spec)]


def parameter_points(
    results: Results, fam: Family, param: str, seq: str, spec: MetricPlot
) -> list[tuple[Value, Summary]]:
    """Each value of `param` (ordered) with the summary of the ok runs of every variant that
    has it, where there is a mean."""
    out = []
    for value in _ordered([v[param] for v in fam.variants.values()]):
        algs = [a for a, v in fam.variants.items() if _key(v[param]) == _key(value)]
        s = _pooled(results, seq, algs, spec.key)
        if s.mean is not None:
            out.append((value, s))
    return out


def parameter_plot(results: Results, fam: Family, param: str, path: Path) -> bool:
    """One panel per metric: mean and interval against the value, a line per sequence.
    False (and no file) when no run of the family has a headline metric."""
    specs = metrics_of(results, fam)
    if not specs:
        return False
    values = _ordered([v[param] for v in fam.variants.values()])
    numeric = _numeric(values)
    xs = [float(x) for x in values] if numeric else list(range(len(values)))
    colours = dict(zip(results.sequence_names, agg.ALGORITHM_PALETTE * 10))
    fig = Figure(figsize=(7.0, 2.6 * len(specs)))
    axes = fig.subplots(len(specs), 1, squeeze=False)[:, 0]
    for ax, spec in zip(axes, specs):
        position = {_key(value): x for value, x in zip(values, xs)}
        for seq in _sequences(results, spec):
            points = [
                (position[_key(value)], s)
                for value, s in parameter_points(results, fam, param, seq, spec)
            ]
            if points:
                _line(ax, points, colours[seq], seq)
        if numeric and fam.kinds.get(param) == "log" and min(xs) > 0:
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(xs, [str(v) for v in values])
        ax.set_ylabel(spec.ylabel, fontsize=8)
        ax.set_title(spec.title, fontsize=9)
        ax.grid(alpha=0.25)
        ax.legend(fontsize=7, title="sequence", title_fontsize=7, frameon=False)
    axes[-1].set_xlabel(param)
    others = [p for p in fam.params if p != param]
    pooled = f"; each point pools the values of {', '.join(others)}" if others else ""
    fig.suptitle(
        f"{fam.name}: the metrics against {param} (mean and {CI_LEVEL:.0%} t-interval over the"
        f" ok runs{pooled})",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure(fig, path)
    return True


def _line(ax: Any, points: list[tuple[float, Summary]], colour: str, label: str) -> None:
    x = np.array([p for p, _ in points])
    mean = np.array([s.mean for _, s in points], dtype=float)
    ax.plot(x, mean, "-", color=colour, linewidth=1.2, label=label)
    for xi, s in points:
        assert s.mean is not None
        if s.ci_low is None or s.ci_high is None:  # one run: no interval
            ax.plot([xi], [s.mean], "o", markerfacecolor="white", color=colour, markersize=5)
            continue
        err = np.array([[s.mean - s.ci_low], [s.ci_high - s.mean]])
        ax.errorbar([xi], [s.mean], yerr=err, fmt="o", color=colour, capsize=3, markersize=4)


def heat_grid(
    results: Results, fam: Family, seq: str, spec: MetricPlot
) -> tuple[list[Value], list[Value], np.ndarray]:
    """(values of the first parameter, of the second, the means [second, first]; NaN where no
    variant has that pair or it has no ok run with the metric)."""
    px, py = fam.params
    xs = _ordered([v[px] for v in fam.variants.values()])
    ys = _ordered([v[py] for v in fam.variants.values()])
    grid = np.full((len(ys), len(xs)), np.nan)
    for alg, values in fam.variants.items():
        s = _pooled(results, seq, [alg], spec.key)
        if s.mean is not None:
            row = [_key(y) for y in ys].index(_key(values[py]))
            grid[row, [_key(x) for x in xs].index(_key(values[px]))] = s.mean
    return xs, ys, grid


def heat_map(results: Results, fam: Family, seq: str, path: Path) -> bool:
    """For two swept parameters: each metric's mean over the ok runs of each pair of values on
    one sequence (blank where none). False (and no file) when the family has not two
    parameters or the sequence no value."""
    if len(fam.params) != 2:
        return False
    px, py = fam.params
    panels = []
    for spec in metrics_of(results, fam):
        if seq in _sequences(results, spec):
            xs, ys, grid = heat_grid(results, fam, seq, spec)
            if np.isfinite(grid).any():
                panels.append((spec, grid))
    if not panels:
        return False
    fig = Figure(figsize=(max(5.0, 1.2 + 0.55 * len(xs)), (1.6 + 0.4 * len(ys)) * len(panels)))
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, (spec, grid) in zip(axes, panels):
        image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis")
        fig.colorbar(image, ax=ax, label=spec.ylabel.split(" [")[0], fraction=0.05)
        ax.set_xticks(range(len(xs)), [str(x) for x in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [str(y) for y in ys], fontsize=7)
        ax.set_xlabel(px, fontsize=8)
        ax.set_ylabel(py, fontsize=8)
        ax.set_title(f"{spec.title} (mean over the ok runs)", fontsize=9)
        if len(xs) <= HEAT_ANNOTATE_MAX and len(ys) <= HEAT_ANNOTATE_MAX:
            for (iy, ix), value in np.ndenumerate(grid):
                if np.isfinite(value):
                    ink = "k" if float(image.norm(value)) > 0.6 else "w"  # legible on yellow
                    ax.text(ix, iy, f"{value:.3g}", ha="center", va="center", fontsize=6, color=ink)
    fig.suptitle(f"{fam.name} on {seq}: {px} x {py}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    return True
