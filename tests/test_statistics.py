"""Intervals over instances and paired comparisons: coverage of a known mean, determinism,
degenerate inputs, and the bold rule of the paired tables on hand-made runs."""
import numpy as np
import pandas as pd
import pytest

from gtspbench.paired import paired_table
from gtspbench.statistics import (
    add_intervals,
    compare_paired,
    format_interval,
    mean_interval,
)


def test_intervals_cover_the_true_mean_at_about_the_stated_rate():
    rng = np.random.default_rng(7)
    trials, shape, scale = 300, 20, 0.1  # gamma: mean 2.0, sd 0.45, skewed like tour lengths
    hits = 0
    for i in range(trials):
        ci = mean_interval(rng.gamma(shape, scale, 30), seed=i, resamples=2000)
        hits += ci.low <= shape * scale <= ci.high
    # 95% stated; the binomial sd of the rate at 300 trials is 1.3 points
    assert 0.90 <= hits / trials <= 0.99


def test_intervals_are_seeded_and_byte_stable():
    x = np.random.default_rng(1).normal(2.0, 0.2, 30)
    assert mean_interval(x) == mean_interval(x.copy())
    assert mean_interval(x, seed=1) != mean_interval(x, seed=2)
    ci = mean_interval(x)
    assert ci.low < ci.mean < ci.high


def test_degenerate_samples():
    assert mean_interval([3.0, 3.0, 3.0]) == mean_interval([3.0, 3.0])
    same = mean_interval([3.0, 3.0, 3.0])
    assert same.low == same.high == same.mean == 3.0
    one = mean_interval([2.0, np.nan])
    assert one.mean == 2.0 and np.isnan(one.low) and np.isnan(one.high)
    assert np.isnan(mean_interval([]).mean)


def test_format_interval_is_compact():
    assert format_interval(2.1294, 2.1, 2.16) == "2.129 ± 0.030"
    assert format_interval(2.0, np.nan, np.nan) == "2.000"
    assert format_interval(np.nan, np.nan, np.nan) == "-"


def test_add_intervals_averages_seeds_first():
    rows = []
    for inst in range(10):
        for seed in (0, 1):  # seeds straddle the instance's value: the mean over seeds is it
            rows.append({"solver": "a", "family": "f", "instance": f"i{inst}", "seed": seed,
                         "cost": inst + (0.5 if seed else -0.5)})
    runs = pd.DataFrame(rows)
    table = pd.DataFrame({"solver": ["a", "b"], "family": ["f", "f"], "obj": [4.5, np.nan]})
    out = add_intervals(table, runs)
    expected = mean_interval(np.arange(10.0))
    assert out.loc[0, "ci_low"] == expected.low and out.loc[0, "ci_high"] == expected.high
    assert np.isnan(out.loc[1, "ci_low"])
    assert list(out.columns) == ["solver", "family", "obj", "ci_low", "ci_high"]


def test_paired_comparison_shares_and_significance():
    base = np.linspace(1.0, 2.0, 20)
    worse = compare_paired(base * 1.1, base)
    assert (worse.won, worse.tied, worse.lost) == (0.0, 0.0, 1.0)
    assert worse.significantly_worse() and worse.p_two_sided < 0.05
    same = compare_paired(base, base.copy())
    assert (same.tied, same.p_two_sided) == (1.0, 1.0) and not same.significantly_worse()
    one_off = compare_paired(np.r_[base[:-1], base[-1] + 0.1], base)
    assert one_off.lost == pytest.approx(1 / 20) and not one_off.significantly_worse()


def _runs(costs: dict[str, np.ndarray]) -> pd.DataFrame:
    rows, rid = [], 0
    for solver, values in costs.items():
        for i, c in enumerate(values):
            rid += 1
            rows.append({"id": rid, "family": "f", "instance": f"f-{i:03d}", "solver": solver,
                         "budget": "t=1s", "seed": 0, "status": "ok", "cost": c})
    return pd.DataFrame(rows)


def test_bold_only_when_no_other_is_significantly_better():
    opt = np.linspace(1.0, 2.0, 20)
    near = np.r_[opt[:-1], opt[-1] * 1.01]  # one instance worse: not significant
    far = opt * 1.2
    table = paired_table(_runs({"far": far, "opt": opt, "near": near})).set_index("solver")
    assert (table["best"] == "opt").all()
    assert table.loc["opt", "bold"] and table.loc["near", "bold"] and not table.loc["far", "bold"]
    assert table.loc["far", "worse_than_best"] and not table.loc["near", "worse_than_best"]
    assert table.loc["far", "lost"] == 1.0 and table.loc["near", "tied"] == pytest.approx(19 / 20)


def test_the_best_must_have_solved_every_instance():
    opt = np.linspace(1.0, 2.0, 20)
    partial = np.r_[opt[:10] * 0.5, [np.nan] * 10]  # shorter, but only half the instances
    runs = _runs({"opt": opt, "partial": partial})
    runs = runs[runs["cost"].notna()]
    table = paired_table(runs).set_index("solver")
    assert (table["best"] == "opt").all() and table.loc["partial", "solved"] == 10
