"""read_tum's path for large plain files (pandas' C reader) reads every number as float() does,
bit for bit (random doubles in repr, fixed and exponent spellings, 19-digit stamps, numbers a
hair off a halfway point between two doubles, more than 19 digits), gives way to the other
paths on anything else, and gives the same trajectory as the line-by-line reader."""

from __future__ import annotations

import math
import random
import struct
import sys
from decimal import Decimal, getcontext
from pathlib import Path

import numpy as np
import pytest
from test_tum_fast import _random_lines, _same

from slam_bench.datasets import tum


def _random_double(rng: random.Random) -> float:
    while True:
        x = struct.unpack("<d", struct.pack("<Q", rng.getrandbits(64)))[0]
        if math.isfinite(x):
            return float(x)


def _spellings(seed: int, n: int) -> list[str]:
    rng = random.Random(seed)
    getcontext().prec = 60
    out: list[str] = []
    for _ in range(n):
        kind = rng.randrange(7)
        if kind == 0:
            out.append(repr(_random_double(rng)))
        elif kind == 1:
            out.append(f"{1.7e9 + rng.random() * 1e6:.9f}")
        elif kind == 2:
            out.append(f"{rng.uniform(-1e5, 1e5):.{rng.randint(1, 19)}g}")
        elif kind == 3:
            value = rng.uniform(-1, 1) * 10.0 ** rng.randint(-330, 308)
            out.append(f"{value:.{rng.randint(0, 18)}e}")
        elif kind == 4:  # a decimal within 1e-17 relative of a halfway point
            x = abs(_random_double(rng)) or 1.0
            mid = (Decimal(x) + Decimal(math.nextafter(x, math.inf))) / 2
            out.append(f"{mid:.{rng.randint(15, 18)}E}")
        elif kind == 5:
            out.append(str(rng.randint(0, 10 ** rng.randint(1, 25))))
        else:
            out.append(
                rng.choice(
                    [
                        "0",
                        "-0",
                        "-0.0",
                        "1.",
                        ".5",
                        "+1",
                        "00012.500",
                        "1e-400",
                        "9007199254740993",
                        "18014398509481985",
                        "-1E+22",
                        "0.000000000000000000000000001234",
                        "4.9e-324",
                    ]
                )
            )
    return out


@pytest.mark.parametrize("seed", range(3))
def test_numbers_are_float_bit_for_bit(seed: int) -> None:
    words = _spellings(seed, 12_000)
    text = "\n".join(" ".join(words[i : i + 4]) for i in range(0, len(words), 4)).encode()
    got = tum._parse_big(text)
    assert got is not None
    want = np.array([float(w) for w in words]).reshape(-1, 4)
    assert got.shape == want.shape
    bad = np.flatnonzero(got.reshape(-1).view(np.uint64) != want.reshape(-1).view(np.uint64))
    assert bad.size == 0, [words[i] for i in bad[:5]]


@pytest.mark.parametrize(
    "text",
    [
        b"1 2\n3\n",
        b"1 2 3\n",
        b"1 2\n3 4 5\n",
        b"1 x\n",
        b"1 2e\n",
        b"1 -\n",
        b"1 1.2.3\n",
        b"1 2\r\n",
        b"1,2\n",
        b"1 nan\n",
        b"1 +-2\n",
        b"1 2e5.5\n",
    ],
)
def test_other_text_is_refused_or_not_finite(text: bytes, tmp_path: Path) -> None:
    """Text that is not plain bytes never reaches the whole-file path (_read_plain gives it to
    the line reader); plain text gives None, or rows that _read_plain refuses (another column
    count, NaN where a field is missing or not a number)."""
    if text.translate(None, tum._PLAIN_BYTES):
        path = tmp_path / "odd.tum"
        path.write_bytes(text)
        assert tum._read_plain(path) is None
        return
    got = tum._parse_big(text)
    assert got is None or got.shape[1] != 2 or not np.isfinite(got).all()


def test_blank_lines_and_spacing_are_skipped_as_loadtxt_does() -> None:
    got = tum._parse_big(b"\n 1\t 2 \n\n   \n3 4")
    assert got is not None and got.tolist() == [[1.0, 2.0], [3.0, 4.0]]


@pytest.mark.parametrize("seed", range(2))
@pytest.mark.parametrize("pandas", [True, False])
def test_large_files_read_the_same_as_line_by_line(
    tmp_path: Path, seed: int, pandas: bool, monkeypatch
) -> None:
    rng = np.random.default_rng(100 + seed)
    path = tmp_path / "big.tum"
    lines = _random_lines(rng, 3500)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert path.stat().st_size >= tum.FAST_PARSE_MIN_BYTES  # pandas may read it
    monkeypatch.setattr(tum, "_use_pandas", lambda size: pandas)  # both whole-file parsers
    fast = tum._read_plain(path)
    assert fast is not None
    _same(fast, tum._read_lines(path))


def test_large_written_file_round_trips(tmp_path: Path) -> None:
    rng = np.random.default_rng(11)
    n = 5000
    traj = tum.Trajectory(
        1.7e9 + np.cumsum(rng.uniform(0.01, 0.1, n)),
        rng.normal(0, 50, (n, 2)),
        rng.uniform(-np.pi, np.pi, n),
    )
    tum.write_tum(tmp_path / "w.tum", traj)
    assert (tmp_path / "w.tum").stat().st_size >= tum.FAST_PARSE_MIN_BYTES
    back = tum.read_tum(tmp_path / "w.tum")
    assert np.array_equal(back.xy, traj.xy)
    _same(back, tum._read_lines(tmp_path / "w.tum"))


def test_pandas_parses_only_once_its_import_pays(monkeypatch) -> None:
    """A fresh process (no pandas yet) reads files below PANDAS_PAYS_BYTES with loadtxt; past
    that many bytes parsed, or with pandas already imported, large files go to pandas."""
    monkeypatch.delitem(sys.modules, "pandas", raising=False)
    monkeypatch.setattr(tum, "_parsed_bytes", 0)
    big = tum.FAST_PARSE_MIN_BYTES
    assert not tum._use_pandas(big)  # a run's final evaluation: estimate ...
    assert not tum._use_pandas(2 * big)  # ... and reference
    assert not tum._use_pandas(big - 1)
    assert tum._use_pandas(tum.PANDAS_PAYS_BYTES)  # the import pays from here on
    monkeypatch.setattr(tum, "_parsed_bytes", 0)
    assert not tum._use_pandas(big - 1)  # small files never
    monkeypatch.setitem(sys.modules, "pandas", object())
    assert tum._use_pandas(big)  # already imported: free
