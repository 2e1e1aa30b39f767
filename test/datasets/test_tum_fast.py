"""read_tum's whole-file path gives exactly what the line-by-line path gives (same floats, bit
for bit, same order), and every file it does not take goes the line-by-line way unchanged."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slam_bench.core.geometry import yaw_to_quaternion
from slam_bench.datasets import tum
from slam_bench.errors import InputError


def _same(a: tum.Trajectory, b: tum.Trajectory) -> None:
    for name in ("stamps", "xy", "yaw"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.tobytes() == y.tobytes(), name  # -0.0 != 0.0 too


def _random_lines(rng: np.random.Generator, n: int) -> list[str]:
    """TUM lines in the spellings tools write: repr, %.17g, %.6f, %e, signed zeros, tabs."""
    t = 1_600_000_000 + np.cumsum(rng.uniform(0.001, 0.2, n))
    xy = rng.normal(0.0, 10.0 ** rng.integers(-3, 4, (n, 2)), (n, 2))
    yaw = rng.uniform(-np.pi, np.pi, n)
    qz, qw = yaw_to_quaternion(yaw)
    fmts = ("{!r}", "{:.17g}", "{:.6f}", "{:e}", "{:.3E}", "{:+.9f}")
    lines = []
    for i in range(n):
        f = [rng.choice(fmts).format(float(v)) for v in (xy[i, 0], xy[i, 1], qz[i], qw[i])]
        z = rng.choice(["0", "-0", "0.0", "-0.0e+00", "1.5"])
        qx = rng.choice(["0", "-0.0", "1e-9"])
        sep = rng.choice([" ", "\t", "  ", " \t "])
        fields = [f"{t[i]:.9f}", f[0], f[1], z, qx, "0", f[2], f[3]]
        lines.append(rng.choice(["", " "]) + sep.join(fields) + rng.choice(["", " ", "\t"]))
        if rng.random() < 0.05:
            lines.append(rng.choice(["", "   ", "\t"]))  # blank lines are skipped
    return lines


@pytest.mark.parametrize("seed", range(6))
def test_plain_files_read_the_same_both_ways(tmp_path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    path = tmp_path / "t.tum"
    lines = _random_lines(rng, int(rng.integers(1, 400)))
    path.write_text("\n".join(lines) + rng.choice(["\n", ""]), encoding="utf-8")
    fast = tum._read_plain(path)
    assert fast is not None, "a plain file takes the whole-file path"
    _same(fast, tum._read_lines(path))
    _same(tum.read_tum(path), fast)


def test_written_files_round_trip_through_the_fast_path(tmp_path: Path) -> None:
    rng = np.random.default_rng(9)
    n = 2000
    traj = tum.Trajectory(
        np.cumsum(rng.uniform(0.01, 0.1, n)),
        rng.normal(0, 50, (n, 2)),
        rng.uniform(-np.pi, np.pi, n),
    )
    tum.write_tum(tmp_path / "w.tum", traj)
    fast = tum._read_plain(tmp_path / "w.tum")
    assert fast is not None
    _same(fast, tum._read_lines(tmp_path / "w.tum"))
    assert np.array_equal(fast.xy, traj.xy)


@pytest.mark.parametrize(
    "text",
    [
        "1 0 0 0 0 0 0 1\n# half way\n2 1 0 0 0 0 0 1\n",  # a comment after a pose
        "# t x y z qx qy qz qw\n1 0 0 0 0 0 0 1\n2 nan 0 0 0 0 0 1\n",  # a header, then bad
        "1,0,0,0,0,0,0,1\n2,1,0,0,0,0,0,1\n",  # commas
        "1 0 0 0 0 0 0 1\r\n2 1 0 0 0 0 0 1\r\n",  # CRLF
        "1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1\n",  # a pose written twice
        "1 0 0 0 0 0 0 1\n1 5 0 0 0 0 0 1\n",  # one stamp, two poses
        "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0\n",  # 7 fields
        "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 1 3\n",  # 9 fields
        "1 0 0 0 0 0 0 1 9\n2 1 0 0 0 0 0 1 3\n",  # 9 fields everywhere
        "1 0 0 0 0 0 0 1\n2 nan 0 0 0 0 0 1\n",  # not finite
        "1 0 0 0 0 0 0 1\n2 1e999 0 0 0 0 0 1\n",  # overflows to inf
        "1 0 0 0 0 0 0 1\n2 1 0 0 0 0 0 0\n",  # zero quaternion
        "1 0 0 0 0 0 0 1\n2 1.2.3 0 0 0 0 0 1\n",  # malformed number
        "1 0 0 0 0 0 0 1\n2 1_0 0 0 0 0 0 1\n",  # float() reads 1_0, loadtxt does not
        "1 0 0 0 0 0 0 1\n2 - 0 0 0 0 0 1\n",
        "\n\n  \n",  # no pose
        "",
    ],
)
def test_other_files_go_line_by_line(tmp_path: Path, text: str) -> None:
    path = tmp_path / "odd.tum"
    path.write_text(text, encoding="utf-8")
    assert tum._read_plain(path) is None
    try:
        expected = tum._read_lines(path)
    except InputError as exc:
        with pytest.raises(InputError) as got:
            tum.read_tum(path)
        assert str(got.value) == str(exc)
    else:
        _same(tum.read_tum(path), expected)


@pytest.mark.parametrize(
    "header",
    [
        "# t x y z qx qy qz qw\n",
        "\n  # ground truth: base_link in map\n\n#another\n",
        "#no newline before the data\n",
    ],
)
def test_a_leading_header_keeps_the_whole_file_path(tmp_path: Path, header: str) -> None:
    """Comment lines before the first pose (the synthetic ground truth has one) are skipped as
    the line path skips them, and the rest is read whole."""
    path = tmp_path / "h.tum"
    lines = _random_lines(np.random.default_rng(len(header)), 300)
    path.write_text(header + "\n".join(lines) + "\n", encoding="utf-8")
    fast = tum._read_plain(path)
    assert fast is not None
    _same(fast, tum._read_lines(path))


def test_not_utf8_and_missing_files_report_as_before(tmp_path: Path) -> None:
    path = tmp_path / "bin.tum"
    path.write_bytes(b"1 0 0 0 0 0 0 1\n\xff\xfe\n")
    with pytest.raises(InputError, match="not a text TUM file"):
        tum.read_tum(path)
    with pytest.raises(InputError, match="TUM file"):
        tum.read_tum(tmp_path / "missing.tum")


@pytest.mark.parametrize("header", ["", "# t x y z qx qy qz qw\n"])
def test_a_utf8_bom_is_read_as_text(tmp_path: Path, header: str) -> None:
    """Editors on Windows start UTF-8 files with a byte-order mark: it is not a field, both
    paths read the file as without it (a relations file too, through the same line parser)."""
    lines = _random_lines(np.random.default_rng(7), 50)
    plain, bom = tmp_path / "plain.tum", tmp_path / "bom.tum"
    plain.write_text(header + "\n".join(lines) + "\n", encoding="utf-8")
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    _same(tum.read_tum(bom), tum.read_tum(plain))
    _same(tum._read_lines(bom), tum.read_tum(plain))
    assert tum._read_plain(bom) is not None  # and the whole-file path still takes it
