"""How sure a mean over instances is, and whether one solver beats another on the same instances.

A table's Obj is a mean over 30 instances; without its sampling error two means that differ by
less than the noise look like a ranking.  Intervals are 95% BCa bootstrap intervals over
instances (scipy.stats.bootstrap), drawn from a generator seeded the same way for every cell,
so a report is byte-stable for the same stored runs and the same scipy.  Paired comparisons use
the Wilcoxon signed-rank test on per-instance differences of log costs (ties dropped, as
Wilcoxon's rule) with its exact null distribution over midranks, and a family of tests is
controlled by Holm's adjustment (:func:`holm`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 9999
SEED = 0
ALPHA = 0.05  # significance level of the paired tests
TIE_RTOL = 1e-9  # two tour lengths this close (relatively) are a tie
EXACT_MAX_PAIRS = 1000  # exact signed-rank p-values up to this many non-zero differences
LOG_DIGITS = 12  # log-cost differences are ranked rounded to this many decimals


@dataclass(frozen=True)
class Interval:
    """A mean and its confidence interval (NaN bounds when it cannot be estimated)."""

    mean: float
    low: float
    high: float

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2


def mean_interval(
    values: npt.ArrayLike, confidence: float = CONFIDENCE, seed: int = SEED, resamples: int = RESAMPLES
) -> Interval:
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
    res = stats.bootstrap(
        (x,),
        np.mean,
        n_resamples=resamples,
        confidence_level=confidence,
        method="BCa",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    return Interval(mean, float(res.confidence_interval.low), float(res.confidence_interval.high))


def per_instance(runs: pd.DataFrame, keys: tuple[str, ...], value: str = "cost") -> pd.DataFrame:
    """One value per (keys, instance): the mean over seeds, so intervals are over instances."""
    ok = runs[runs[value].notna()]
    return ok.groupby([*keys, "instance"], as_index=False)[value].mean()


def add_intervals(
    table: pd.DataFrame, runs: pd.DataFrame, keys: tuple[str, ...] = ("solver", "family"), value: str = "cost"
) -> pd.DataFrame:
    """``table`` (one row per ``keys``, as columns) with ``ci_low``/``ci_high``: the 95% interval
    of the mean of ``value`` over the instances of ``runs`` (per-instance means over seeds).
    ``runs`` should hold only the tours the table's mean is over (valid ones)."""
    values = per_instance(runs, keys, value)
    rows = []
    for key, grp in values.groupby(list(keys)):
        ci = mean_interval(grp[value])
        rows.append(
            {**dict(zip(keys, key if isinstance(key, tuple) else (key,))), "ci_low": ci.low, "ci_high": ci.high}
        )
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
    shorter (won), equal (tied) or longer (lost), the number of non-zero differences the
    signed-rank test ranks, and its p-values (``method``: ``exact`` or ``normal``)."""

    instances: int
    won: float
    tied: float
    lost: float
    nonzero: int
    p_two_sided: float
    p_a_worse: float  # one-sided: a's tours longer than b's
    method: str = "exact"

    def significantly_worse(self, alpha: float = ALPHA) -> bool:
        return self.p_a_worse < alpha


def signed_rank_null(doubled_ranks: np.ndarray) -> np.ndarray:
    """Null distribution of the signed-rank statistic: ``out[t]`` = P(sum of the doubled ranks
    whose difference is positive = t) when each sign is a fair coin, the ranks held fixed.

    Midranks of tied |d| are multiples of 1/2, so doubled they are integers and the
    distribution is a subset-sum count: one convolution with {0, r} per rank.  This is exact
    for any pattern of ties, where scipy's exact method assumes distinct ranks."""
    ranks = np.asarray(doubled_ranks, dtype=np.int64)
    dist = np.zeros(int(ranks.sum()) + 1)
    dist[0] = 1.0
    for r in ranks:
        shifted = np.zeros_like(dist)
        shifted[r:] = dist[: len(dist) - r]
        dist = 0.5 * (dist + shifted)
    return dist


def signed_rank_p(d: npt.ArrayLike) -> tuple[float, float, str]:
    """(two-sided p, one-sided p for d > 0, method) of the Wilcoxon signed-rank test on the
    non-zero differences ``d`` (zeros dropped beforehand: Wilcoxon's rule).

    Exact (:func:`signed_rank_null`) up to :data:`EXACT_MAX_PAIRS` differences, which covers
    every table (the computation is about k^3 / 2 additions); the tie-corrected normal
    approximation only above, where it is accurate.  Below that the normal approximation is
    not safe: 4 differences of one sign give p = 0.034 against the exact 1/16."""
    d = np.asarray(d, dtype=float)
    k = len(d)
    if k == 0:
        return 1.0, 1.0, "exact"
    if k > EXACT_MAX_PAIRS:
        two = stats.wilcoxon(d, alternative="two-sided", method="approx", correction=True).pvalue
        worse = stats.wilcoxon(d, alternative="greater", method="approx", correction=True).pvalue
        return float(two), float(worse), "normal"
    doubled = np.rint(2 * stats.rankdata(np.abs(d))).astype(np.int64)
    observed = int(doubled[d > 0].sum())
    dist = signed_rank_null(doubled)
    upper = float(dist[observed:].sum())  # P(T >= observed)
    lower = float(dist[: observed + 1].sum())  # P(T <= observed)
    return min(1.0, 2 * min(upper, lower)), min(1.0, upper), "exact"


def compare_paired(a: npt.ArrayLike, b: npt.ArrayLike) -> Paired:
    """Paired comparison of two equally indexed per-instance cost series (NaN pairs dropped).

    The test ranks differences of log costs, so an instance counts by its relative
    difference (a 1% loss on a 100-vertex instance weighs like one on a 1000-vertex one);
    costs within a relative :data:`TIE_RTOL` are ties and are dropped before ranking."""
    frame = pd.concat([pd.Series(a, dtype=float), pd.Series(b, dtype=float)], axis=1).dropna()
    x, y = frame.iloc[:, 0].to_numpy(), frame.iloc[:, 1].to_numpy()
    n = len(x)
    if n == 0:
        return Paired(0, np.nan, np.nan, np.nan, 0, np.nan, np.nan)
    if (x <= 0).any() or (y <= 0).any():
        raise ValueError("paired costs must be positive (tour lengths): their logs are compared")
    tie = np.abs(x - y) <= TIE_RTOL * np.maximum(x, y)
    d = np.round(np.log(x[~tie]) - np.log(y[~tie]), LOG_DIGITS)  # equal ratios tie despite float noise
    two, worse, method = signed_rank_p(d)
    return Paired(n, float((d < 0).sum() / n), float(tie.mean()), float((d > 0).sum() / n), len(d), two, worse, method)


def holm(pvalues: npt.ArrayLike) -> np.ndarray:
    """Holm's step-down adjustment of a family of p-values (NaN: not a test, left out of the
    family and returned as NaN); reject where the adjusted p < alpha.

    Holm rather than Benjamini-Hochberg: a table's verdicts are read one by one, so each
    "differs" (or "equivalent") must hold on its own, which is family-wise error control,
    not a false-discovery rate; and Holm is valid under any dependence between the tests,
    while ours are dependent (the cells of a family share the same optimum and instances),
    which BH's guarantee does not cover.  It is uniformly more powerful than Bonferroni."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, np.nan)
    tested = ~np.isnan(p)
    m = int(tested.sum())
    if m == 0:
        return out
    order = np.argsort(p[tested], kind="stable")
    steps = np.maximum.accumulate((m - np.arange(m)) * p[tested][order])
    adjusted = np.empty(m)
    adjusted[order] = np.minimum(1.0, steps)
    out[tested] = adjusted
    return out
