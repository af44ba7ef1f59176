"""Which stored runs a table counts, and when a cost "hits" its reference: one rule for every
report, claim, figure, study summary and regression.

A table row is a (solver label, budget); per family it shows only the runs of one
configuration, so a table never mixes an old solver with its successor there: the runs of the
current identity (:func:`gtspbench.identity.run_key.accepted_now`: this code's config hash, or one
proven equivalent) when there are any, else those of the configuration stored last, marked
``stale`` -- every table marks them, and ``gtspbench status`` counts what a rerun needs.
The rule is per family: a newer configuration run on GTSPLIB does not hide the same row's
runs on the generated families.  References are not selected: any valid
stored tour bounds the optimum, so they use every run (:func:`gtspbench.analysis.references.references`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pandas as pd

from gtspbench.analysis.references import TOUR_STATUSES
from gtspbench.identity.run_key import accepted_now
from gtspbench.run.environment import code_version

if TYPE_CHECKING:
    from gtspbench.run.runner import Sweep

# a cost within this relative tolerance of the reference counts as reaching it (a hit)
HIT_RTOL = 1e-9
CURRENT_KEY = ["solver", "budget", "family"]


def identity_state(runs: pd.DataFrame) -> pd.Series:
    """Per run: ``"current"`` (its config hash is its configuration's current one, or proven
    equivalent), ``"stale"``, or ``"unknown"`` where the solver cannot be built here.  Seen
    from a clean tree -- CI's, and every committed artifact's -- a run made from a dirty tree
    is stale: its code is unknown (:meth:`gtspbench.store.Store.keys`: a clean sweep reruns
    it)."""
    options = runs["options"].fillna("{}")
    accepted = {key: accepted_now(*key) for key in set(zip(runs["solver_name"], options))}
    state = pd.Series(
        [
            "unknown" if accepted[(n, o)] is None else "current" if h in accepted[(n, o)] else "stale"
            for n, o, h in zip(runs["solver_name"], options, runs["config_hash"])
        ],
        index=runs.index,
        dtype=object,
    )
    if "environment" in runs and not code_version().endswith("+dirty"):
        dirty = runs["environment"].fillna("").str.contains('+dirty"', regex=False)
        state[dirty & (state == "current")] = "stale"
    return state


def current_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (solver label, budget, family), the runs of the current identity if there are any,
    else those of the configuration stored last (by row id); ``stale`` marks runs known not
    to be current."""
    if runs.empty:
        return runs.assign(stale=pd.Series(dtype=bool))
    state = identity_state(runs)
    runs = runs.assign(stale=state == "stale")
    is_current = state == "current"
    has_current = is_current.groupby([runs[k] for k in CURRENT_KEY]).transform("any")
    latest = runs.sort_values("id").groupby(CURRENT_KEY)["config_hash"].transform("last")
    keep = (has_current & is_current) | (~has_current & (runs["config_hash"] == latest.reindex(runs.index)))
    return runs[keep]


def sweep_pairs(sweep: Sweep) -> set[tuple[str, str]]:
    """The (solver label, budget label) rows a sweep stores: a solver that takes no time limit
    runs under the untimed budget (:meth:`gtspbench.run.runner.Sweep.budgets_of`)."""
    return {(spec.label, b.label) for spec in sweep.solvers for b in sweep.budgets_of(spec)}


def with_tour(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs that returned a valid tour."""
    return runs[runs["status"].isin(TOUR_STATUSES) & runs["cost"].notna()]


def hits(cost: pd.Series, ref: pd.Series) -> pd.Series:
    """Whether each cost reaches its reference (within :data:`HIT_RTOL`); a missing cost never does."""
    return cost.notna() & (cost <= ref * (1 + HIT_RTOL))
