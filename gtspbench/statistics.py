"""How sure a mean over instances is, and whether one solver beats another on the same instances.

A table's Obj is a mean over 30 instances; without its sampling error two means that differ by
less than the noise look like a ranking.  Intervals are 95% BCa bootstrap intervals over
instances (scipy.stats.bootstrap), drawn from a generator seeded the same way for every cell,
so a report is byte-stable for the same stored runs and the same scipy.  Paired comparisons use
the Wilcoxon signed-rank test on per-instance differences (ties dropped, as Wilcoxon's rule).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 9999
SEED = 0
ALPHA = 0.05  # significance level of the paired tests
TIE_RTOL = 1e-9  # two tour lengths this close (relatively) are a tie


@dataclass(frozen=True)
class Interval:
    """A mean and its confidence interval (NaN bounds when it cannot be estimated)."""
    mean: float
    low: float
    high: float

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2


def mean_interval(values, confidence: float = CONFIDENCE, seed: int = SEED,
                  resamples: int = RESAMPLES) -> Interval:
    """The mean of ``values`` (NaN dropped) with a seeded BCa bootstrap interval.  One value
    gives NaN bounds; equal values give a zero-width interval (the bootstrap is degenerate)."""
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    if len(x) == 0:
        return Interval(np.nan, np.nan, np.nan)
    mean = float(x.mean())
    if len(x) == 1:
        return Interval(mean, np.nan, np.nan)
    if np.ptp(x) <= TIE_RTOL * abs(mean):
        return Interval(mean, mean, mean)
    res = stats.bootstrap((x,), np.mean, n_resamples=resamples, confidence_level=confidence,
                          method="BCa", vectorized=True, rng=np.random.default_rng(seed))
    return Interval(mean, float(res.confidence_interval.low), float(res.confidence_interval.high))


def per_instance(runs: pd.DataFrame, keys: tuple[str, ...], value: str = "cost") -> pd.DataFrame:
    """One value per (keys, instance): the mean over seeds, so intervals are over instances."""
    ok = runs[runs[value].notna()]
    return ok.groupby([*keys, "instance"], as_index=False)[value].mean()


def add_intervals(table: pd.DataFrame, runs: pd.DataFrame, keys: tuple[str, ...] = ("solver", "family"),
                  value: str = "cost") -> pd.DataFrame:
    """``table`` (one row per ``keys``, as columns) with ``ci_low``/``ci_high``: the 95% interval
    of the mean of ``value`` over the instances of ``runs`` (per-instance means over seeds).
    ``runs`` should hold only the tours the table's mean is over (valid ones)."""
    values = per_instance(runs, keys, value)
    rows = []
    for key, grp in values.groupby(list(keys)):
        ci = mean_interval(grp[value])
        rows.append({**dict(zip(keys, key if isinstance(key, tuple) else (key,))),
                     "ci_low": ci.low, "ci_high": ci.high})
    cis = pd.DataFrame(rows, columns=[*keys, "ci_low", "ci_high"])
    return table.drop(columns=["ci_low", "ci_high"], errors="ignore").merge(cis, on=list(keys), how="left")


def format_interval(mean: float, low: float, high: float, digits: int = 3) -> str:
    """Compact ``2.129 ± 0.031`` (half the interval's width); ``-`` for a missing mean."""
    if mean is None or np.isnan(mean):
        return "-"
    if np.isnan(low) or np.isnan(high):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {(high - low) / 2:.{digits}f}"


@dataclass(frozen=True)
class Paired:
    """``a`` against ``b`` on the instances both solved: shares of instances where ``a`` is
    shorter (won), equal (tied) or longer (lost), and Wilcoxon p-values."""
    instances: int
    won: float
    tied: float
    lost: float
    p_two_sided: float
    p_a_worse: float  # one-sided: a's tours longer than b's

    def significantly_worse(self, alpha: float = ALPHA) -> bool:
        return self.p_a_worse < alpha


def compare_paired(a, b) -> Paired:
    """Paired comparison of two equally indexed per-instance cost series (NaN pairs dropped)."""
    frame = pd.concat([pd.Series(a, dtype=float), pd.Series(b, dtype=float)], axis=1).dropna()
    x, y = frame.iloc[:, 0].to_numpy(), frame.iloc[:, 1].to_numpy()
    n = len(x)
    if n == 0:
        return Paired(0, np.nan, np.nan, np.nan, np.nan, np.nan)
    d = x - y
    tie = np.abs(d) <= TIE_RTOL * np.maximum(np.abs(x), np.abs(y))
    d = np.where(tie, 0.0, d)
    won, tied, lost = (d < 0).mean(), tie.mean(), (d > 0).mean()
    if tie.all():
        return Paired(n, won, tied, lost, 1.0, 1.0)
    two = stats.wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue
    worse = stats.wilcoxon(d, zero_method="wilcox", alternative="greater").pvalue
    return Paired(n, float(won), float(tied), float(lost), float(two), float(worse))
