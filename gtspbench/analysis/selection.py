"""Which stored runs a table counts, and when a cost "hits" its reference: one rule for every
report, claim, figure, study summary and regression.

A run key is (solver label, budget, family, instance, seed).  Per run key a table counts the
runs of the current identity (:func:`gtspbench.identity.run_key.accepted_now`: this code's
config hash, or one proven equivalent) when there are any, else those of the configuration
stored last for that key, marked ``stale``.  So a partial rerun replaces the runs it redid and
hides none of the others: a row whose runs mix current and stale ones shows every instance,
and every table marks it (:data:`gtspbench.analysis.tables.STALE_MARK` on its label, a
``stale`` count per cell in the CSVs and the summary, a note saying how many of its runs are
stale), so a row never silently mixes an old solver with its successor.  For a solver that
cannot be built here (its identity unknown), the runs of a configuration older than the last
one its row stored on the family count as stale.  ``gtspbench status`` counts what a rerun
needs.  References are not selected: any valid stored tour bounds the optimum, so they use
every run (:func:`gtspbench.analysis.references.references`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pandas as pd

from gtspbench.analysis.references import has_tour
from gtspbench.identity.run_key import accepted_now
from gtspbench.run.declared_times import declared
from gtspbench.run.environment import code_version

if TYPE_CHECKING:
    from gtspbench.run.runner import Sweep

# a cost within this relative tolerance of the reference counts as reaching it (a hit)
HIT_RTOL = 1e-9
# a table's row on a family; and one run of it: a table counts one configuration's runs per key
ROW_KEY = ["solver", "budget", "family"]
RUN_KEY = [*ROW_KEY, "instance", "seed"]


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
            "unknown" if (hashes := accepted[(n, o)]) is None else "current" if h in hashes else "stale"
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
    """Per run key (:data:`RUN_KEY`), the runs of the current identity if there are any, else
    those of the configuration stored last for that key (by row id); ``stale`` marks runs
    known not to be current.  A solver that cannot be built here (an external program, tours
    made elsewhere) has no current identity to compare with: its row shows only the
    configuration it stored last on the family (a new tours file replaces the old one)."""
    if runs.empty:
        return runs.assign(stale=pd.Series(dtype=bool))
    state = identity_state(runs)
    by_id = runs.sort_values("id")
    row_latest = by_id.groupby(ROW_KEY)["config_hash"].transform("last").reindex(runs.index)
    replaced = (state == "unknown") & (runs["config_hash"] != row_latest)
    runs, state = runs[~replaced], state[~replaced]
    by_id = by_id[by_id.index.isin(runs.index)]
    runs = runs.assign(stale=state == "stale")
    is_current = state == "current"
    has_current = is_current.groupby([runs[k] for k in RUN_KEY], dropna=False).transform("any")
    latest = by_id.groupby(RUN_KEY, dropna=False)["config_hash"].transform("last").reindex(runs.index)
    return runs[(has_current & is_current) | (~has_current & (runs["config_hash"] == latest))]


def with_external(chosen: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """``chosen`` plus the tours made elsewhere (``gtspbench evaluate``: times declared, not
    measured) among ``runs`` on the instances of ``chosen``, each row's current file
    (:func:`current_runs`): a study names the solvers it runs, but such a row is scored on its
    instances, not run by it."""
    on = set(zip(chosen["family"], chosen["instance"]))
    ext = runs[declared(runs) & ~runs["id"].isin(chosen["id"])]
    ext = ext[[(f, i) in on for f, i in zip(ext["family"], ext["instance"])]]
    if ext.empty:
        return chosen
    return pd.concat([chosen, current_runs(ext)], ignore_index=True)


def sweep_pairs(sweep: Sweep) -> set[tuple[str, str]]:
    """The (solver label, budget label) rows a sweep stores: a solver that takes no time limit
    runs under the untimed budget (:meth:`gtspbench.run.runner.Sweep.budgets_of`)."""
    return {(spec.label, b.label) for spec in sweep.solvers for b in sweep.budgets_of(spec)}


def with_tour(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs that returned a valid tour."""
    return runs[has_tour(runs)]


def hits(cost: pd.Series, ref: pd.Series) -> pd.Series:
    """Whether each cost reaches its reference (within :data:`HIT_RTOL`); a missing cost never does."""
    return cost.notna() & (cost <= ref * (1 + HIT_RTOL))
