"""Whole-file parse of whitespace-separated decimal numbers in numba, correctly rounded.

Why: numpy.loadtxt and float() use a correctly rounded conversion (David Gay's strtod) whose
slow path, a big-integer comparison, is taken by every number of 16 or more significant
digits, which is what TUM files hold (stamps with 9 decimals, positions in repr's 17 digits):
about 0.5 us a number, 0.45 s for a 100,000-pose file. Here each number is read as a 64-bit
decimal mantissa w (at most 19 significant digits) and a power of ten q, then converted:
- w <= 2**53 and |q| <= 22: Clinger's fast path, float(w) * 10**q or / 10**-q, both operands
  exact, so one IEEE rounding: correctly rounded;
- otherwise the Eisel-Lemire algorithm (Lemire, "Number Parsing at a Gigabyte per Second",
  2021): w times a 128-bit approximation of 5**q, which gives the correctly rounded double or
  says it cannot decide. It is asked to decide only well away from a halfway point between two
  doubles (stricter than the paper's test); every number it leaves, and every number of more
  than 19 significant digits, is handed back and read with float() by the caller.
So the floats are float()'s, bit for bit (test/test_fast_numbers.py checks it against float()
on random and near-halfway spellings). Any byte or layout outside the plain grammar (sign,
digits, one point, exponent; spaces/tabs between fields, newlines between rows) makes the
parse give up, and the caller takes its other path.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_UNDECIDED = 1 << 16  # numbers left to float(); beyond it the text is not the usual kind
SMALLEST_Q = -342
LARGEST_Q = 308


def _power_table() -> tuple[np.ndarray, np.ndarray]:
    """(high, low) 64-bit words of 5**q normalised into [2**127, 2**128), q in SMALLEST_Q ..
    LARGEST_Q: truncated for q >= 0, floor(2**b / 5**-q) + 1 for q < 0 (the paper's table)."""
    hi = np.zeros(LARGEST_Q - SMALLEST_Q + 1, dtype=np.uint64)
    lo = np.zeros_like(hi)
    mask = (1 << 64) - 1
    for i, q in enumerate(range(SMALLEST_Q, LARGEST_Q + 1)):
        if q < 0:
            p5 = 5 ** -q
            z = p5.bit_length()  # smallest z with 2**z >= p5 (p5 is no power of two)
            b = z + 127 if q >= -27 else 2 * z + 128
            c = (1 << b) // p5 + 1
            while c >= 1 << 128:
                c >>= 1
        else:
            c = 5 ** q
            if c.bit_length() < 128:
                c <<= 128 - c.bit_length()
            else:
                c >>= c.bit_length() - 128
        hi[i], lo[i] = c >> 64, c & mask
    return hi, lo


_T_HI, _T_LO = _power_table()
_EXACT_TENS = np.array([10.0 ** k for k in range(23)])  # exact doubles 1e0 .. 1e22


@njit(cache=True, nogil=True)
def _mul128(a: np.uint64, b: np.uint64) -> tuple[np.uint64, np.uint64]:
    """(high, low) 64-bit words of the 128-bit product a * b."""
    m32 = np.uint64(0xFFFFFFFF)
    s32 = np.uint64(32)
    a_lo, a_hi = a & m32, a >> s32
    b_lo, b_hi = b & m32, b >> s32
    p0 = a_lo * b_lo
    p1 = a_lo * b_hi
    p2 = a_hi * b_lo
    p3 = a_hi * b_hi
    mid = (p0 >> s32) + (p1 & m32) + (p2 & m32)
    low = (p0 & m32) | (mid << s32)
    high = p3 + (p1 >> s32) + (p2 >> s32) + (mid >> s32)
    return high, low


@njit(cache=True, nogil=True)
def _to_double(w: np.uint64, q: int, negative: bool, t_hi: np.ndarray, t_lo: np.ndarray,
               tens: np.ndarray) -> tuple[float, bool]:
    """(w * 10**q as the correctly rounded double, True) or (0, False): undecided here."""
    if w == np.uint64(0):
        return (-0.0 if negative else 0.0), True
    if q < SMALLEST_Q or q > LARGEST_Q:
        return 0.0, False
    if -22 <= q <= 22 and w <= np.uint64(9007199254740992):  # Clinger: exact operands
        d = float(w)
        d = d * tens[q] if q >= 0 else d / tens[-q]
        return (-d if negative else d), True
    lz = 0
    for step in (32, 16, 8, 4, 2, 1):  # leading zeros by halves
        if (w >> np.uint64(64 - step)) == np.uint64(0):
            w = w << np.uint64(step)
            lz += step
    idx = q - SMALLEST_Q
    upper, lower = _mul128(w, t_hi[idx])
    if (upper & np.uint64(0x1FF)) == np.uint64(0x1FF) and lower + w < lower:
        mid2, _low2 = _mul128(w, t_lo[idx])
        middle = lower + mid2
        if middle < lower:
            upper = upper + np.uint64(1)
        lower = middle
        if (middle + np.uint64(1) == np.uint64(0)
                and (upper & np.uint64(0x1FF)) == np.uint64(0x1FF)):
            return 0.0, False
    upperbit = int(upper >> np.uint64(63))
    shift = upperbit + 9
    mantissa = upper >> np.uint64(shift)
    lz += 1 - upperbit
    # Stricter than the paper: undecided whenever the product is within its error of a
    # halfway point between two doubles, from above (rounding bit 1, the bits below it zero)
    # or from below (rounding bit 0, the bits below it all one), whatever the lowest bit.
    ones = (np.uint64(1) << np.uint64(shift)) - np.uint64(1)
    below = upper & ones
    round_bit = mantissa & np.uint64(1)
    if ((round_bit == np.uint64(1) and below == np.uint64(0))
            or (round_bit == np.uint64(0) and below == ones)):
        return 0.0, False
    mantissa = mantissa + (mantissa & np.uint64(1))
    mantissa = mantissa >> np.uint64(1)
    if mantissa >= (np.uint64(1) << np.uint64(53)):
        mantissa = np.uint64(1) << np.uint64(52)
        lz -= 1
    exponent = (((152170 + 65536) * q) >> 16) + 1024 + 63 - lz  # IEEE biased exponent
    if exponent < 1 or exponent > 2046:
        return 0.0, False
    # mantissa is the 53-bit significand (2**52 <= mantissa < 2**53): float() of it is exact,
    # and so is the scaling by a power of two within the normal range
    d = math.ldexp(float(mantissa), exponent - 1075)
    return (-d if negative else d), True


@njit(cache=True, nogil=True)
def _parse(buf: np.ndarray, ncols: int, out: np.ndarray, undecided: np.ndarray,
           t_hi: np.ndarray, t_lo: np.ndarray, tens: np.ndarray) -> tuple[int, int]:
    """(rows, undecided count) parsed from buf into out (rows, ncols); rows -1: not plain.

    undecided[k] = (flat index into out, token start, token end) of each number left to float().
    Blank (or whitespace-only) lines are skipped, as numpy.loadtxt skips them."""
    n = buf.size
    i = 0
    row = 0
    n_undecided = 0
    max_rows = out.shape[0]
    while i < n:
        col = 0
        while True:  # the fields of one line
            while i < n and (buf[i] == 32 or buf[i] == 9):
                i += 1
            if i >= n or buf[i] == 10:
                break
            if col >= ncols or row >= max_rows:
                return -1, 0
            start = i
            negative = False
            if buf[i] == 43 or buf[i] == 45:  # + -
                negative = buf[i] == 45
                i += 1
            w = np.uint64(0)
            digits = 0  # significant digits (after leading zeros)
            any_digit = False
            dropped = False  # a 20th significant digit or more
            frac = 0
            seen_point = False
            while i < n:
                c = buf[i]
                if 48 <= c <= 57:
                    any_digit = True
                    if digits > 0 or c != 48:
                        if digits < 19:
                            w = w * np.uint64(10) + np.uint64(c - 48)
                        else:
                            dropped = True
                        digits += 1
                    if seen_point:
                        frac += 1
                    i += 1
                elif c == 46 and not seen_point:  # .
                    seen_point = True
                    i += 1
                else:
                    break
            if not any_digit:
                return -1, 0
            exp10 = 0
            if i < n and (buf[i] == 101 or buf[i] == 69):  # e E
                i += 1
                eneg = False
                if i < n and (buf[i] == 43 or buf[i] == 45):
                    eneg = buf[i] == 45
                    i += 1
                if i >= n or not 48 <= buf[i] <= 57:
                    return -1, 0
                while i < n and 48 <= buf[i] <= 57:
                    if exp10 < 100000:
                        exp10 = exp10 * 10 + (buf[i] - 48)
                    i += 1
                if eneg:
                    exp10 = -exp10
            if i < n and not (buf[i] == 32 or buf[i] == 9 or buf[i] == 10):
                return -1, 0
            value, ok = 0.0, False
            if not dropped:
                value, ok = _to_double(w, exp10 - frac, negative, t_hi, t_lo, tens)
            if not ok:
                if n_undecided >= undecided.shape[0]:
                    return -1, 0  # not the usual text: the caller's other path
                undecided[n_undecided, 0] = row * ncols + col
                undecided[n_undecided, 1] = start
                undecided[n_undecided, 2] = i
                n_undecided += 1
                value = np.nan
            out[row, col] = value
            col += 1
        if col != 0:
            if col != ncols:
                return -1, 0
            row += 1
        i += 1  # the newline
    return row, n_undecided


def parse_rows(data: bytes, ncols: int) -> np.ndarray | None:
    """(rows, ncols) float64 of a plain text of numbers, as float() reads each; None when the
    text is not plain (a line with another number of fields, a malformed number)."""
    buf = np.frombuffer(data, dtype=np.uint8)
    # A row is at least ncols digits and ncols - 1 separators: a bound without a counting
    # pass (np.empty commits no page that the parse does not write).
    max_rows = len(data) // (2 * ncols - 1) + 1
    out = np.empty((max_rows, ncols), dtype=np.float64)
    undecided = np.empty((min(max_rows * ncols, MAX_UNDECIDED), 3), dtype=np.int64)
    rows, n_undecided = _parse(buf, ncols, out, undecided, _T_HI, _T_LO, _EXACT_TENS)
    if rows < 0:
        return None
    flat = out.reshape(-1)
    for k, start, end in undecided[:n_undecided].tolist():
        flat[k] = float(data[start:end])
    return out[:rows]  # a view: the callers copy what they keep


@njit(cache=True, nogil=True)
def _atan2_each(num: np.ndarray, den: np.ndarray, out: np.ndarray) -> None:
    for k in range(num.size):
        out[k] = math.atan2(num[k], den[k])


def atan2_each(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """math.atan2 of each pair, bit for bit: numba's math.atan2 calls the C library's atan2, as
    Python's does for finite arguments (numpy.arctan2 has its own vectorised kernel, whose last
    bit may differ)."""
    num = np.ascontiguousarray(num, dtype=np.float64)
    den = np.ascontiguousarray(den, dtype=np.float64)
    out = np.empty(num.size, dtype=np.float64)
    _atan2_each(num, den, out)
    return out
