"""Which stored runs a table counts, and when a cost "hits" its reference: one rule for every
report, claim, figure, study summary and regression.

A table row is a (solver label, budget); per family it shows only the runs of that row's most
recent configuration (code fingerprint, version, options), so a table never mixes an old solver
with its successor there.  The rule is per family: a newer configuration run on GTSPLIB does not
hide the same row's runs on the generated families.  References are not selected: any valid
stored tour bounds the optimum, so they use every run (:func:`gtspbench.references.references`).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import pandas as pd

from gtspbench.references import TOUR_STATUSES

if TYPE_CHECKING:
    from gtspbench.runner import Sweep

# a cost within this relative tolerance of the reference counts as reaching it (a hit)
HIT_RTOL = 1e-9
CURRENT_KEY = ["solver", "budget", "family"]


def current_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (solver label, budget, family), only the runs of the configuration stored last (by
    row id)."""
    if runs.empty:
        return runs
    latest = runs.sort_values("id").groupby(CURRENT_KEY)["config_hash"].transform("last")
    return runs[runs["config_hash"] == latest.reindex(runs.index)]


def sweep_pairs(sweep: Sweep) -> set[tuple[str, str]]:
    """The (solver label, budget label) rows a sweep stores: a solver that takes no time limit
    runs under the untimed budget (:meth:`gtspbench.runner.Sweep.budgets_of`)."""
    return {(spec.label, b.label) for spec in sweep.solvers for b in sweep.budgets_of(spec)}


def with_tour(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs that returned a valid tour."""
    return runs[runs["status"].isin(TOUR_STATUSES) & runs["cost"].notna()]


def hits(cost: pd.Series, ref: pd.Series) -> pd.Series:
    """Whether each cost reaches its reference (within :data:`HIT_RTOL`); a missing cost never does."""
    return cost.notna() & (cost <= ref * (1 + HIT_RTOL))
