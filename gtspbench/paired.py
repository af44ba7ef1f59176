"""Paired comparisons per family: each solver against the family's best on the same instances.

Means alone rank solvers whose difference is noise; pairing on instances removes the instance
spread from the comparison.  A row is bold only when no other row is significantly better than
it (one-sided Wilcoxon signed-rank, p < ALPHA, on the instances both solved), so several rows
may be bold.  Written as results/tables/<study>/paired_<family>.csv and .md by `gtspbench report`
(the table ``paired`` of :data:`gtspbench.paper_layout.TABLES`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from gtspbench.references import TOUR_STATUSES
from gtspbench.reports import row_labels
from gtspbench.statistics import ALPHA, CONFIDENCE, compare_paired, format_interval, mean_interval

COLUMNS = ["solver", "solved", "instances", "obj", "ci_low", "ci_high", "best", "won", "tied",
           "lost", "p_vs_best", "worse_than_best", "bold"]


def costs_by_row(runs: pd.DataFrame) -> pd.DataFrame:
    """Instances x row labels: per-instance cost (mean over seeds) of the valid tours."""
    runs = runs.assign(row=row_labels(runs))
    ok = runs[runs["status"].isin(TOUR_STATUSES) & runs["cost"].notna()]
    table = ok.pivot_table(index="instance", columns="row", values="cost", aggfunc="mean")
    order = [r for r in dict.fromkeys(runs.sort_values("id")["row"]) if r in table.columns]
    return table.reindex(index=sorted(set(runs["instance"])), columns=order)


def paired_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One family's runs -> one row per solver (COLUMNS).  The best is the lowest mean among
    the rows with a tour on every instance; won/tied/lost are shares of the paired instances."""
    costs = costs_by_row(runs)
    if costs.empty:
        return pd.DataFrame(columns=COLUMNS)
    complete = [r for r in costs.columns if costs[r].notna().all()]
    best = costs[complete].mean().idxmin() if complete else costs.mean().idxmin()
    rows = []
    for r in costs.columns:
        ci = mean_interval(costs[r])
        vs = compare_paired(costs[r], costs[best])
        beaten = any(compare_paired(costs[r], costs[o]).significantly_worse() for o in costs.columns if o != r)
        rows.append({"solver": r, "solved": int(costs[r].notna().sum()), "instances": len(costs),
                     "obj": ci.mean, "ci_low": ci.low, "ci_high": ci.high, "best": best,
                     "won": vs.won, "tied": vs.tied, "lost": vs.lost, "p_vs_best": vs.p_two_sided,
                     "worse_than_best": r != best and vs.significantly_worse(), "bold": not beaten})
    return pd.DataFrame(rows, columns=COLUMNS)


def _pct(x: float) -> str:
    return "-" if np.isnan(x) else f"{100 * x:.0f}%"


def to_markdown(table: pd.DataFrame, family: str) -> str:
    best = table["best"].iloc[0]
    lines = [f"**Paired comparison on {family}: each solver against {best} on the same instances.**", "",
             f"| solver | solved | Obj ({CONFIDENCE:.0%} CI) | won | tied | lost | Wilcoxon p vs {best} |",
             "|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        obj = format_interval(r["obj"], r["ci_low"], r["ci_high"])
        if r["bold"]:
            obj = f"**{obj}**"
        p = "-" if r["solver"] == best or np.isnan(r["p_vs_best"]) else f"{r['p_vs_best']:.3g}"
        lines.append(f"| {r['solver']} | {r['solved']}/{r['instances']} | {obj} | {_pct(r['won'])} | "
                     f"{_pct(r['tied'])} | {_pct(r['lost'])} | {p} |")
    notes = [f"Obj: mean tour length over the solved instances ± half the width of its {CONFIDENCE:.0%} "
             "BCa bootstrap interval over instances (seeded: gtspbench.statistics).",
             f"won/tied/lost: share of the instances both solved where the row's tour is shorter than, "
             f"equal to (relative 1e-9) or longer than {best}'s; {best} has the lowest mean among the "
             "rows that solved every instance.",
             "p: two-sided Wilcoxon signed-rank test of the paired differences (ties dropped).",
             f"Bold: no other row is significantly better (one-sided Wilcoxon, p < {ALPHA}, no "
             "correction for multiple comparisons)."]
    return "\n".join(lines + [""] + [f"- {n}" for n in notes]) + "\n"


def paired_files(runs: pd.DataFrame) -> dict[str, str]:
    """``paired_<family>.csv`` and ``.md`` (file name -> text) for every family of ``runs``
    (a study's current runs, :mod:`gtspbench.selection`)."""
    files = {}
    for family in sorted(set(runs["family"])):
        table = paired_table(runs[runs["family"] == family])
        if table.empty:
            continue
        files[f"paired_{family}.csv"] = table.to_csv(index=False)
        files[f"paired_{family}.md"] = to_markdown(table, family)
    return files
