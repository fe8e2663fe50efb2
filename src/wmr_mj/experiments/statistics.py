"""Statistics of an ensemble: summaries per controller, paired comparisons, rates.

Everything comes from ``scipy.stats`` (the bootstrap, the exact binomial interval) with a
fixed seed, so one command gives one answer. Intervals are 95 %:

* the mean's interval: a BCa bootstrap of the mean over members;
* a paired difference ``A - B``: a BCa bootstrap of the mean of the per-member differences
  (every controller meets the same members, so the pairing removes the members' spread);
* a rate (members that diverged): the exact Clopper-Pearson interval of a binomial share.

A sample whose values are all equal has a point interval (the bootstrap's distribution is
that point); fewer than two values give no interval (NaN).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
"""Confidence level of every interval."""
RESAMPLES = 9999
"""Bootstrap resamples."""
SEED = 20260101
"""Seed of every bootstrap: the same values give the same interval."""


def _finite(values: Sequence[float] | np.ndarray) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    return x[np.isfinite(x)]


def mean_interval(values: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """95 % BCa bootstrap interval of the mean of ``values`` (non-finite ones dropped).

    Returns:
        ``(lo, hi)``; ``(v, v)`` when every value is ``v``; ``(nan, nan)`` for fewer than two.
    """
    x = _finite(values)
    if x.size < 2:
        return (float("nan"), float("nan"))
    if np.all(x == x[0]):
        return (float(x[0]), float(x[0]))
    with warnings.catch_warnings():
        # BCa warns when the resampled means cannot be told apart; the interval is then
        # NaN and the percentile method below answers instead.
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        res = stats.bootstrap(
            (x,),
            np.mean,
            confidence_level=CONFIDENCE,
            n_resamples=RESAMPLES,
            method="BCa",
            rng=np.random.default_rng(SEED),
        )
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            res = stats.bootstrap(
                (x,),
                np.mean,
                confidence_level=CONFIDENCE,
                n_resamples=RESAMPLES,
                method="percentile",
                rng=np.random.default_rng(SEED),
            )
            lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    return (lo, hi)


def summary(values: Sequence[float] | np.ndarray) -> dict[str, Any]:
    """Mean, median, 90th percentile and the mean's 95 % interval over the finite values.

    Returns:
        ``{"mean", "median", "p90", "ci95": [lo, hi], "n"}`` (``n``: finite values used);
        NaN statistics when there are none.
    """
    x = _finite(values)
    if x.size == 0:
        nan = float("nan")
        return {"mean": nan, "median": nan, "p90": nan, "ci95": [nan, nan], "n": 0}
    lo, hi = mean_interval(x)
    return {
        "mean": float(np.mean(x)),
        "median": float(np.median(x)),
        "p90": float(np.percentile(x, 90)),
        "ci95": [lo, hi],
        "n": int(x.size),
    }


def rate(flags: Sequence[bool] | np.ndarray) -> dict[str, Any]:
    """Share of true ``flags`` with its exact (Clopper-Pearson) 95 % interval.

    Returns:
        ``{"rate", "ci95": [lo, hi], "count", "n"}``; NaN for no flags.
    """
    x = np.asarray(flags, dtype=bool)
    n, k = int(x.size), int(np.count_nonzero(x))
    if n == 0:
        nan = float("nan")
        return {"rate": nan, "ci95": [nan, nan], "count": 0, "n": 0}
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=CONFIDENCE, method="exact")
    return {"rate": k / n, "ci95": [float(ci.low), float(ci.high)], "count": k, "n": n}


def paired(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> dict[str, Any]:
    """Paired comparison of ``a`` against ``b``, member by member (lower is better).

    Members where either value is not finite are left out.

    Returns:
        ``{"mean_diff": mean of a - b, "ci95": its 95 % bootstrap interval, "win_rate": share
        of members where a < b (ties count half), "n": members used}``.
    """
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.shape != y.shape:
        raise ValueError(f"paired: expected equal lengths, got {x.size} and {y.size}")
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size == 0:
        nan = float("nan")
        return {"mean_diff": nan, "ci95": [nan, nan], "win_rate": nan, "n": 0}
    d = x - y
    lo, hi = mean_interval(d)
    wins = float(np.count_nonzero(x < y) + 0.5 * np.count_nonzero(x == y))
    return {
        "mean_diff": float(np.mean(d)),
        "ci95": [lo, hi],
        "win_rate": wins / x.size,
        "n": int(x.size),
    }
