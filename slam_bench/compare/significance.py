"""Is a difference between two sets of iterations more than run-to-run noise?

Which test, and why:
- Welch's t-test (scipy.stats.ttest_ind, equal_var=False) when both sides have at least
  WELCH_MIN_N ok runs. It tests the means, which is what the tables show, and does not assume
  the two sides spread alike (a SLAM change often changes the spread too).
- Mann–Whitney U (two-sided, exact) when a side has fewer. With 2–4 runs a t-test's normality
  cannot be checked and one diverged run sets both the mean and the std, so its p-value is not
  to be trusted; the rank test assumes nothing about the distribution. Its exact p-value also
  shows honestly how little a few runs can show: with n runs a side the smallest p it can give
  is 2 / C(2n, n) (1/3 for 2 + 2, 0.1 for 3 + 3, 0.029 for 4 + 4), which the output states.
  With ties (identical runs) it is computed by exact permutation, which handles them.
- No test with fewer than 2 ok runs on a side (nothing to estimate noise from). When neither
  side spreads at all (a deterministic SLAM: every run the same), there is no noise: equal
  values are no difference, different ones an exact one.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["ALPHA", "WELCH_MIN_N", "Significance", "significance"]

ALPHA = 0.05
WELCH_MIN_N = 5
WELCH = "Welch t-test"
MANN_WHITNEY = "Mann–Whitney U"
NO_SPREAD = "no spread"
NONE = "none"


@dataclass(frozen=True)
class Significance:
    test: str  # WELCH, MANN_WHITNEY, NO_SPREAD or NONE
    p_value: float | None
    significant: bool | None  # None: could not be tested
    why: str  # one line: the test's condition or why there is none
    min_p: float | None = None  # the smallest p this test can give with these counts

    def text(self) -> str:
        if self.p_value is None:
            return self.why
        return f"p = {self.p_value:.3g} ({self.test})"


def significance(
    baseline: Sequence[float], candidate: Sequence[float], alpha: float = ALPHA
) -> Significance:
    a = np.asarray(baseline, dtype=np.float64)
    b = np.asarray(candidate, dtype=np.float64)
    if len(a) < 2 or len(b) < 2:
        return Significance(
            NONE, None, None, f"not tested: {min(len(a), len(b))} ok run on one side (2 needed)"
        )
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        if a[0] == b[0]:
            return Significance(NO_SPREAD, 1.0, False, "identical runs on both sides")
        return Significance(
            NO_SPREAD, None, True, "every run alike on each side: the difference is exact"
        )
    if min(len(a), len(b)) >= WELCH_MIN_N:
        p = float(stats.ttest_ind(a, b, equal_var=False).pvalue)
        return Significance(WELCH, p, p < alpha, f"Welch t-test (both sides ≥ {WELCH_MIN_N} runs)")
    ties = len(np.unique(np.concatenate([a, b]))) < len(a) + len(b)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        method = stats.PermutationMethod() if ties else "exact"
        p = float(stats.mannwhitneyu(a, b, alternative="two-sided", method=method).pvalue)
    min_p = min(1.0, 2.0 / math.comb(len(a) + len(b), len(a)))
    return Significance(
        MANN_WHITNEY,
        p,
        p < alpha,
        f"Mann–Whitney U (fewer than {WELCH_MIN_N} runs on a side; "
        f"smallest possible p {min_p:.3g})",
        min_p,
    )
