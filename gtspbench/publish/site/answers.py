"""The home page's answer: per family and time budget, every solver's mean gap with its 95%
interval, the best solver, and MMFL's point (ours, and the paper's where it has a cell).

Computed once at build time into JSON the page embeds, so the page only looks numbers up.
A cell compares its solvers on the same instances.  Studies of one budget cover different
instance sets (ortools-time's 30 against anytime's 10), so a cell takes the instance set that
allows the most (solver, instance) comparisons: among the solvers' own sets, the one that the
most solvers ran in full, weighted by its size (:func:`comparable_instances`).  A solver that
did not run all of it is shown on the part it ran, marked, and never called the best.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
import pandas as pd

from gtspbench.analysis.selection import with_tour
from gtspbench.analysis.statistics import CONFIDENCE, mean_interval
from gtspbench.instances.collections import GTSPLIB
from gtspbench.instances.families import ALL_FAMILIES

UNTIMED = "default"  # the budget label of a solver that takes no time limit
NEURAL_POINT = "mmfl"  # the solver whose point the home page marks


def rounded(value: object, digits: int = 6) -> float | None:
    """A JSON-safe number: ``digits`` significant digits (stable text), None for NaN."""
    if value is None:
        return None
    x = float(value)  # type: ignore[arg-type]
    return None if math.isnan(x) else float(f"{x:.{digits}g}")


def budget_text(label: str, seconds: float | None, work_limit: float | None) -> str:
    """What a budget label means, in words, for the picker."""
    if label == UNTIMED:
        return "no time limit (each solver's own stopping rule)"
    if label.startswith("t="):
        return f"{label[2:]} wall-clock per instance"
    if label.startswith("tpc="):
        per = f", about {seconds:.3g} s per instance here" if seconds is not None else ""
        return f"{label[4:]} per cluster{per}"
    if label.startswith("w=") and work_limit is not None:
        return f"work limit {work_limit:g} (deterministic, in each solver's unit)"
    return label


def family_order(families: Iterable[str]) -> list[str]:
    """The generated families in the project's order, then GTSPLIB, then anything else."""
    known = [f for f in (*ALL_FAMILIES, GTSPLIB) if f in set(families)]
    return known + sorted(set(families) - set(known))


GAP_DECIMALS = 6  # gaps in %: rounding removes float noise (a tie at the optimum prints 0)


def comparable_instances(runs: pd.DataFrame) -> list[str]:
    """The instance set of a cell: the solvers' own set S maximising |S| times the number of
    solvers that ran every instance of S (ties: more solvers, then the larger set, then the
    first by name)."""
    sets = [frozenset(g["instance"]) for _, g in runs.groupby("solver")]
    candidates = sorted(set(sets), key=sorted)

    def score(c: frozenset[str]) -> tuple[int, int, int]:
        count = sum(c <= other for other in sets)
        return len(c) * count, count, len(c)

    return sorted(max(candidates, key=score))


def solver_row(runs: pd.DataFrame, instances: int) -> dict[str, Any]:
    """One solver's line of a cell: mean gap (per-instance means over seeds) and its interval,
    mean tour length, instances with a valid tour, mean wall seconds per run."""
    per_instance = with_tour(runs).groupby("instance")[["gap", "cost"]].mean()
    ci = mean_interval(per_instance["gap"])
    gap = [None if math.isnan(x) else round(x, GAP_DECIMALS) + 0.0 for x in (ci.mean, ci.low, ci.high)]
    return {
        "gap": gap[0],
        "low": gap[1],
        "high": gap[2],
        "obj": rounded(per_instance["cost"].mean()) if len(per_instance) else None,
        "solved": len(per_instance),
        "instances": instances,
        "wall_s": rounded(runs["wall_s"].mean()),
        "stale": bool(runs["stale"].any()),
    }


def cell(runs: pd.DataFrame) -> dict[str, Any]:
    """One (family, budget): its solvers on :func:`comparable_instances`, sorted by mean gap
    (``partial``: ran only part of them), and the best: the lowest mean gap among the solvers
    with a tour on every one of them (several when tied)."""
    common = comparable_instances(runs)
    rows = []
    for solver, grp in runs.groupby("solver"):
        mine = grp[grp["instance"].isin(common)]
        shown = mine if len(mine) else grp  # no instance in common: its own, marked partial
        rows.append(
            {
                "solver": solver,
                "partial": mine["instance"].nunique() < len(common),
                **solver_row(shown, int(shown["instance"].nunique())),
            }
        )
    rows.sort(key=lambda r: (r["partial"], r["gap"] is None, r["gap"] or 0.0, r["solver"]))
    complete = [r for r in rows if not r["partial"] and r["solved"] == len(common) and r["gap"] is not None]
    best = min((r["gap"] for r in complete), default=None)
    limits = runs["time_limit"].dropna()
    works = runs["work_limit"].dropna()
    seconds = rounded(limits.mean()) if len(limits) else None
    label = str(runs["budget"].iloc[0])
    return {
        "budget": label,
        "seconds": seconds,
        "text": budget_text(label, seconds, float(works.iloc[0]) if len(works) else None),
        "instances": len(common),
        "rows": rows,
        "best": [r["solver"] for r in complete if r["gap"] == best],
    }


def paper_points(paper: pd.DataFrame | None, test_instances: int | None) -> dict[str, dict[str, Any]]:
    """Family -> the paper's MMFL cell: Obj, its printed Gap (to its own table's best mean),
    Time per instance (its Time is per dataset of ``test_instances``)."""
    if paper is None or paper.empty or not test_instances:
        return {}
    mine = paper[(paper["solver"] == NEURAL_POINT) & (paper["table"] != "ablation")]
    return {
        str(r["family"]): {
            "obj": rounded(r["obj"]),
            "gap": rounded(r["gap"]),
            "seconds": rounded(r["time"] / test_instances),
        }
        for _, r in mine.sort_values("family").iterrows()
    }


def family_entry(runs: pd.DataFrame, family: str, paper: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """A family's budgets (timed ones by seconds, untimed and work-limited last) and points."""
    fam = runs[runs["family"] == family]
    cells = [cell(g) for _, g in fam.groupby("budget")]
    cells.sort(key=lambda c: (c["seconds"] is None, c["seconds"] or 0.0, c["budget"]))
    ours = None
    for c in cells:
        row = next((r for r in c["rows"] if r["solver"] == NEURAL_POINT), None)
        if row is not None and c["budget"] == UNTIMED:
            ours = {
                "gap": row["gap"],
                "low": row["low"],
                "high": row["high"],
                "seconds": row["wall_s"],
                "instances": row["instances"],
            }
    sizes = fam.groupby("instance")[["n", "m"]].first()
    return {
        "name": family,
        "n": int(np.median(sizes["n"])),
        "m": int(np.median(sizes["m"])),
        "instances": int(fam["instance"].nunique()),
        "budgets": cells,
        "mmfl": ours,
        "paper_mmfl": paper.get(family),
    }


def answers(
    current: pd.DataFrame, paper: pd.DataFrame | None = None, test_instances: int | None = None
) -> dict[str, Any]:
    """The home page's data from the current runs with gaps (:func:`gtspbench.analysis.selection.current_runs`
    of :func:`gtspbench.analysis.references.with_gaps`), and the paper's table cells (or None)."""
    points = paper_points(paper, test_instances)
    families = [family_entry(current, f, points) for f in family_order(current["family"].unique())]
    return {"confidence": CONFIDENCE, "families": families, "point": NEURAL_POINT}
