"""Follow a TUM trajectory file another process is appending to (the player's pose stream).

In a benchmark run the recorder (which hosts the evaluator's live metrics) reads the SLAM's
poses this way rather than subscribing to the pose output itself: the player receives every
pose anyway, and each more subscriber of a topic costs ~0.2 ms of CPU per message in rclpy +
Fast DDS here, once per scan.
"""

from __future__ import annotations

from pathlib import Path

from slam_bench.core.pose_log import PoseLog
from slam_bench.datasets.tum import parse_tum_line


class TumTail:
    """New complete lines of a growing TUM file, parsed into `poses`."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.offset = 0
        self.poses = PoseLog()

    def poll(self) -> int:
        """Read what was appended since the last call; returns the number of new poses.
        A line still being written (no newline yet) is left for the next call."""
        try:
            with open(self.path, "rb") as fh:
                fh.seek(self.offset)
                chunk = fh.read()
        except FileNotFoundError:
            return 0
        end = chunk.rfind(b"\n") + 1
        self.offset += end
        before = len(self.poses)
        for line in chunk[:end].decode("utf-8", "replace").splitlines():
            pose = parse_tum_line(line)
            if pose is None:
                continue
            self.poses.append(*pose)
        return len(self.poses) - before
