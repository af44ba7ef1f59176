"""GLNS's three parameter settings (fast, default, slow), as functions of the cluster count m.

``num_iterations`` (60 m or 150 m) is not a trial length: it is the horizon over which the
annealing temperature cools from 0.05 to 0.0005 of the tour cost, the point (half of it) where
the early phase becomes the mid phase, and the unit of the stopping rule: a trial ends after
``latest_improvement`` iterations without a new best (``first_improvement`` before the first).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

MODES = ("fast", "default", "slow")


@dataclass(frozen=True)
class Parameters:
    """Everything the search needs besides the instance; derived from a mode and m."""

    mode: str
    num_iterations: float  # annealing horizon (iterations)
    cold_trials: int  # restarts from a new initial tour
    warm_trials: int  # restarts from the trial's best at half temperature
    max_time: float  # GLNS's own time limit (s) when the budget gives none
    random_initial_tour: bool  # "rand": from the 2nd cold trial, half the tours are random
    prob_reopt: float  # probability of the partial re-opt + moveopt after a repair
    latest_improvement: float  # iterations without improvement that end a trial ...
    first_improvement: float  # ... before the trial's first improvement
    max_removals: int
    min_removals: int
    use_cheapest: bool  # cheapest insertion among the repair operators
    accept_percentage: float = 0.05
    prob_accept: float = 0.0  # 10 / num_iterations: acceptance of any worse trial
    epsilon: float = 0.5  # weight-update smoothing after each cold trial


def parameters(mode: str, m: int, **overrides: Any) -> Parameters:
    """GLNS's settings for ``mode`` on m clusters; ``overrides`` replace fields by name
    (``num_iterations`` is given per cluster, as in GLNS: 60 means 60 m)."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; use one of {MODES}")
    per_cluster = overrides.pop("num_iterations", 150 if mode == "slow" else 60)
    num_iterations = float(per_cluster * m)
    if mode == "default":
        p = Parameters(
            mode,
            num_iterations,
            5,
            3,
            360.0,
            True,
            1.0,
            num_iterations / 2,
            num_iterations / 4,
            min(100, max(round(0.3 * m), 1)),
            0,
            True,
        )
    elif mode == "fast":
        p = Parameters(
            mode,
            num_iterations,
            3,
            2,
            300.0,
            False,
            0.2,
            num_iterations / 4,
            num_iterations / 6,
            min(20, max(round(0.1 * m), 1)),
            0,
            False,
        )
    else:
        p = Parameters(
            mode,
            num_iterations,
            10,
            5,
            1200.0,
            True,
            1.0,
            num_iterations / 3,
            num_iterations / 6,
            max(round(0.4 * m), 1),
            0,
            True,
        )
    p = replace(p, **overrides)
    # never remove every cluster: at least one vertex stays to insert around
    max_removals = max(1, min(p.max_removals, m - 1))
    return replace(
        p, max_removals=max_removals, min_removals=2 if max_removals > 1 else 1, prob_accept=10.0 / p.num_iterations
    )
