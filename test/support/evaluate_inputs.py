"""The evaluator's inputs on disk, for the tests of evaluate_files and of `slam-bench evaluate`:
a map_server map of two rooms, a reference (a square loop), an estimate shifted by (0.3, 0.4)
and relations."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_map(folder: Path, image: np.ndarray, name: str = "map") -> Path:
    """A map_server PGM + YAML pair (P5, top row = highest y)."""
    h, w = image.shape
    (folder / f"{name}.pgm").write_bytes(
        b"P5\n%d %d\n255\n" % (w, h) + image.astype(np.uint8).tobytes()
    )
    (folder / f"{name}.yaml").write_text(
        f"image: {name}.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.5, -1.5, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return folder / f"{name}.yaml"


def two_rooms() -> np.ndarray:
    """60 x 60: unknown outside, two free rooms with 1-cell walls and a doorway."""
    img = np.full((60, 60), 205, np.uint8)
    img[10:50, 10:50] = 0
    img[11:49, 11:49] = 254
    img[11:49, 30] = 0
    img[28:32, 30] = 254
    return img


def write_tum(path: Path, stamps, xy, yaw) -> Path:
    lines = [
        f"{t:.6f} {float(x)!r} {float(y)!r} 0 0 0 {float(np.sin(a / 2))!r} {float(np.cos(a / 2))!r}"
        for t, (x, y), a in zip(stamps, xy, yaw)
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_inputs(tmp_path: Path) -> dict[str, Path]:
    """A map, a reference (a square loop), an estimate shifted by (0.3, 0.4) and relations."""
    n = 80
    s = np.linspace(0, 4, n, endpoint=False)
    side = np.floor(s).astype(int)
    u = s - side
    corners = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    xy = corners[side] + u[:, None] * (corners[side + 1] - corners[side])
    yaw = np.array([0, np.pi / 2, np.pi, -np.pi / 2])[side]
    stamps = 1000.0 + 0.1 * np.arange(n)
    ref = write_tum(tmp_path / "ref.tum", stamps, xy, yaw)
    est = write_tum(tmp_path / "est.tum", stamps, xy + [0.3, 0.4], yaw)
    rel_lines = []
    for i, j in [(0, 10), (5, 40), (30, 79)]:
        c, sn = np.cos(yaw[i]), np.sin(yaw[i])
        d = xy[j] - xy[i]
        rel = (c * d[0] + sn * d[1], -sn * d[0] + c * d[1], yaw[j] - yaw[i])
        rel_lines.append(
            f"{stamps[i]:.6f} {stamps[j]:.6f} {float(rel[0])!r} {float(rel[1])!r}"
            f" 0 0 0 {float(rel[2])!r}"
        )
    rel_lines.append(f"{stamps[0]:.6f} 5000.0 0 0 0 0 0 0")  # an endpoint after the estimate
    rels = tmp_path / "relations.txt"
    rels.write_text("\n".join(rel_lines) + "\n")
    return {"map": write_map(tmp_path, two_rooms()), "ref": ref, "est": est, "rels": rels}
