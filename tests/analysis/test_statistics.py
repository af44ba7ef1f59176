"""Intervals over instances and paired comparisons: coverage of a known mean, determinism,
degenerate inputs, the exact signed-rank test against hand-computed values and scipy, Holm's
adjustment, and the bold rule of the paired tables on hand-made runs."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from gtspbench.analysis import statistics
from gtspbench.analysis.paired import paired_table, to_markdown
from gtspbench.analysis.statistics import (
    add_intervals,
    compare_paired,
    format_interval,
    holm,
    mean_interval,
    signed_rank_null,
    signed_rank_p,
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
            rows.append(
                {
                    "solver": "a",
                    "family": "f",
                    "instance": f"i{inst}",
                    "seed": seed,
                    "cost": inst + (0.5 if seed else -0.5),
                }
            )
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


def test_four_differences_of_one_sign_give_the_exact_one_in_sixteen():
    # the audit's case: the normal approximation gave 0.034, significant at 0.05
    two, worse, method = signed_rank_p([0.1, 0.2, 0.3, 0.4])
    assert (two, worse, method) == (pytest.approx(2 / 16), pytest.approx(1 / 16), "exact")
    base = np.linspace(1.0, 2.0, 30)
    four_worse = compare_paired(np.r_[base[:4] * 1.01, base[4:]], base)
    assert four_worse.nonzero == 4 and four_worse.p_a_worse == pytest.approx(1 / 16)
    assert not four_worse.significantly_worse()


def test_one_difference_gives_two_sided_p_one():
    # the audit's n200-m40 case: the normal approximation gave 0.317
    assert signed_rank_p([0.3])[:2] == (1.0, 0.5)
    base = np.linspace(1.0, 2.0, 30)
    assert compare_paired(np.r_[base[:-1], base[-1] * 1.01], base).p_two_sided == 1.0


def test_exact_p_values_with_tied_ranks_by_hand():
    # |d| = 1, 1, 2: midranks 1.5, 1.5, 3; the 8 sign patterns give T+ = 0, 1.5, 1.5, 3, 3, 4.5, 4.5, 6
    assert signed_rank_p([1.0, 1.0, 2.0])[:2] == (pytest.approx(2 / 8), pytest.approx(1 / 8))
    assert signed_rank_p([1.0, 1.0, -2.0])[:2] == (1.0, pytest.approx(5 / 8))
    # |d| = 1, 2, 2, 3: doubled midranks 2, 5, 5, 8; T+ = 12 (doubled); 7 of 16 subsets sum to >= 12
    assert signed_rank_p([1.0, 2.0, 2.0, -3.0])[:2] == (pytest.approx(14 / 16), pytest.approx(7 / 16))


def test_null_distribution_is_a_symmetric_probability():
    dist = signed_rank_null(np.array([2, 5, 5, 8]))
    assert dist.sum() == pytest.approx(1.0) and np.allclose(dist, dist[::-1])
    assert dist[10] == pytest.approx(2 / 16)  # {2, 8} and {5, 5}


@pytest.mark.parametrize("k", [6, 20, 45])
def test_exact_p_values_match_scipy_where_its_exact_method_applies(k):
    d = np.random.default_rng(k).normal(0.3, 1.0, k)  # continuous: no ties, no zeros
    two, worse, _ = signed_rank_p(d)
    assert two == pytest.approx(stats.wilcoxon(d, method="exact").pvalue, rel=1e-9)
    assert worse == pytest.approx(stats.wilcoxon(d, method="exact", alternative="greater").pvalue, rel=1e-9)


def test_normal_approximation_only_above_the_exact_limit(monkeypatch):
    d = np.random.default_rng(5).normal(0.2, 1.0, 40)
    assert signed_rank_p(d)[2] == "exact"
    monkeypatch.setattr(statistics, "EXACT_MAX_PAIRS", 30)
    two, _worse, method = signed_rank_p(d)
    assert method == "normal"
    assert two == pytest.approx(stats.wilcoxon(d, method="approx", correction=True).pvalue)


def test_the_test_is_on_relative_differences():
    base = np.linspace(1.0, 2.0, 12)
    a = base * np.r_[[1.02] * 5, [0.99] * 7]
    scale = np.r_[[1000.0] * 6, [1.0] * 6]  # instances of very different sizes
    assert compare_paired(a * scale, base * scale) == compare_paired(a, base)


def test_holm_by_hand():
    adjusted = holm([0.01, 0.04, 0.03, np.nan])
    assert np.allclose(adjusted[:3], [0.03, 0.06, 0.06]) and np.isnan(adjusted[3])
    assert np.allclose(holm([0.01, 0.6]), [0.02, 0.6]) and np.allclose(holm([0.5, 0.6]), [1.0, 1.0])
    assert holm([0.02])[0] == 0.02 and len(holm([])) == 0


def _runs(costs: dict[str, np.ndarray], sizes=None) -> pd.DataFrame:
    refs = np.nanmin(np.vstack(list(costs.values())), axis=0)
    rows, rid = [], 0
    for solver, values in costs.items():
        for i, c in enumerate(values):
            rid += 1
            rows.append(
                {
                    "id": rid,
                    "family": "f",
                    "instance": f"f-{i:03d}",
                    "solver": solver,
                    "budget": "t=1s",
                    "seed": 0,
                    "status": "ok",
                    "cost": c,
                    "ref": refs[i],
                    "gap": 100 * (c - refs[i]) / refs[i],
                    "n": 20 if sizes is None else sizes[i],
                }
            )
    return pd.DataFrame(rows)


def test_bold_only_when_not_significantly_worse_than_the_best():
    opt = np.linspace(1.0, 2.0, 20)
    near = np.r_[opt[:-1], opt[-1] * 1.01]  # one instance worse: not significant
    far = opt * 1.2
    table = paired_table(_runs({"far": far, "opt": opt, "near": near})).set_index("solver")
    assert (table["best"] == "opt").all()
    assert table.loc["opt", "bold"] and table.loc["near", "bold"] and not table.loc["far", "bold"]
    assert table.loc["far", "p_worse_holm"] < 0.05 <= table.loc["near", "p_worse_holm"]
    assert table.loc["far", "lost"] == 1.0 and table.loc["near", "tied"] == pytest.approx(19 / 20)


def test_holm_keeps_bold_what_single_tests_would_not():
    opt = np.linspace(1.0, 2.0, 20)
    rivals = {f"r{j}": np.r_[opt[:5] * 1.01, opt[5:]] for j in range(3)}  # each worse on 5: p = 1/32
    table = paired_table(_runs({"opt": opt, **rivals})).set_index("solver")
    assert compare_paired(rivals["r0"], opt).p_a_worse == pytest.approx(1 / 32)  # < 0.05 alone
    assert table.loc["r0", "p_worse_holm"] == pytest.approx(3 / 32) and table["bold"].all()


def test_the_best_must_have_solved_every_instance_and_incomplete_rows_are_never_bold():
    opt = np.linspace(1.0, 2.0, 20)
    partial = np.r_[opt[:10] * 0.5, [np.nan] * 10]  # shorter, but only half the instances
    runs = _runs({"opt": opt, "partial": partial})
    runs = runs[runs["cost"].notna()]
    table = paired_table(runs).set_index("solver")
    assert (table["best"] == "opt").all() and table.loc["partial", "solved"] == 10
    assert not table.loc["partial", "bold"] and not table.loc["partial", "complete"]
    assert "10/20 (incomplete)" in to_markdown(table.reset_index(), "f")


def test_instances_of_several_sizes_are_summarised_without_raw_lengths():
    ref = np.array([1.0, 10.0, 1000.0, 100000.0])
    runs = _runs({"a": ref, "b": ref * np.array([1.1, 1.0, 1.0, 1.0])}, sizes=[10, 50, 200, 1000])
    table = paired_table(runs).set_index("solver")
    assert table["obj"].isna().all()
    assert table.loc["b", "ratio"] == pytest.approx(1.1**0.25)
    assert table.loc["b", "gap"] == pytest.approx(10 / 4)
    text = to_markdown(table.reset_index(), "f")
    assert "Obj (" not in text and "different sizes" in text
    same_size = paired_table(_runs({"a": ref, "b": ref * 1.1})).set_index("solver")
    assert same_size.loc["a", "obj"] == pytest.approx(ref.mean())


def test_without_a_complete_row_there_is_no_best_and_nothing_bold():
    runs = _runs({"a": np.r_[1.0, np.nan], "b": np.r_[np.nan, 2.0]})
    table = paired_table(runs[runs["cost"].notna()])
    assert table["best"].isna().all() and not table["bold"].any()
    assert "against no row (none solved every instance)" in to_markdown(table, "f")
