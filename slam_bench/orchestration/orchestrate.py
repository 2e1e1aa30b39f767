"""The benchmark from start to end: check the output folder, prepare the sequences, run the
matrix, keep results.json current after every run, print a summary, build the report.

results.json is rewritten atomically after every finished run, so killing the orchestrator
(or a full disk) loses nothing that had finished. Failed SLAM runs are results, not errors:
the exit code is 0 when the matrix completed, 130/143 after SIGINT/SIGTERM, and 1 when the
output folder could not be written mid-benchmark.
"""

from __future__ import annotations

import errno
import shutil
import sqlite3
import sys
import threading
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, TextIO

from slam_bench import __version__
from slam_bench.errors import ConfigError, InputError
from slam_bench.orchestration.config import BenchmarkConfig
from slam_bench.orchestration.domain_lease import DomainLease
from slam_bench.orchestration.fastdds_shm import clean_stale_fastdds_shm
from slam_bench.orchestration.live_registry import LiveRegistry
from slam_bench.orchestration.matrix import MatrixEntry, canonical_hash, expand
from slam_bench.orchestration.output_lock import OutputLock
from slam_bench.orchestration.prepare import PreparedSequence, prepare_sequence
from slam_bench.orchestration.progress import LiveProgress
from slam_bench.orchestration.resources import machine_info
from slam_bench.orchestration.run_index import RunIndex
from slam_bench.orchestration.run_spec import RunResult
from slam_bench.orchestration.signals import StopOnSignals
from slam_bench.orchestration.subreaper import end_orphans_of_dead_supervisors
from slam_bench.report.stats import summarize
from slam_bench.results import atomic, layout

MIN_FREE_BYTES = 100 * 1024 * 1024  # below this before a run starts, stop launching
PER_RUN_BYTES = 64 * 1024 * 1024  # one run of the default 100 m sequence writes ~57 MiB (maps, GIF)
SOFTWARE = {  # name in results.json -> distribution name
    "rclpy": "ros-jazzy-rclpy",
    "numpy": "numpy",
    "opencv": "opencv-python-headless",
    "numba": "numba",
    "rosbags": "rosbags",
    "scipy": "scipy",
    "dask": "dask",
    "distributed": "distributed",
    "psutil": "psutil",
}


class OutputFull(Exception):
    """The results folder stopped accepting writes (disk full, quota, removed)."""


class OutputGone(OutputFull):
    """The results folder was deleted (or replaced) while the benchmark ran: nothing more may
    be written, or it would be recreated without its run index and lock."""


def _check_output_there(root: Path, lock: OutputLock) -> None:
    if not lock.still_held():
        raise OutputGone(f"the output folder {root} was deleted while the benchmark ran")


def orchestrate(
    config: BenchmarkConfig,
    output_dir: str | Path,
    *,
    resume: bool = False,
    stop_event: threading.Event | None = None,
    out: TextIO | None = None,
    report: bool = True,
    progress: str = "auto",
    progress_period_s: float | None = None,
) -> int:
    """progress: "auto" (a live display on a terminal, plain lines otherwise), "plain" or
    "off"; progress_period_s: how often it updates (progress.py's defaults)."""
    out = out or sys.stdout
    root = Path(output_dir).resolve()
    check_output_dir(root, runs=config.run_count())
    display = ProgressOptions(progress, progress_period_s)
    with OutputLock(root) as lock:  # a second orchestrate on this folder fails here, at once
        return _orchestrate_locked(
            config, root, resume, stop_event or threading.Event(), out, report, display, lock
        )


class ProgressOptions:
    """How the live progress shows (orchestrate's progress arguments)."""

    MODES = ("auto", "plain", "off")

    def __init__(self, mode: str, period_s: float | None) -> None:
        if mode not in self.MODES:
            raise ConfigError(f"progress: {mode!r} is not one of {', '.join(self.MODES)}")
        self.mode, self.period_s = mode, period_s

    def display(self, out: TextIO, total_runs: int) -> LiveProgress | None:
        if self.mode == "off":
            return None
        tty = False if self.mode == "plain" else None
        return LiveProgress(out, total_runs, tty=tty, period_s=self.period_s)


def _orchestrate_locked(
    config: BenchmarkConfig,
    root: Path,
    resume: bool,
    stop_event: threading.Event,
    out: TextIO,
    report: bool,
    display: ProgressOptions,
    lock: OutputLock,
) -> int:
    _loopback_discovery()
    orphans = end_orphans_of_dead_supervisors()
    if orphans:
        print(
            f"orchestrate: ended {len(orphans)} processes left running by benchmarks that"
            " were killed outright",
            file=out,
            flush=True,
        )
    stale = clean_stale_fastdds_shm()
    if stale:
        print(
            f"orchestrate: removed {len(stale)} Fast DDS shared-memory files of processes"
            " that died without removing them",
            file=out,
            flush=True,
        )
    index = RunIndex(root / layout.RUN_INDEX_DB, root=root)
    try:
        with StopOnSignals(stop_event) as signals:
            code = _benchmark(config, root, index, resume, stop_event, out, display, lock)
            if signals.exit_code is not None:
                print(
                    f"orchestrate: interrupted; finished runs are saved in {root}",
                    file=out,
                    flush=True,
                )
                return signals.exit_code
    finally:
        index.close()
    if code == 0 and report:
        _build_report(root, out)
    return code


def check_output_dir(root: Path, runs: int) -> None:
    """Fail before anything runs when the results cannot be written."""
    try:
        root.mkdir(parents=True, exist_ok=True)
        probe = root / f".write-test-{time.monotonic_ns()}"
        probe.write_bytes(b"x")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(
            f"--output {root}: folder is not writable ({exc.strerror or exc})"
        ) from None
    free = shutil.disk_usage(root).free
    need = MIN_FREE_BYTES + runs * PER_RUN_BYTES
    if free < need:
        raise ConfigError(
            f"--output {root}: only {free / 2**20:.0f} MiB free, {runs} runs need"
            f" about {need / 2**20:.0f} MiB"
        )


def _loopback_discovery() -> None:
    """Every process the runs start inherits this: DDS discovery stays on this machine."""
    import os

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def _benchmark(
    config: BenchmarkConfig,
    root: Path,
    index: RunIndex,
    resume: bool,
    stop_event: threading.Event,
    out: TextIO,
    display: ProgressOptions,
    lock: OutputLock,
) -> int:
    prepared = _prepare_all(config, root, out)
    entries = expand(config, prepared, root)
    book = ResultsBook(config, root, prepared, entries)
    live_progress = display.display(out, len(entries))
    progress = Progress(len(entries), out, live_progress)
    to_run: list[MatrixEntry] = []
    live = LiveRegistry(root)  # lets `slam-bench monitor` find the runs' domains
    try:
        for entry in entries:
            reused = index.reusable(*entry.key, entry.spec.config_hash) if resume else None
            if reused is not None:
                book.add(entry, reused, reused=True)
                progress.done(entry, reused, note="reused (--resume)")
            else:  # every sequence was readable: _prepare_all refuses the benchmark otherwise
                to_run.append(entry)
        book.write()

        def on_start(entry: MatrixEntry, domain: int) -> None:
            _check_output_there(root, lock)
            _ensure_space(root)
            shutil.rmtree(entry.spec.output_dir, ignore_errors=True)  # no stale files mixed in
            live.run_started(entry.label, domain)
            progress.start(entry, domain, prepared[entry.spec.sequence.name])

        def on_result(entry: MatrixEntry, result: RunResult, started: float, domain: int) -> None:
            live.run_finished(domain)
            _check_output_there(root, lock)
            try:
                index.record(
                    result,
                    entry.spec.config_hash,
                    entry.spec.sequence.input_sha256,
                    started_at=started,
                    domain_id=domain,
                )
                book.add(entry, result)
                book.write()
            except Exception as exc:
                raise OutputFull(_write_failure(root, exc)) from exc
            progress.done(entry, result)

        if live_progress is not None:
            live_progress.start()
        _run_matrix(config, root, to_run, on_start, on_result, stop_event, out)
        _check_output_there(root, lock)
    except OutputGone as exc:
        stop_event.set()
        print(f"orchestrate: error: {exc}; stopped", file=out, flush=True)
        return 1
    except (OutputFull, OSError, sqlite3.Error) as exc:
        stop_event.set()
        message = str(exc) if isinstance(exc, OutputFull) else _write_failure(root, exc)
        print(
            f"orchestrate: error: {message}; results saved before this are intact",
            file=out,
            flush=True,
        )
        _try_write(book, None)
        return 1
    finally:
        live.close()
        if live_progress is not None:
            live_progress.stop()
    _try_write(book, out)
    print_summary(book, out)
    return 0


def _run_matrix(
    config: BenchmarkConfig,
    root: Path,
    to_run: list[MatrixEntry],
    on_start: Any,
    on_result: Any,
    stop_event: threading.Event,
    out: TextIO,
) -> None:
    if config.executor == "dask":  # it leases its domains once it knows its worker count
        from slam_bench.orchestration.executor_dask import DaskExecutor

        DaskExecutor(
            config.scheduler,
            config.domain_base,
            local_jobs=config.jobs,
            results=config.dask_results,
        ).run(to_run, on_start, on_result, stop_event)
        return
    from slam_bench.orchestration.executor_local import LocalExecutor

    if not to_run:
        return
    jobs = min(config.jobs, len(to_run))
    with DomainLease(config.domain_base, jobs, owner=str(root)) as ids:
        if len(ids) < jobs:
            print(
                f"orchestrate: only {len(ids)} free ROS_DOMAIN_IDs from {config.domain_base}"
                f" (other benchmarks on this machine hold the rest): {len(ids)} runs at once",
                file=out,
                flush=True,
            )
        LocalExecutor(jobs, config.domain_base, domain_ids=ids).run(
            to_run, on_start, on_result, stop_event
        )


def _prepare_all(config: BenchmarkConfig, root: Path, out: TextIO) -> dict[str, PreparedSequence]:
    """Every sequence opened before any run starts; one that cannot be read at all is an input
    error of the benchmark (exit 2, one line per sequence), never a column of failed runs.
    Recorded sequences go first: a wrong path fails in seconds, not after a generation."""
    done: dict[str, PreparedSequence] = {}
    for synthetic in (False, True):
        for s in config.sequences:
            if (s.synthetic is not None) == synthetic:
                done[s.name] = _prepare(s, root, out)
        bad = [f"sequence '{name}': {p.error}" for name, p in done.items() if p.error]
        if bad:
            raise InputError("\n".join(bad))
    label = str(config.source) if config.source else "config"
    empty = [_empty_window(label, i, s, done[s.name]) for i, s in enumerate(config.sequences)]
    if any(empty):
        raise InputError("\n".join(e for e in empty if e))
    return {s.name: done[s.name] for s in config.sequences}


def _empty_window(label: str, i: int, seq: Any, prep: PreparedSequence) -> str | None:
    """Why the window start_offset (+ duration) of a sequence holds no scan, or None: every
    run of it would play nothing and fail as "the SLAM published no pose"."""
    scans, _ = prep.window_totals(seq.start_offset, seq.duration)
    if scans or not prep.scan_stamps:
        return None
    span = max(prep.scan_stamps) - prep.scan_stamps[0]
    where = f"{label}: sequences[{i}] ('{seq.name}')"
    if seq.start_offset > span:
        return (
            f"{where}: start_offset {seq.start_offset:g} s is beyond the sequence"
            f" (its scans span {span:.3f} s)"
        )
    return (
        f"{where}: start_offset {seq.start_offset:g} s and duration {seq.duration:g} s hold no scan"
    )


def _prepare(seq: Any, root: Path, out: TextIO) -> PreparedSequence:
    t0 = time.monotonic()
    prep = prepare_sequence(seq, root)
    took = time.monotonic() - t0
    if prep.error:
        print(f"prepare {seq.name}: FAILED: {prep.error}", file=out, flush=True)
    else:
        kind = "synthetic" if seq.synthetic is not None else "recorded"
        print(
            f"prepare {seq.name}: {kind}, {len(prep.sources)} input files ({took:.1f} s)",
            file=out,
            flush=True,
        )
    return prep


def _ensure_space(root: Path) -> None:
    free = shutil.disk_usage(root).free
    if free < MIN_FREE_BYTES:
        raise OutputFull(
            f"the disk holding {root} is full: {free / 2**20:.0f} MiB left,"
            f" {MIN_FREE_BYTES / 2**20:.0f} MiB needed to start a run"
        )


def _write_failure(root: Path, exc: BaseException) -> str:
    full = (isinstance(exc, OSError) and exc.errno == errno.ENOSPC) or "full" in str(exc)
    if full:
        return f"the disk holding {root} is full ({exc})"
    return f"cannot write to {root} ({exc})"


def _try_write(book: ResultsBook, out: TextIO | None) -> None:
    """Write results.json; say so (unless out is None) when that is impossible."""
    try:
        book.write()
    except OSError as exc:
        if out is None:
            return
        reason = "disk full" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
        print(
            f"orchestrate: error: cannot write {book.path} ({reason}); the previous version"
            " is intact",
            file=out,
            flush=True,
        )


def _build_report(root: Path, out: TextIO) -> None:
    try:
        from slam_bench.report.build import build_report

        page = build_report(root)
        print(f"report: {page}", file=out, flush=True)
    except Exception as exc:  # the results stay valid without a report
        print(f"report: not built ({type(exc).__name__}: {exc})", file=out, flush=True)


# ---------------------------------------------------------------------------------------------


class ResultsBook:
    """results.json in memory, in matrix order, rewritten whole and atomically."""

    def __init__(
        self,
        config: BenchmarkConfig,
        root: Path,
        prepared: dict[str, PreparedSequence],
        entries: list[MatrixEntry],
    ) -> None:
        self.root = root
        self.path = root / layout.RESULTS_JSON
        self._order = {e.key: i for i, e in enumerate(entries)}
        self._runs: dict[tuple[str, str, int], dict[str, Any]] = {}
        self._lock = threading.Lock()
        run_hashes = sorted({e.spec.config_hash for e in entries})
        self._head = {
            "schema": 1,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "config": config.to_dict(),
            "config_hash": canonical_hash(
                {
                    "runs": run_hashes,
                    "iterations": {a.name: config.iterations_of(a) for a in config.algorithms},
                }
            ),
            "machine": machine_info(),
            "software": software_versions(),
            "sequences": {name: p.info(root) for name, p in prepared.items()},
        }

    def add(self, entry: MatrixEntry, result: RunResult, reused: bool = False) -> None:
        rec = {
            "sequence": result.sequence,
            "algorithm": result.algorithm,
            "iteration": result.iteration,
            "status": result.status,
            "reason": result.reason,
            "dir": _relative(self.root, result.dir or entry.spec.output_dir),
            "metrics": result.metrics,
            "resources": result.resources,
            "wall_time_s": result.wall_time_s,
            "exit_codes": result.exit_codes,
            "config_hash": entry.spec.config_hash,
            "reused": reused,
        }
        with self._lock:
            self._runs[entry.key] = rec

    def runs(self) -> list[dict[str, Any]]:
        with self._lock:
            keys = sorted(self._runs, key=lambda k: self._order.get(k, len(self._order)))
            return [self._runs[k] for k in keys]

    def write(self) -> None:
        doc = dict(self._head)
        doc["updated"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        doc["runs"] = self.runs()
        with self._lock:  # one writer at a time; each write replaces the file whole
            atomic.write_json(self.path, doc)


def _relative(root: Path, path: str) -> str:
    try:
        return str(Path(path).resolve().relative_to(root))
    except ValueError:
        return str(path)


def software_versions() -> dict[str, str | None]:
    from importlib import metadata

    versions: dict[str, str | None] = {"python": sys.version.split()[0], "slam_bench": __version__}
    for name, dist in SOFTWARE.items():
        try:
            versions[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


class Progress:
    """One line per run start and end, flushed: the log of a headless benchmark; with a live
    display (progress.py), it is told too and the lines print above it."""

    def __init__(self, total: int, out: TextIO, live: LiveProgress | None = None) -> None:
        self.total = total
        self.finished = 0
        self.out = out
        self.live = live
        self._lock = threading.Lock()

    def _print(self, line: str) -> None:
        if self.live is not None:
            self.live.log(line)
        else:
            print(line, file=self.out, flush=True)

    def start(self, entry: MatrixEntry, domain: int, prepared: PreparedSequence) -> None:
        with self._lock:
            if self.live is not None:
                scans, seconds = prepared.window_totals(
                    entry.spec.start_offset_s, entry.spec.duration_s
                )
                self.live.run_started(
                    entry.label, entry.spec.output_dir, scans or None, seconds or None
                )
            self._print(f"[start] {entry.label} (ROS_DOMAIN_ID {domain})")

    def done(self, entry: MatrixEntry, result: RunResult, note: str = "") -> None:
        with self._lock:
            if self.live is not None:
                self.live.run_finished(entry.label, result.wall_time_s, reused=bool(note))
            self.finished += 1
            width = len(str(self.total))
            line = (
                f"[{self.finished:{width}d}/{self.total}] {result.status:<7} {entry.label}"
                f"  {result.wall_time_s:.1f} s"
            )
            rmse = result.metrics.get("ate_rmse") if result.metrics else None
            if isinstance(rmse, (int, float)):
                line += f"  ATE {rmse:.3f} m"
            if note:
                line += f"  {note}"
            elif result.reason and result.status != layout.STATUS_OK:
                line += f"  {result.reason}"
            self._print(line)


def print_summary(book: ResultsBook, out: TextIO) -> None:
    """Per sequence x algorithm: runs ok, ATE mean ± std, wall time; then every failed run."""
    runs = book.runs()
    cells: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in runs:
        cells.setdefault((r["sequence"], r["algorithm"]), []).append(r)
    n_ok = sum(r["status"] == layout.STATUS_OK for r in runs)
    print(f"\nSummary: {len(runs)} runs, {n_ok} ok, {len(runs) - n_ok} not ok", file=out)
    header = ("sequence", "algorithm", "ok", "ATE RMSE [m]", "corners", "occupied", "wall [s]")
    rows = [header]
    for (seq, alg), rs in cells.items():
        ok = [r for r in rs if r["status"] == layout.STATUS_OK]
        rows.append(
            (
                seq,
                alg,
                f"{len(ok)}/{len(rs)}",
                _mean_std(ok, "ate_rmse", 3),
                _mean_std(ok, "corners", 0),
                _mean_std(ok, "occupied_proportion", 4),
                _mean_std(rs, "wall_time_s", 1, top=True),
            )
        )
    widths = [max(len(str(row[i])) for row in rows) for i in range(len(header))]
    for row in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths)).rstrip(), file=out)
    bad = [r for r in runs if r["status"] != layout.STATUS_OK]
    if bad:
        print("\nRuns not ok:", file=out)
        for r in bad:
            print(
                f"  {r['sequence']}/{r['algorithm']}/run-{r['iteration']}: {r['status']}:"
                f" {r['reason']}",
                file=out,
            )
    out.flush()


def _mean_std(runs: list[dict[str, Any]], key: str, digits: int, top: bool = False) -> str:
    """The cell's mean ± sample std as the report computes it (report/stats.py)."""
    values = [r.get(key) if top else (r.get("metrics") or {}).get(key) for r in runs]
    numbers = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    summary = summarize(numbers)
    if summary.mean is None:
        return "-"
    if summary.std is None:
        return f"{summary.mean:.{digits}f}"
    return f"{summary.mean:.{digits}f} ± {summary.std:.{digits}f}"
