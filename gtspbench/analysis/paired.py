"""Paired comparisons per family: each solver against the family's best on the same instances.

Means alone rank solvers whose difference is noise; pairing on instances removes the instance
spread from the comparison.  Only a row with a tour on every instance can be the best or bold
(a mean over the easy instances a solver managed says nothing of the others).  The best is the
complete row with the lowest geometric mean of cost ratios to the reference; a complete row is
bold unless it is significantly worse than the best: one-sided exact Wilcoxon signed-rank test
of the log-cost differences, Holm-adjusted over the family's comparisons with the best, p <
ALPHA.  Summaries are the mean gap and the geometric mean ratio to the reference; the mean raw
length only where every instance has the same size (across GTSPLIB's sizes it means nothing).
Written as results/tables/<study>/paired_<family>.csv and .md by `gtspbench report` (the table
``paired`` of :data:`gtspbench.paper.layout.TABLES`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from gtspbench.analysis.references import has_tour
from gtspbench.analysis.statistics import (
    ALPHA,
    CONFIDENCE,
    Interval,
    compare_paired,
    format_interval,
    holm,
    mean_interval,
)
from gtspbench.analysis.tables import row_labels

COLUMNS = [
    "solver",
    "solved",
    "instances",
    "complete",
    "obj",
    "ci_low",
    "ci_high",
    "gap",
    "gap_low",
    "gap_high",
    "ratio",
    "ratio_low",
    "ratio_high",
    "best",
    "won",
    "tied",
    "lost",
    "p_vs_best",
    "p_worse_holm",
    "bold",
]
INCOMPLETE_MARK = " (incomplete)"


def costs_by_row(runs: pd.DataFrame) -> pd.DataFrame:
    """Instances x row labels: per-instance cost (mean over seeds) of the valid tours."""
    runs = runs.assign(row=row_labels(runs))
    ok = runs[has_tour(runs)]
    table = ok.pivot_table(index="instance", columns="row", values="cost", aggfunc="mean")
    order = [r for r in dict.fromkeys(runs.sort_values("id")["row"]) if r in table.columns]
    return table.reindex(index=sorted(set(runs["instance"])), columns=order)


def geometric_mean_interval(ratios: pd.Series) -> Interval:
    """Geometric mean of ``ratios`` with the bootstrap interval of the mean log, exponentiated."""
    ci = mean_interval(np.log(ratios.dropna().to_numpy(dtype=float)))
    return Interval(*(float(np.exp(v)) for v in (ci.mean, ci.low, ci.high)))


def paired_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One family's runs (with ``ref`` and ``gap``: :func:`gtspbench.analysis.references.with_gaps`) ->
    one row per solver (COLUMNS).  won/tied/lost are shares of the instances paired with the
    best; ``p_vs_best`` the two-sided exact Wilcoxon p, unadjusted; ``p_worse_holm`` the
    one-sided p (row worse than the best), Holm-adjusted over the complete rows but the best."""
    costs = costs_by_row(runs)
    if costs.empty:
        return pd.DataFrame(columns=COLUMNS)
    refs = runs.groupby("instance")["ref"].first().reindex(costs.index)
    ratios = costs.div(refs, axis=0)
    one_size = runs["n"].nunique() == 1 if "n" in runs else False
    complete = [r for r in costs.columns if costs[r].notna().all()]
    best = ratios[complete].apply(lambda c: np.log(c).mean()).idxmin() if complete else None
    vs = {r: compare_paired(costs[r], costs[best]) for r in costs.columns} if best else {}
    rivals = [r for r in complete if r != best]
    adjusted = dict(zip(rivals, holm([vs[r].p_a_worse for r in rivals])))
    rows = []
    for r in costs.columns:
        obj = mean_interval(costs[r]) if one_size else Interval(np.nan, np.nan, np.nan)
        gap, ratio = mean_interval(100.0 * (ratios[r] - 1.0)), geometric_mean_interval(ratios[r])
        p = vs.get(r)
        rows.append(
            {
                "solver": r,
                "solved": int(costs[r].notna().sum()),
                "instances": len(costs),
                "complete": r in complete,
                "obj": obj.mean,
                "ci_low": obj.low,
                "ci_high": obj.high,
                "gap": gap.mean,
                "gap_low": gap.low,
                "gap_high": gap.high,
                "ratio": ratio.mean,
                "ratio_low": ratio.low,
                "ratio_high": ratio.high,
                "best": best,
                "won": p.won if p else np.nan,
                "tied": p.tied if p else np.nan,
                "lost": p.lost if p else np.nan,
                "p_vs_best": p.p_two_sided if p and r != best else np.nan,
                "p_worse_holm": adjusted.get(r, np.nan),
                "bold": r == best or (r in adjusted and adjusted[r] >= ALPHA),
            }
        )
    return pd.DataFrame(rows, columns=COLUMNS)


def _pct(x: float) -> str:
    return "-" if np.isnan(x) else f"{100 * x:.0f}%"


def _p(x: float) -> str:
    return "-" if np.isnan(x) else f"{x:.3g}"


def to_markdown(table: pd.DataFrame, family: str) -> str:
    best = table["best"].iloc[0] if isinstance(table["best"].iloc[0], str) else "-"
    with_obj = table["obj"].notna().any()
    rivals = int((table["complete"] & (table["solver"] != best)).sum())
    against = best if best != "-" else "no row (none solved every instance)"
    head = (
        ["solver", "solved"]
        + ([f"Obj ({CONFIDENCE:.0%} CI)"] if with_obj else [])
        + [
            f"Gap % ({CONFIDENCE:.0%} CI)",
            f"cost / ref, geometric mean ({CONFIDENCE:.0%} CI)",
            "won",
            "tied",
            "lost",
            f"Wilcoxon p vs {best}",
            "Holm p, worse than best",
        ]
    )
    lines = [
        f"**Paired comparison on {family}: each solver against {against} on the same instances.**",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for _, r in table.iterrows():
        summaries = ([format_interval(r["obj"], r["ci_low"], r["ci_high"])] if with_obj else []) + [
            format_interval(r["gap"], r["gap_low"], r["gap_high"], 2),
            format_interval(r["ratio"], r["ratio_low"], r["ratio_high"], 4),
        ]
        if r["bold"]:
            summaries = [f"**{s}**" for s in summaries]
        solved = f"{r['solved']}/{r['instances']}" + ("" if r["complete"] else INCOMPLETE_MARK)
        lines.append(
            "| "
            + " | ".join(
                [
                    r["solver"],
                    solved,
                    *summaries,
                    _pct(r["won"]),
                    _pct(r["tied"]),
                    _pct(r["lost"]),
                    _p(r["p_vs_best"]),
                    _p(r["p_worse_holm"]),
                ]
            )
            + " |"
        )
    notes = [
        (
            "Obj: mean tour length over the solved instances"
            if with_obj
            else "No Obj column: the instances have different sizes, so a mean of raw lengths means nothing"
        )
        + f"; Gap: mean over the solved instances of 100 (cost - ref) / ref; cost / ref: geometric "
        f"mean of the cost ratios to the reference; each ± half the width of its {CONFIDENCE:.0%} "
        "BCa bootstrap interval over instances (seeded: gtspbench.analysis.statistics; the ratio's is that "
        "of the mean log ratio, exponentiated).",
        f"Rows marked{INCOMPLETE_MARK} missed some instances: their summaries are over "
        "the instances they solved, so they are neither the best nor bold.",
        f"won/tied/lost: share of the instances both solved where the row's tour is shorter than, "
        f"equal to (relative 1e-9) or longer than {best}'s; {best} has the lowest geometric mean "
        "cost ratio among the rows that solved every instance.",
        "p: exact Wilcoxon signed-rank test of the paired log-cost differences (ties dropped; exact "
        "null distribution over midranks), two-sided, unadjusted.",
        f"Bold: the best and each complete row not significantly worse than it: one-sided exact "
        f"Wilcoxon p, Holm-adjusted over the {rivals} comparisons of the complete rows with "
        f"{best} in this table, not below {ALPHA}.",
    ]
    return "\n".join(lines + [""] + [f"- {n}" for n in notes]) + "\n"


def paired_files(runs: pd.DataFrame) -> dict[str, str]:
    """``paired_<family>.csv`` and ``.md`` (file name -> text) for every family of ``runs``
    (a study's current runs, :mod:`gtspbench.analysis.selection`, with gaps)."""
    files = {}
    for family in sorted(set(runs["family"])):
        table = paired_table(runs[runs["family"] == family])
        if table.empty:
            continue
        files[f"paired_{family}.csv"] = table.to_csv(index=False)
        files[f"paired_{family}.md"] = to_markdown(table, family)
    return files
