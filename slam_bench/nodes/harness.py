"""The harness process of a benchmark run: the player and the recorder (the evaluator in it),
composed as nodes of one process on one DDS participant, in every playback mode.

`python -m slam_bench.nodes.harness --recorder-args JSON PLAYER_OPTIONS...`: the player's
options (nodes/player.py) and a JSON list of the recorder's (nodes/recorder.py, checked by its
own parser). What composing them gives over a process each:
- one Python, rclpy and DDS participant start-up and exit per run fewer;
- the poses reach the recorder in memory (pose_intake.PoseInbox): the player receives every
  pose anyway (it answers the lockstep wait with them), and the recorder writes them to its
  partial TUM file as they come, so a killed run keeps what was recorded;
- maps and the other topics between the two are delivered inside the process.
The player runs in the main thread; the recorder's node spins in a thread of its own
(lifecycle.BackgroundSpin), so storing a map or a state file never holds up the player's
handling of an answer, nor (at a rate) a timed send beyond what the GIL shares. The process
records until SIGINT/SIGTERM, finishes the recording once the player has stopped, then
evaluates; the exit code is the player's (5: the recorder failed: it could not start or write
its files), else the evaluation's (1: it failed).
"""

from __future__ import annotations

import argparse
import json
import sys

import rclpy.utilities

from slam_bench.errors import SlamBenchError
from slam_bench.nodes import lifecycle, recorder
from slam_bench.nodes.player import (
    Playback,
    PlayerNode,
    build_parser,
    open_checked,
    play,
)
from slam_bench.nodes.pose_intake import PoseInbox
from slam_bench.protocol import PlayerExit, PlayerState


def parse_args(argv: list[str]) -> tuple[argparse.Namespace, argparse.Namespace]:
    """(the player's options, the recorder's), each checked by its own parser."""
    parser = build_parser()
    parser.prog = "harness"
    parser.add_argument(
        "--recorder-args",
        required=True,
        help="JSON list of the recorder's options (nodes/recorder.py)",
    )
    args = parser.parse_args(argv)
    try:
        rec_argv = json.loads(args.recorder_args)
    except ValueError as exc:
        raise SlamBenchError(f"--recorder-args is not valid JSON: {exc}") from None
    if not isinstance(rec_argv, list) or not all(isinstance(a, str) for a in rec_argv):
        raise SlamBenchError("--recorder-args must be a JSON list of strings")
    try:
        return args, recorder.parse_args(rec_argv)
    except (ValueError, SlamBenchError) as exc:
        raise SlamBenchError(f"--recorder-args: {exc}") from None
    except SystemExit:  # argparse has said what is wrong on stderr
        raise SlamBenchError("--recorder-args: not the recorder's options") from None


class _RecorderThread:
    """The recorder's node and the thread that spins it."""

    def __init__(self, args: argparse.Namespace, inbox: PoseInbox, stop: lifecycle.StopFlag):
        self.recording = recorder.Recording(args, inbox)
        # a recorder that fails stops the playback: what is played unrecorded measures nothing
        self.spin = lifecycle.BackgroundSpin(self.recording.node, "recorder", on_error=stop.set)

    def failed_while_playing(self) -> BaseException | None:
        """The error that stopped the recorder's thread, if any."""
        return self.spin.error

    def finish(self) -> None:
        """The player has stopped and handed its last pose: the recorder's end, here."""
        error = self.spin.close()
        if error is not None:
            self.recording.fail(error)
        self.recording.finish()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        args, recorder_args = parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    except SlamBenchError as exc:
        print(f"harness: error: {exc}", file=sys.stderr)
        return PlayerExit.INPUT
    seq = open_checked(args, "harness")
    if seq is None:
        return PlayerExit.INPUT
    stop = lifecycle.init_ros(argv)
    inbox = PoseInbox()
    node = PlayerNode(args, inbox)
    playback = Playback(node, args, stop)
    rec: _RecorderThread | None = None
    code: int = PlayerExit.OK
    try:
        try:
            rec = _RecorderThread(recorder_args, inbox, stop)
        except (SlamBenchError, OSError) as exc:  # an unreadable --reference, a folder
            playback.state, playback.reason = PlayerState.FAILED, f"recorder: {exc}"
            playback.finish()
            print(f"recorder: error: {exc}", file=sys.stderr)
            return PlayerExit.RECORDER  # (the finally below still shuts down)
        code = play(playback, seq)
        failed = rec.failed_while_playing()
        if failed is not None:
            playback.state, playback.reason = PlayerState.FAILED, f"recorder: {failed}"
            playback.finish()
            code = PlayerExit.RECORDER
        if code == PlayerExit.OK and playback.state == PlayerState.FINISHED:
            playback.linger(until_stopped=True)  # the recorder records until the signal
    except SlamBenchError as exc:
        code = playback.fail_input(exc)
    finally:
        stop.set()
        try:
            node.close_stream()  # before the recorder's end: it takes every pose handed
            if rec is not None:
                rec.finish()
        finally:
            node.spinner.shutdown(timeout_sec=0.5)
            if rec is not None:
                rec.spin.close()  # (done already, unless close_stream failed)
                rec.recording.node.destroy_node()
            lifecycle.shutdown(node)
    assert rec is not None  # (a recorder that could not start has returned above)
    done = rec.recording
    evaluated = PlayerExit.RECORDER if done.error is not None else done.evaluate()
    return code if code != PlayerExit.OK else evaluated


if __name__ == "__main__":
    sys.exit(main())
