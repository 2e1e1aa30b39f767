"""Which odometry a scan is processed with: the rule the built-in SLAM node applies live and
every offline replay of a core (benchmarks, tests) applies to the log, so both give the same
poses.

Scans and odometry are two streams. A scan stamped t takes the odometry interpolated at t from
the two samples around it, found next to the scan in log order (OdomBuffer), so a log whose
stamps go back (intel-raw-part) pairs each scan with its own part of the log, not with a
neighbour by stamp from elsewhere. A scan whose odometry has not come yet waits for it.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Iterable, Iterator

from slam_bench.core.types import LaserScan, OdomSample, Pose2D

ODOM_BUFFER = 4000  # samples kept for interpolation (40 s of 100 Hz odometry)
MAX_PENDING_SCANS = 200  # scans waiting for odometry before the oldest goes without


class OdomBuffer:
    """Odometry samples in arrival order (the log order: one reliable, in-order topic) and the
    odometry of each scan, found by a cursor that moves forward scan by scan.

    A scan stamped t is paired with the first odometry after the previous scan's that either has
    stamp t exactly or brackets t (s[i-1] <= t < s[i]: linear interpolation); a scan stamped
    before odometry that only goes forward from there (a late scan) by stamp. With monotonic
    stamps that is the usual interpolation at the scan stamp; where the log's stamps go back
    (intel-raw-part), it is the odometry next to the scan in log order, not a neighbour by stamp
    from another part of the log. The answer depends only on the samples up to the pair found,
    which arrive in order, so it does not depend on when the later samples arrive: a scan that
    comes before its odometry (another topic, no order between them) waits for it.
    """

    def __init__(self, capacity: int = ODOM_BUFFER) -> None:
        self.capacity = capacity
        self.stamps: list[float] = []
        self.poses: list[Pose2D] = []
        self.base = 0  # global index of stamps[0] (older samples were dropped)
        self.cursor = -1  # global index of the sample the last paired scan starts at

    def add(self, stamp: float, pose: Pose2D) -> None:
        self.stamps.append(stamp)
        self.poses.append(pose)
        if len(self.stamps) > self.capacity:
            # Drop what is before the cursor (kept: the cursor's sample, a lower bound); a
            # buffer that is all ahead of the cursor still may not grow without bound.
            keep_from = max(self.cursor - self.base, 0)
            drop = min(keep_from, len(self.stamps) - self.capacity)
            if len(self.stamps) - drop > 4 * self.capacity:
                drop = len(self.stamps) - 4 * self.capacity
            if drop > 0:
                del self.stamps[:drop]
                del self.poses[:drop]
                self.base += drop

    def pair(self, t: float) -> Pose2D | None:
        """The odometry of the next scan (stamp t), moving the cursor; None while the odometry
        that pairs with it has not arrived yet."""
        c = self.cursor - self.base  # local index of the cursor (may be < 0: dropped or none)
        if 0 <= c < len(self.stamps) and self.stamps[c] == t:
            return self.poses[c]  # same odometry as the previous scan (same stamp)
        for i in range(max(c + 1, 0), len(self.stamps)):
            s = self.stamps[i]
            if s == t:
                self.cursor = self.base + i
                return self.poses[i]
            if i == c + 1 and c >= 0 and t < self.stamps[c] <= s:
                # The scan's stamp is before odometry that goes on forward: a late scan, not a
                # step back of the whole log. Interpolate by stamp, as without steps back.
                return self.at(t)
            if i == 0 and self.cursor < 0 and self.base == 0:
                if t < s:  # before the first odometry sample: hold it, cursor stays
                    return self.poses[0]
                continue
            if i >= 1 and i - 1 >= c and self.stamps[i - 1] <= t < s:
                self.cursor = self.base + i - 1
                return _interpolate(self.stamps[i - 1], self.poses[i - 1], s, self.poses[i], t)
        return None

    def at(self, t: float) -> Pose2D | None:
        """Fallback when no pair will come (odometry ended or stopped, or a scan stamped before
        the odometry already passed): interpolation over the samples sorted by stamp (stable:
        log order among equal stamps), clamped to the ends. The cursor does not move."""
        if not self.stamps:
            return None
        order = sorted(range(len(self.stamps)), key=self.stamps.__getitem__)
        stamps = [self.stamps[k] for k in order]
        i = bisect.bisect_left(stamps, t)
        if i <= 0:
            return self.poses[order[0]]
        if i >= len(stamps):
            return self.poses[order[-1]]
        return _interpolate(
            stamps[i - 1], self.poses[order[i - 1]], stamps[i], self.poses[order[i]], t
        )


def _interpolate(t0: float, a: Pose2D, t1: float, b: Pose2D, t: float) -> Pose2D:
    """Linear interpolation between two poses (yaw along the short arc)."""
    if t1 <= t0:
        return b
    if t == t0:
        return a
    if t == t1:
        return b
    f = (t - t0) / (t1 - t0)
    dyaw = math.atan2(math.sin(b.yaw - a.yaw), math.cos(b.yaw - a.yaw))
    yaw = a.yaw + f * dyaw
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return Pose2D(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), yaw)


def pair_in_log_order(
    events: Iterable[LaserScan | OdomSample],
) -> Iterator[tuple[LaserScan, Pose2D | None]]:
    """Each scan of a log with its odometry, as the node pairs them when the messages arrive in
    log order: a scan waits for the odometry after it (at most MAX_PENDING_SCANS scans), and
    scans still waiting when the log ends take what there is. None where a log has no
    odometry before a scan."""
    odom = OdomBuffer()
    pending: deque[LaserScan] = deque()
    for ev in events:
        if isinstance(ev, OdomSample):
            odom.add(ev.stamp, Pose2D(ev.x, ev.y, ev.yaw))
        else:
            pending.append(ev)
            if len(pending) > MAX_PENDING_SCANS:
                head = pending.popleft()
                yield head, odom.pair(head.stamp) or odom.at(head.stamp)
        while pending:
            paired = odom.pair(pending[0].stamp)
            if paired is None:
                break
            yield pending.popleft(), paired
    for scan in pending:
        yield scan, odom.pair(scan.stamp) or odom.at(scan.stamp)
