"""One benchmark run: start the nodes, supervise them, tear them down, write run.json and
resources.json. `execute_run(spec)` is the single function every executor calls.

Processes (each in its own process group, ROS_DOMAIN_ID = spec.domain_id, discovery on
localhost, logs in logs/<name>.stdout.log / .stderr.log), started in this order: the SLAM, then
the harness (nodes/harness.py: the player and the recorder, which is the evaluator too, as
nodes of one process, in every playback mode; the player waits until the SLAM subscribes).

Outcomes (never raised; recorded in run.json and the RunResult):
- the player never starts playing (SLAM never subscribes to /scan): failed, "startup timeout";
- the SLAM (or a harness node) exits during the run: failed, exit code + stderr tail;
- no pose or map for stall_timeout_sim_s of sim time (the player sees it): timeout, "stalled";
- wall_timeout_s exceeded: timeout; stop_event set: failed, "stopped";
- the sequence ends: wait up to final_map_grace_s for a map stamped at or after the last scan
  (and for a built-in SLAM's input counts), then SIGINT the harness (the player stops, the
  recorder flushes, then computes metrics.json), then the SLAM;
  ok if a trajectory, a final map and metrics.json exist and a built-in SLAM received every
  scan and odometry message the player sent, failed otherwise.
Teardown always sends SIGINT, SIGTERM, SIGKILL to each group, kills whatever still carries the
run's token (a daemon that left its group, subreaper.py) and removes the Fast DDS shared-memory
files the run's processes left behind.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import threading
import time
from pathlib import Path
from typing import Any

from slam_bench.errors import SlamBenchError
from slam_bench.orchestration.builtins import is_builtin_command
from slam_bench.orchestration.child_env import child_env
from slam_bench.orchestration.params_file import write_params_file
from slam_bench.orchestration.processes import ManagedProcess, clean_fastdds_shm
from slam_bench.orchestration.resources import ProcessTreeSampler
from slam_bench.orchestration.run_json import write_run_json
from slam_bench.orchestration.run_spec import RunResult, RunSpec
from slam_bench.orchestration.subreaper import (
    RUN_TOKEN_ENV,
    SUPERVISOR_ENV,
    become_subreaper,
    carriers,
    end_carriers,
    new_token,
    reap,
    supervisor_id,
)
from slam_bench.protocol import (
    PLAYER_STATS,
    RECORDER_PARTIAL_TRAJECTORY,
    RECORDER_STATE,
    PlayerExit,
    PlayerState,
    PlayerStats,
    RecorderState,
    Resources,
    read_record,
    shortfall_text,
)
from slam_bench.protocol import input_shortfall as protocol_input_shortfall
from slam_bench.results import layout
from slam_bench.results.atomic import write_json

PARAMS_FILE = "slam.params.yaml"  # in logs/
POLL_S = 0.05
HARNESS = "harness"  # the player, the recorder and its evaluator: one process (nodes/harness.py)
HARNESS_PROCESSES = (HARNESS,)
# The player is the one reader of the SLAM's poses: it streams them to a file the recorder
# (and the evaluator in it) reads, as each more subscriber cost ~0.2 ms of CPU per scan here.
HARNESS_POSE_READERS = 1
RECORDER_FLUSH_S = 60.0
# States of the player's stats file after which playback cannot go on (besides "finished")
ENDED_STATES = (PlayerState.STALLED, PlayerState.STARTUP_TIMEOUT, PlayerState.FAILED)
EVALUATOR_S = 180.0

_RESULT_FILES = (
    layout.TRAJECTORY,
    layout.FINAL_MAP_PGM,
    layout.FINAL_MAP_YAML,
    layout.MAP_GIF,
    layout.FINAL_TRAJECTORY,
    layout.RMSE_TXT,
    layout.OCCUPIED_TXT,
    layout.OCCUPIED_ALL_CELLS_TXT,
    layout.CORNERS_TXT,
    layout.ENCLOSED_TXT,
    layout.METRICS_JSON,
    layout.RESOURCES_JSON,
    layout.RUN_JSON,
)


class _Outcome:
    """First failure wins: later symptoms of the same failure must not overwrite its reason."""

    def __init__(self) -> None:
        self.status: str | None = None
        self.reason: str | None = None

    def fail(self, status: str, reason: str) -> None:
        if self.status is None:
            self.status, self.reason = status, reason

    @property
    def failed(self) -> bool:
        return self.status is not None


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _child_env(spec: RunSpec, logs: Path, token: str) -> dict[str, str]:
    """Discovery kept on this machine (child_env.py), the run's token for escaped processes
    (subreaper.py)."""
    env = child_env(
        os.environ,
        domain_id=spec.domain_id,
        network=spec.network,
        extra=spec.algorithm.env,
        profile_dir=logs,
    )
    env[RUN_TOKEN_ENV] = token
    env[SUPERVISOR_ENV] = supervisor_id()
    env["PYTHONUNBUFFERED"] = "1"
    # `python -m slam_bench.nodes.*` must import this very slam_bench, installed or not.
    import slam_bench

    root = str(Path(slam_bench.__file__).resolve().parents[1])
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join([root, *[p for p in paths if p != root]])
    return env


# Only for the harness's own processes (player, recorder): they do no linear algebra worth a
# thread pool, and OpenBLAS (numpy's) starts one thread a core when numpy is imported, which
# cost each ~0.13 s of CPU (`python -c "import numpy"`: 0.34 against 0.20 s, best of 6, on the
# 2-core test machine). The SLAM's environment is its own, as configured. (Not glibc's
# MALLOC_MMAP_THRESHOLD_ at 1 MB, which returns each freed map-sized array to the system: on
# the large floor it lowered the merged player's peak RSS by ~25 % but cost it +26-45 % CPU
# (the SLAM's own, in the same runs: +8-15 %), an mmap and page faults for every map-sized
# array; recorder.py trims the heap once, before the final evaluation, instead.)
HARNESS_ONLY_ENV = {"OPENBLAS_NUM_THREADS": "1"}


def _laser_pose(spec: RunSpec) -> list[float]:
    """The laser's pose on the base, which the SLAM gets as the laser_pose parameter: as
    prepared, or read from the sequence for a spec built without it."""
    if spec.sequence.laser_pose is not None:
        return [float(v) for v in spec.sequence.laser_pose]
    from slam_bench.datasets.open import open_sequence

    seq = open_sequence(spec.sequence.path, **spec.sequence.reader_options)
    lp = seq.laser_pose
    return [float(lp.x), float(lp.y), float(lp.yaw)]


def _cpu_seconds(pid: int | None) -> float | None:
    import psutil

    try:
        t = psutil.Process(pid).cpu_times()
    except (psutil.Error, ValueError):
        return None
    return float(t.user + t.system)


def input_shortfall(player: PlayerStats, recorder: RecorderState) -> str | None:
    """Why the SLAM's input was not what the player sent, or None: a built-in SLAM reports how
    many scans and odometry messages it received (recorder state `slam_input`); fewer than the
    player published means some were lost on the way (best-effort input, a full socket) or
    dropped from a full queue, and the run's figures would not be the sequence's. None
    without counts (an external SLAM reports none)."""
    got = recorder.get("slam_input")
    if not isinstance(got, dict):
        return None
    short = protocol_input_shortfall(player, got)
    if not short:
        return None
    return (
        f"the SLAM received {shortfall_text(short)} the player sent"
        f" ({got.get('reliability', '?')} input)"
    )


def _node(module: str) -> list[str]:
    return [sys.executable, "-m", f"slam_bench.nodes.{module}"]


def build_commands(spec: RunSpec, run_dir: Path, params_path: Path) -> dict[str, list[str]]:
    """argv of the processes (the SLAM, the harness), in start order."""
    alg, seq, lim = spec.algorithm, spec.sequence, spec.limits
    logs = run_dir / layout.LOGS_DIR
    # The harness nodes need no sim time (they read stamps from the messages): without it they
    # do not subscribe to /clock, which the player publishes once per event.
    topics = [
        "--pose-topic",
        alg.pose_topic,
        "--pose-type",
        alg.pose_type,
        "--map-topic",
        alg.map_topic,
    ]
    # The recorder is the evaluator too (--evaluate): the live metrics use the poses and maps
    # it receives, and it writes metrics.json once its files are flushed.
    evaluation = ["--evaluate", "--params", json.dumps(spec.metric_parameters)]
    if seq.reference:
        evaluation += ["--reference", str(seq.reference)]
    if seq.relations:
        evaluation += ["--relations", str(seq.relations)]
    slam = list(alg.command) + ["--ros-args", "--params-file", str(params_path)]
    for src, dst in alg.remappings.items():
        slam += ["-r", f"{src}:={dst}"]
    player = [
        *_node("harness"),
        "--sequence",
        str(seq.path),
        "--reader-options",
        json.dumps(seq.reader_options),
        "--rate",
        repr(float(spec.rate)),
        "--start-offset",
        repr(float(spec.start_offset_s)),
        *topics,
        "--startup-timeout",
        repr(float(lim.startup_timeout_s)),
        "--stall-timeout-sim",
        repr(float(lim.stall_timeout_sim_s)),
        "--scan-timeout",
        repr(min(10.0, float(lim.stall_timeout_sim_s))),
        "--linger",
        repr(float(lim.final_map_grace_s)),
        "--wait-ready",
        "recorder",
        "--stats-out",
        str(logs / PLAYER_STATS),
    ]
    if spec.duration_s is not None:
        player += ["--duration", repr(float(spec.duration_s))]
    if seq.perturb:  # the player's RNG per run: (seed, iteration)
        player += ["--perturb", json.dumps(seq.perturb, sort_keys=True)]
        player += [
            "--perturb-seed",
            str(int(spec.seed)),
            "--perturb-iteration",
            str(spec.iteration),
        ]
    recorder = [
        "--output-dir",
        str(run_dir),
        *topics,
        "--final-trajectory-topic",
        alg.final_trajectory_topic,
        "--map-budget-bytes",
        str(int(spec.map_budget_bytes)),
        "--max-map-cells",
        str(int(lim.max_map_mb * 1e6)),
        *evaluation,
    ]
    return {"slam": slam, HARNESS: [*player, "--recorder-args", json.dumps(recorder)]}


def _clear_previous(run_dir: Path) -> None:
    """A re-run into the same folder must not leave stale files that look like results."""
    for name in _RESULT_FILES:
        (run_dir / name).unlink(missing_ok=True)
    shutil.rmtree(run_dir / layout.MAPS_DIR, ignore_errors=True)
    for name in (PLAYER_STATS, RECORDER_STATE, RECORDER_PARTIAL_TRAJECTORY):
        (run_dir / layout.LOGS_DIR / name).unlink(missing_ok=True)
    for log in (run_dir / layout.LOGS_DIR).glob("*.std*.log"):  # a process this run may not have
        log.unlink(missing_ok=True)


class _Supervisor:
    """Runs the processes of one run and decides its outcome."""

    def __init__(self, spec: RunSpec, stop_event: threading.Event | None) -> None:
        self.spec = spec
        self.stop_event = stop_event
        self.run_dir = Path(spec.output_dir)
        self.logs = self.run_dir / layout.LOGS_DIR
        self.outcome = _Outcome()
        self.procs: dict[str, ManagedProcess] = {}
        self.samplers: dict[str, Any] = {}
        self.sampled: dict[str, dict] = {}
        self.t0 = time.monotonic()
        self.unix0 = time.time()
        self.timings: dict[str, float | None] = {}
        self.shm_removed: list[str] = []
        self.token = new_token()
        self.escaped: list[int] = []
        self.logs_id: tuple[int, int] | None = None  # the logs folder made at the start
        self._fault_cache: dict[Path, tuple[tuple[int, int, int], Any]] = {}
        # harness CPU when playback started and when it finished: what the scans cost, apart
        # from start-up and the end's writing and metrics
        self.cpu_at_playback: list[dict[str, float | None]] = []

    # --- helpers ------------------------------------------------------------------------
    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def player_stats(self) -> PlayerStats | None:
        return read_record(self.logs / PLAYER_STATS, PlayerStats)

    def recorder_state(self) -> RecorderState | None:
        return read_record(self.logs / RECORDER_STATE, RecorderState)

    def slam_fault(self) -> str | None:
        """The SLAM's first malformed message (core/slam_output.py), as the player (poses) or
        the recorder (maps, final trajectory, input counts) said it: the run's reason. Each
        file is parsed again only once it has changed (this is asked every POLL_S)."""
        for path in (self.logs / PLAYER_STATS, self.logs / RECORDER_STATE):
            try:
                st = os.stat(path)
            except OSError:
                continue
            key = (st.st_mtime_ns, st.st_size, st.st_ino)
            seen = self._fault_cache.get(path)
            if seen is None or seen[0] != key:
                doc = _read_json(path) or {}
                seen = (key, doc.get("slam_fault") if isinstance(doc, dict) else None)
                self._fault_cache[path] = seen
            if seen[1]:
                return str(seen[1])
        return None

    def _check_slam_fault(self) -> bool:
        fault = self.slam_fault()
        if fault:
            self.outcome.fail(layout.STATUS_FAILED, fault)
        return bool(fault)

    def _start(self, name: str, argv: list[str], env: dict[str, str]) -> ManagedProcess:
        proc = ManagedProcess(
            name,
            argv,
            env,
            self.logs,
            cwd=self.run_dir,
            output_limit_bytes=int(self.spec.limits.max_log_mb * 1e6),
        ).start()
        self.procs[name] = proc
        assert proc.pid is not None, "a started process has a pid"
        self.samplers[name] = ProcessTreeSampler(proc.pid, 0.5).start()
        return proc

    def _harness_cpu_now(self) -> dict[str, float | None]:
        """CPU seconds each harness process has used so far (None once it is gone)."""
        return {n: _cpu_seconds(self.procs[n].pid) for n in HARNESS_PROCESSES if n in self.procs}

    def folder_gone(self) -> bool:
        """The run's folder was deleted under it (with the output folder; a folder of that
        name made since is not it): nothing it still writes would be kept, and writing would
        recreate the folder."""
        if self.logs_id is None:
            return False
        try:
            st = os.stat(self.logs)
        except OSError:
            return True
        return (st.st_dev, st.st_ino) != self.logs_id

    def _check_limits(self) -> bool:
        """True (and the outcome set) when the run must end now for an outside reason."""
        if self.stop_event is not None and self.stop_event.is_set():
            self.outcome.fail(layout.STATUS_FAILED, "stopped by the orchestrator")
            return True
        if self.folder_gone():
            self.outcome.fail(layout.STATUS_FAILED, f"the run folder {self.run_dir} was deleted")
            return True
        limit = self.spec.limits.wall_timeout_s
        if self.elapsed() > limit:
            self.outcome.fail(layout.STATUS_TIMEOUT, f"wall-clock limit of {limit:g} s reached")
            return True
        return False

    def _check_crashes(self, names: tuple[str, ...]) -> bool:
        for name in names:
            proc = self.procs.get(name)
            if proc is None:
                continue
            code = proc.poll()
            if code is not None:
                if self._check_slam_fault():  # what made it exit, if the SLAM's message did
                    return True
                who = "the SLAM" if name == "slam" else f"the {name}"
                tail = proc.stderr_tail()
                self.outcome.fail(
                    layout.STATUS_FAILED,
                    f"{who} exited with code {code} during the run" + (f": {tail}" if tail else ""),
                )
                return True
        return False

    # --- phases -------------------------------------------------------------------------
    def start_all(self) -> None:
        spec = self.spec
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.logs.mkdir(parents=True, exist_ok=True)
        st = os.stat(self.logs)
        self.logs_id = (st.st_dev, st.st_ino)
        _clear_previous(self.run_dir)
        # Iterations of a stochastic SLAM (tiny_slam's Monte-Carlo search, an external particle
        # filter) must differ by their random draws, not only by timing; every SLAM gets the
        # seed, and a node that declares no `seed` ignores it (ROS parameters file semantics).
        params: dict[str, Any] = {"laser_pose": _laser_pose(spec), "seed": spec.seed}
        if is_builtin_command(spec.algorithm.command):
            params["wait_for_pose_subscribers"] = HARNESS_POSE_READERS
            # input_reliability stays "reliable": best effort would save the player's DDS a
            # timer restart and a thread wake per message (~10 % of the harness's CPU), but
            # the odometry burst between two scans of a ~1 Hz log overflowed the SLAM's UDP
            # socket on a loaded machine (CI: 4,714 of 4,725 received; input_shortfall said so)
        params.update(spec.algorithm.parameters)
        params_path = write_params_file(self.logs / PARAMS_FILE, params)
        cmds = build_commands(spec, self.run_dir, params_path)
        env = _child_env(spec, self.logs, self.token)
        harness_env = {**env, **HARNESS_ONLY_ENV}
        self._start("slam", cmds["slam"], env)
        self.timings["slam_started_s"] = round(self.elapsed(), 3)
        self._start(HARNESS, cmds[HARNESS], harness_env)

    def wait_playback(self) -> bool:
        """Until the sequence has been played; False when the run failed on the way."""
        lim = self.spec.limits
        started = False
        backstop = lim.startup_timeout_s + 30.0  # the player's own timeout should fire first
        while True:
            if self._check_limits() or self._check_slam_fault():
                return False
            stats = self.player_stats()
            state = stats.get("state") if stats else None
            if not started and state in (PlayerState.PLAYING, PlayerState.FINISHED):
                started = True
                self.timings["playback_started_s"] = round(self.elapsed(), 3)
                self.cpu_at_playback = [self._harness_cpu_now()]
            if state == PlayerState.FINISHED:
                self.timings["playback_finished_s"] = round(self.elapsed(), 3)
                self.cpu_at_playback.append(self._harness_cpu_now())
                return True
            code = self.procs[HARNESS].poll()
            if code is not None:
                return self._player_ended(code, self.player_stats() or {})
            if state in ENDED_STATES:  # final already: the player may still be recording
                return self._player_ended(None, stats or {})
            if self._check_crashes(("slam",)):
                return False
            if not started and self.elapsed() > backstop:
                self.outcome.fail(
                    layout.STATUS_FAILED,
                    f"startup timeout: playback did not start within {backstop:g} s",
                )
                return False
            time.sleep(POLL_S)

    def _player_ended(self, code: int | None, stats: PlayerStats) -> bool:
        """The outcome of a playback that did not finish (code None: the player has said so in
        its stats but is still finishing the recording in its process)."""
        state, why = stats.get("state"), stats.get("reason")
        if stats.get("slam_fault") or self._check_slam_fault():
            self.outcome.fail(layout.STATUS_FAILED, str(stats.get("slam_fault") or why))
            return False
        if code == PlayerExit.OK and state == PlayerState.FINISHED:
            self.timings["playback_finished_s"] = round(self.elapsed(), 3)
            return True
        if state == PlayerState.STARTUP_TIMEOUT or code == PlayerExit.STARTUP:
            self._check_crashes(("slam",))  # a SLAM that died at start says more than a timeout
            self.outcome.fail(
                layout.STATUS_FAILED, f"startup timeout: {why or 'no /scan subscriber'}"
            )
        elif state == PlayerState.STALLED or code == PlayerExit.STALLED:
            self._check_crashes(("slam",))
            self.outcome.fail(layout.STATUS_TIMEOUT, f"stalled: {why or 'no pose or map'}")
        elif code is None:
            self.outcome.fail(layout.STATUS_FAILED, f"the player failed: {why or state}")
        else:
            tail = self.procs[HARNESS].stderr_tail()
            self.outcome.fail(
                layout.STATUS_FAILED,
                f"the player exited with code {code}" + (f": {tail}" if tail else ""),
            )
        return False

    def wait_final_map(self) -> None:
        """Up to final_map_grace_s for a map stamped at or after the last scan played, and for
        the recorder to have every pose the player saw (read from the player's stream: as many
        as the player had flushed when it finished) and, from a built-in SLAM, its input
        counts (else they may come after the stop, and the run goes unchecked)."""
        stats = self.player_stats() or {}
        last = stats.get("last_stamp")
        poses = stats.get("poses_streamed", 0)
        counts = is_builtin_command(self.spec.algorithm.command)  # a built-in reports its input
        # the harness records until it is stopped: an exit now is the recorder failing
        watched = ("slam", HARNESS)
        deadline = time.monotonic() + self.spec.limits.final_map_grace_s
        while time.monotonic() < deadline:
            if self._check_limits() or self._check_slam_fault() or self._check_crashes(watched):
                return
            st = self.recorder_state() or {}
            stamp = st.get("last_map_stamp")
            if (
                (last is None or (stamp is not None and stamp >= last - 1e-6))
                and int(st.get("poses") or 0) >= poses
                and (not counts or self._counts_complete(stats, st))
            ):
                self.timings["final_map_s"] = round(self.elapsed(), 3)
                return
            time.sleep(POLL_S)
        self.timings["final_map_s"] = None  # none arrived: the last map published is used

    @staticmethod
    def _counts_complete(player: PlayerStats, state: RecorderState) -> bool:
        """A built-in's counts are in, and short of nothing: a message still on its way when
        the player finished is counted when it arrives (the SLAM publishes them again)."""
        return isinstance(state.get("slam_input"), dict) and input_shortfall(player, state) is None

    def teardown(self) -> None:
        """The harness (the player, then the recorder's flush and metrics), the SLAM; then
        anything left."""
        quick = self.stop_event is not None and self.stop_event.is_set()
        t = time.monotonic()
        own = {p.pid for p in self.procs.values()}  # reaped by ManagedProcess itself
        others = [pid for pid in carriers(self.token) if pid not in own]
        # the recorder flushes its files, then evaluates them (a quick stop, or no map to
        # evaluate, fails the evaluation fast)
        evaluation = 10.0 if quick else EVALUATOR_S
        recorder = RECORDER_FLUSH_S + evaluation
        waits = {HARNESS: recorder, "slam": 5.0}
        gone = self.folder_gone()  # no flush, no evaluation: their files would recreate it
        for name in (HARNESS, "slam"):
            proc = self.procs.get(name)
            if proc is None:
                continue
            if gone:
                proc.kill_group()
            else:
                proc.stop(int_wait_s=waits[name])
            self._stop_sampler(name)
        for proc in self.procs.values():
            proc.kill_group()
        self.escaped = end_carriers(self.token)  # daemons that left their process group
        reap(others)  # group members orphaned by the teardown came to us (subreaper)
        for proc in self.procs.values():  # nothing writes to their logs any more
            proc.close_logs()
        self.timings["teardown_s"] = round(time.monotonic() - t, 3)
        self.shm_removed = clean_fastdds_shm(self.unix0)

    def _stop_sampler(self, name: str) -> None:
        sampler = self.samplers.pop(name, None)
        if sampler is not None:
            try:
                self.sampled[name] = sampler.stop()
            except Exception:  # a sampler problem must not lose the run's results
                self.sampled[name] = {}

    # --- results ------------------------------------------------------------------------
    def check_outputs(self) -> None:
        """Promote the streamed trajectory if the recorder could not flush; judge the files."""
        traj = self.run_dir / layout.TRAJECTORY
        partial = self.logs / RECORDER_PARTIAL_TRAJECTORY
        if not traj.is_file() and partial.is_file() and partial.stat().st_size > 0:
            shutil.copyfile(partial, traj)
        if self.outcome.failed or self._check_slam_fault():  # a fault in the last moments too
            return
        if not traj.is_file() or traj.stat().st_size == 0:
            alg = self.spec.algorithm
            where = "/tf (map -> odom)" if alg.pose_type == "tf" else alg.pose_topic
            self.outcome.fail(layout.STATUS_FAILED, f"the SLAM published no pose on {where}")
        elif not (self.run_dir / layout.FINAL_MAP_YAML).is_file():
            self.outcome.fail(
                layout.STATUS_FAILED,
                f"the SLAM published no map on {self.spec.algorithm.map_topic}",
            )
        elif not (self.run_dir / layout.METRICS_JSON).is_file():
            # the evaluator runs in the recorder, in the harness process
            ev = self.procs.get(HARNESS)
            tail = ev.stderr_tail(prefix="recorder:") if ev else ""
            self.outcome.fail(
                layout.STATUS_FAILED, "evaluation failed" + (f": {tail}" if tail else "")
            )
        else:
            short = input_shortfall(self.player_stats() or {}, self.recorder_state() or {})
            if short:
                self.outcome.fail(layout.STATUS_FAILED, short)

    def _peak_rss(self, name: str) -> int | None:
        """A process's peak RSS: its sampler's high-water mark, or wait4's exact figure where
        that is larger (a peak in the last half second, which the sampler misses)."""
        proc = self.procs.get(name)
        found = [
            v
            for v in (
                self.sampled.get(name, {}).get("peak_rss_bytes"),
                proc.own_peak_rss_bytes if proc else None,
            )
            if v
        ]
        return max(found) if found else None

    def resources(self) -> Resources:
        stats = self.player_stats() or {}
        rec = self.recorder_state() or {}
        slam = self.procs.get("slam")
        sampled = self.sampled.get("slam", {})
        cpu = [
            v
            for v in (slam.cpu_seconds if slam else None, sampled.get("cpu_seconds"))
            if v is not None
        ]
        harness = {n: self.procs[n].cpu_seconds for n in HARNESS_PROCESSES if n in self.procs}
        harness_total = sum(v for v in harness.values() if v is not None) if harness else None
        slam_cpu = max(cpu) if cpu else None
        lat: dict[str, Any] = dict(stats.get("per_scan_latency_ms") or {})
        return {
            "wall_time_s": round(self.elapsed(), 3),
            "cpu_seconds": slam_cpu,
            "peak_rss_bytes": self._peak_rss("slam"),
            "cpu_percent": sampled.get("cpu_percent", []),
            "per_scan_latency_ms": {
                "median": lat.get("median"),
                "p95": lat.get("p95"),
                "n": lat.get("n", 0),
            },
            "scans_processed": rec.get("poses", 0),
            "sequence_duration_s": stats.get("sequence_duration_s"),
            "real_time_factor": stats.get("real_time_factor"),
            "harness_cpu_seconds": harness_total,
            # beyond layout.py's keys (additive):
            "harness_cpu_by_process": harness,
            "harness_peak_rss_by_process": {
                n: self._peak_rss(n) for n in HARNESS_PROCESSES if n in self.procs
            },
            "harness_cpu_during_playback_by_process": self._playback_cpu(),
            "harness_cpu_fraction_of_slam": (
                round(harness_total / slam_cpu, 4)
                if harness_total is not None and slam_cpu
                else None
            ),
            "scans_published": stats.get("scans_published"),
            "scans_timed_out": stats.get("scans_timed_out"),
            "playback_wall_s": stats.get("playback_wall_s"),
            "rate": self.spec.rate,
        }

    def _playback_cpu(self) -> dict[str, float | None]:
        if len(self.cpu_at_playback) != 2:
            return {}
        a, b = self.cpu_at_playback
        out: dict[str, float | None] = {}
        for n, start in a.items():
            end = b.get(n)
            out[n] = round(end - start, 3) if start is not None and end is not None else None
        return out

    def write_run_json(self, status: str, reason: str | None, resources: Resources) -> None:
        write_run_json(
            self.run_dir,
            self.spec,
            status,
            reason,
            started_unix=self.unix0,
            wall_time_s=resources["wall_time_s"],
            timings=self.timings,
            processes=self.procs,
            player=self.player_stats(),
            recorder=self.recorder_state(),
            shm_files_removed=len(self.shm_removed),
            escaped_processes_killed=len(self.escaped),
        )


def execute_run(spec: RunSpec, stop_event: threading.Event | None = None) -> RunResult:
    """Run one SLAM on one sequence once; every failure is recorded, never raised."""
    become_subreaper()  # orphans of this run's processes stay ours to end and reap
    sup = _Supervisor(spec, stop_event)
    try:
        sup.start_all()
        if sup.wait_playback():
            sup.wait_final_map()
    except SlamBenchError as exc:  # bad input or config (one line, names the file or key)
        sup.outcome.fail(layout.STATUS_FAILED, str(exc))
    except Exception as exc:  # a harness problem: the run is failed, the matrix goes on
        sup.outcome.fail(layout.STATUS_FAILED, f"harness error: {type(exc).__name__}: {exc}")
    finally:
        sup.teardown()
    gone = sup.folder_gone()
    if gone:  # nothing to check or write: the folder must not be recreated
        sup.outcome.fail(layout.STATUS_FAILED, f"the run folder {sup.run_dir} was deleted")
    else:
        sup.check_outputs()
    status = sup.outcome.status or layout.STATUS_OK
    resources = sup.resources()
    if not gone:
        write_json(sup.run_dir / layout.RESOURCES_JSON, resources)
        sup.write_run_json(status, sup.outcome.reason, resources)
    metrics = _read_json(sup.run_dir / layout.METRICS_JSON) or {}
    return RunResult(
        sequence=spec.sequence.name,
        algorithm=spec.algorithm.name,
        iteration=spec.iteration,
        status=status,
        reason=sup.outcome.reason,
        dir=str(sup.run_dir),
        metrics=metrics,
        resources=resources,
        wall_time_s=resources["wall_time_s"],
        exit_codes={n: p.returncode for n, p in sup.procs.items()},
    )
