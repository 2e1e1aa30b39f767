"""A CARMEN log whose stamps go back in log order (like intel-raw-part), for the tests of
log-order replay: ODOM + FLASER pairs simulated in the room of room_scans.py."""

from __future__ import annotations

import math
from pathlib import Path

from room_scans import simulate

N_SCANS = 150


def stamps() -> list[float]:
    """10 Hz with steps back in time: some to between the two previous stamps, some further."""
    out = []
    for k in range(N_SCANS):
        t = 1000.0 + 0.1 * k
        if k % 7 == 3:
            t -= 0.16  # 0.06 s before the previous scan, after the one before it
        elif k % 11 == 6:
            t -= 0.27  # before the two previous scans
        out.append(round(t, 6))
    return out


def write_clf(path: Path) -> Path:
    """ODOM + FLASER pairs (same stamp, same raw odometry) in log order; odometry smooth in log
    order, drifting from the true path the scans are simulated from."""
    lines = []
    for k, t in enumerate(stamps()):
        x, y = -2.5 + 0.027 * k, -0.3 + 0.4 * math.sin(k / 25.0)
        yaw = 0.3 * math.sin(k / 40.0)
        ox, oy, oyaw = 1.04 * x, y + 0.002 * k, yaw + 0.0015 * k
        scan = simulate((x, y, yaw), n_beams=181, fov=math.pi, noise=0.01, seed=k)
        ranges = " ".join(f"{r:.3f}" for r in scan.ranges)
        pose = f"{ox:.6f} {oy:.6f} {oyaw:.6f}"
        lines.append(f"ODOM {pose} 0 0 0 {t:.6f} nohost {t:.6f}")
        lines.append(f"FLASER 181 {ranges} {pose} {pose} {t:.6f} nohost {t:.6f}")
    path.write_text("\n".join(lines) + "\n")
    return path
