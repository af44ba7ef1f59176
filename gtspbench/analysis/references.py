"""References and gaps.

The reference of an instance is the best cost any stored run found for it; it is *certified*
when an exact solver proved that cost optimal.  Gap = 100 (Obj - Ref) / Ref.  A cost below a
certified optimum is impossible, so it is raised as a bug rather than shown as a negative gap.
The paper's own gap (to the best mean Obj in the same table) is offered by the reports, and
labelled as such wherever it is shown.
"""

from __future__ import annotations

import pandas as pd

from gtspbench.errors import GtspbenchError
from gtspbench.solver_api import Status

# relative tolerance for "this cost equals the certified optimum"
CERTIFIED_RTOL = 1e-6
_TOUR_STATUSES = tuple(s.value for s in Status if s.has_tour)


def has_tour(runs: pd.DataFrame) -> pd.Series:
    """Per run: whether it holds a valid tour (a status that carries one, :attr:`Status.has_tour`,
    and a cost)."""
    return runs["status"].isin(_TOUR_STATUSES) & runs["cost"].notna()


class ReferenceConflictError(GtspbenchError):
    """A stored cost lies below a certified optimum: a bug in a solver or in the exact solver."""


def references(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (family, instance): ``ref`` (best cost), ``ref_solver``, ``certified``,
    ``lower_bound`` (the best proven bound) and ``optimum`` (the certified value, or NaN)."""
    cols = ["family", "instance", "ref", "ref_solver", "certified", "lower_bound", "optimum"]
    with_tour = runs[has_tour(runs)]
    if with_tour.empty:
        return pd.DataFrame(columns=cols).set_index(["family", "instance"])
    best = with_tour.sort_values("cost").groupby(["family", "instance"], sort=False).first()
    out = pd.DataFrame({"ref": best["cost"], "ref_solver": best["solver"]})
    bounds = runs[runs["lower_bound"].notna()].groupby(["family", "instance"])["lower_bound"].max()
    optima = with_tour[with_tour["status"] == Status.OPTIMAL.value].groupby(["family", "instance"])["cost"].min()
    out["lower_bound"] = bounds.reindex(out.index)
    out["optimum"] = optima.reindex(out.index)
    below = out["optimum"].notna() & (out["ref"] < out["optimum"] * (1 - CERTIFIED_RTOL))
    if below.any():
        (fam, inst), row = next(iter(out[below].iterrows()))
        raise ReferenceConflictError(
            f"{fam}/{inst}: {row['ref_solver']} found {row['ref']:.9g}, below the certified "
            f"optimum {row['optimum']:.9g} ({int(below.sum())} such instances)"
        )
    out["certified"] = out["optimum"].notna()
    return out.reset_index().sort_values(["family", "instance"]).set_index(["family", "instance"])[cols[2:]]


def with_gaps(runs: pd.DataFrame, refs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with a ``gap`` column (%, to the reference) and ``certified``."""
    joined = runs.join(refs[["ref", "certified"]], on=["family", "instance"])
    joined["gap"] = 100.0 * (joined["cost"] - joined["ref"]) / joined["ref"]
    return joined
