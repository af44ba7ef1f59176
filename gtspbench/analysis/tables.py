"""Tables computed from runs: each function takes runs (with gaps) and returns a DataFrame.

Rendering (CSV, LaTeX, Markdown) is :mod:`gtspbench.analysis.render`; which tables the paper has, their
titles and column order, :mod:`gtspbench.paper.layout`.  Which runs count is
:mod:`gtspbench.analysis.selection`.  The family table's cells: Obj (mean tour length), Gap (mean %, to
the reference: the best stored cost, certified where the exact solver proved it), Time (total
CPU seconds over the dataset, as the paper) and t/inst (mean CPU seconds per instance), and how
many instances have a valid tour.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pandas as pd

from gtspbench.analysis.selection import HIT_RTOL, hits, with_tour
from gtspbench.analysis.statistics import mean_interval
from gtspbench.instances.best_known import GTSPLIB_BEST_KNOWN
from gtspbench.run.declared_times import declared, timing_of
from gtspbench.run.environment import environment_notes
from gtspbench.store import decoded_mapping

GAP_REFERENCE = "reference"
GAP_PAPER = "paper"
GAP_NOTES = {
    GAP_REFERENCE: "Gap: mean over instances of 100 (Obj - Ref) / Ref, Ref = best cost any "
    "gtspbench solver stored for the instance ({certified} of {total} references "
    "certified optimal by `exact`).",
    GAP_PAPER: "Gap (paper's definition): 100 (Obj - Best) / Best with Best the best mean Obj "
    "in the same column of this table; not comparable across tables.",
}
FAMILY_METRICS = ("Obj", "Obj_lo", "Obj_hi", "Gap", "Gap_lo", "Gap_hi", "Time", "t/inst", "solved", "stale")
VARIANT_METRICS = ("Obj", "Obj_lo", "Obj_hi", "Gap", "Gap_lo", "Gap_hi", "Time")
# Obj_lo/_hi, Gap_lo/_hi: the seeded 95% bootstrap interval of each mean over the instances;
# stale: how many of the cell's runs are not of the current identity (the row's STALE_MARK)


STALE_MARK = " †"
DECLARED_MARK = " ‡"  # times declared with tours made elsewhere (or none given), not measured


def row_labels(runs: pd.DataFrame) -> pd.Series:
    """A solver's label, with its budget appended when it ran under several budgets, and
    :data:`STALE_MARK` when any of its runs here is not of the current identity (all of them,
    or some: a partial rerun), and
    :data:`DECLARED_MARK` when any of its times was declared rather than measured."""
    budgets = runs.groupby("solver")["budget"].nunique()
    multi = runs["solver"].map(budgets) > 1
    labels = runs["solver"].where(~multi, runs["solver"] + " [" + runs["budget"] + "]")
    stale_rows = set(labels[stale_flags(runs)])
    labels = labels.where(~labels.isin(stale_rows), labels + STALE_MARK)
    declared_rows = set(labels[declared(runs)])
    return labels.where(~labels.isin(declared_rows), labels + DECLARED_MARK)


def stale_flags(runs: pd.DataFrame) -> pd.Series:
    """Per run, whether it is stale (none, where the runs were not selected)."""
    return runs["stale"].astype(bool) if "stale" in runs else pd.Series(False, index=runs.index)


def declared_notes(runs: pd.DataFrame) -> list[str]:
    """What the declared mark stands for in this table: per marked solver, how its times
    were obtained (:mod:`gtspbench.run.declared_times`)."""
    mine = runs[declared(runs)]
    if mine.empty:
        return []
    parts = [
        f"{solver}: {len(grp)} runs, times {', '.join(sorted({timing_of(e) for e in grp['environment']}))}"
        for solver, grp in mine.groupby("solver", sort=False)
    ]
    return [
        f"{DECLARED_MARK.strip()} Declared: tours made elsewhere (`gtspbench evaluate`), "
        "validated and costed here; their times come from elsewhere and are not "
        "comparable with measured ones: " + "; ".join(parts) + "."
    ]


def stale_notes(runs: pd.DataFrame) -> list[str]:
    """What the stale mark stands for in this table: per marked solver, how many of its runs
    are stale (a row that mixes current and stale runs says so), under which budgets, on which
    families, and the commits their code came from."""
    old = runs[stale_flags(runs)]
    if old.empty:
        return []
    per_solver = runs.groupby("solver").size()
    parts = []
    for solver, grp in old.groupby("solver", sort=False):
        commits = sorted({_commit(e) for e in grp["environment"]})
        budgets = sorted(grp["budget"].unique())
        families = sorted(grp["family"].unique())
        share = f"all {len(grp)}" if len(grp) == per_solver[solver] else f"{len(grp)} of its {per_solver[solver]}"
        parts.append(
            f"{solver}: {share} runs under {_listed(budgets, 'budgets')} on "
            f"{_listed(families, 'families')}, from commit {_listed(commits, 'commits')}"
        )
    return [
        f"{STALE_MARK.strip()} Stale: {len(old)} of {len(runs)} runs here are not of the "
        "current code's identity (`gtspbench status` counts them; a rerun replaces them): " + "; ".join(parts) + "."
    ]


def _listed(items: list[str], what: str, most: int = 4) -> str:
    return ", ".join(items) if len(items) <= most else f"{len(items)} {what}"


def _commit(environment: object) -> str:
    try:
        return str(decoded_mapping(environment)["versions"]["gtspbench"])[:12]
    except (TypeError, KeyError):
        return "unknown"


def row_order(runs: pd.DataFrame) -> list[str]:
    """Table rows in the order their first run was stored."""
    return list(dict.fromkeys(runs.sort_values("id")["row"]))


def family_table(runs: pd.DataFrame, families: tuple[str, ...], gap: str = GAP_REFERENCE) -> pd.DataFrame:
    """Rows: solvers; columns (family, metric) with metric in Obj, Gap, Time, t/inst, solved, stale."""
    runs = runs[runs["family"].isin(families)].copy()
    if runs.empty:
        return pd.DataFrame()
    runs["row"] = row_labels(runs)
    total = runs.groupby("family")["instance"].nunique()
    cells = {}
    for (row, fam), grp in runs.groupby(["row", "family"]):
        ok = with_tour(grp)
        seeds = max(grp["seed"].nunique(), 1)
        by_instance = ok.groupby("instance")[["cost", "gap"]].mean()  # over seeds
        obj, gap_ci = mean_interval(by_instance["cost"]), mean_interval(by_instance["gap"])
        cells[(row, fam)] = {
            "Obj": ok["cost"].mean() if len(ok) else np.nan,
            "Obj_lo": obj.low,
            "Obj_hi": obj.high,
            "Gap": ok["gap"].mean() if len(ok) else np.nan,
            "Gap_lo": gap_ci.low,
            "Gap_hi": gap_ci.high,
            "Time": grp["cpu_s"].sum(min_count=1) / seeds,  # no times given: none shown
            "t/inst": grp["cpu_s"].mean(),
            "solved": f"{ok['instance'].nunique()}/{total[str(fam)]}",
            "stale": int(stale_flags(grp).sum()),
        }
    cols = pd.MultiIndex.from_product([[f for f in families if f in total.index], FAMILY_METRICS])
    table = pd.DataFrame(index=row_order(runs), columns=cols, dtype=object)
    for (row, fam), vals in cells.items():
        for metric, value in vals.items():
            table.loc[row, (fam, metric)] = value
    if gap == GAP_PAPER:  # to the best mean Obj among the rows that solved every instance
        for fam in table.columns.get_level_values(0).unique():
            obj = pd.to_numeric(table[(fam, "Obj")])
            best = obj[[complete(table, r, fam) for r in table.index]].min()
            table[(fam, "Gap")] = 100.0 * (obj - best) / best
            table[(fam, "Gap_lo")] = table[(fam, "Gap_hi")] = np.nan  # a gap of means: no interval
    return table


def complete(table: pd.DataFrame, row: str, fam: str) -> bool:
    """Whether ``row`` has a valid tour on every instance of ``fam`` (False: no runs there)."""
    cell = table.loc[row, (fam, "solved")]
    if not isinstance(cell, str):
        return False
    done, total = cell.split("/")
    return done == total


def is_best(table: pd.DataFrame, fam: str, metric: str) -> pd.Series:
    """Best in the column among the rows that solved every instance (the only fair ones)."""
    full = pd.Series([complete(table, r, fam) for r in table.index], index=table.index)
    vals = pd.to_numeric(table[(fam, metric)]).where(full)
    return pd.Series(np.isclose(vals, vals.min(), rtol=1e-9, atol=1e-9), index=table.index) & vals.notna()


def variants_table(runs: pd.DataFrame, solvers: tuple[str, ...], families: tuple[str, ...]) -> pd.DataFrame:
    """Rows: families; columns (solver, Obj/Gap/Time): solvers side by side (the ablation
    layout), Gap to the reference."""
    sub = runs[runs["solver"].isin(solvers) & runs["family"].isin(families)]
    if sub.empty:
        return pd.DataFrame()
    ok = with_tour(sub)
    stats = ok.groupby(["family", "solver"]).agg(Obj=("cost", "mean"), Gap=("gap", "mean"))
    stats["Time"] = (
        sub.groupby(["family", "solver"])["cpu_s"].sum() / sub.groupby(["family", "solver"])["seed"].nunique()
    )
    by_instance = ok.groupby(["family", "solver", "instance"])[["cost", "gap"]].mean()  # over seeds
    for (fam, solver), grp in by_instance.groupby(level=["family", "solver"]):
        for metric, column in (("Obj", "cost"), ("Gap", "gap")):
            ci = mean_interval(grp[column])
            stats.loc[(str(fam), str(solver)), [f"{metric}_lo", f"{metric}_hi"]] = [ci.low, ci.high]
    present = [s for s in solvers if s in set(sub["solver"])]
    cols = pd.MultiIndex.from_product([present, VARIANT_METRICS])
    table = pd.DataFrame(index=[f for f in families if f in set(sub["family"])], columns=cols, dtype=float)
    for key, row in stats.iterrows():
        fam, solver = cast(tuple[str, str], key)  # the index: (family, solver)
        for metric in VARIANT_METRICS:
            table.loc[fam, (solver, metric)] = row.get(metric, np.nan)
    return table


def instance_table(runs: pd.DataFrame, refs: pd.DataFrame, family: str = "gtsplib") -> pd.DataFrame:
    """One row per instance of ``family``: reference, certified, bound, the published best
    known (:mod:`gtspbench.instances.best_known`, where there is one), and per solver row cost/gap/time
    (means over seeds) and hits (runs reaching the reference)."""
    sub = runs[runs["family"] == family]
    if sub.empty:
        return pd.DataFrame()
    sub = sub.assign(row=row_labels(sub))
    ok = with_tour(sub)
    base = sub.groupby("instance").agg(n=("n", "first"), m=("m", "first"))
    r = refs.xs(family, level="family")
    base["ref"] = r["ref"]
    base["certified"] = r["certified"]
    base["lower_bound"] = r["lower_bound"]
    base["best_known"] = base.index.map(GTSPLIB_BEST_KNOWN).astype(float)
    for label in row_order(sub):
        mine = sub[sub["row"] == label]
        g = ok[ok["row"] == label].groupby("instance")
        base[f"{label}|cost"] = g["cost"].mean()
        base[f"{label}|gap"] = g["gap"].mean()
        base[f"{label}|time"] = mine.groupby("instance")["cpu_s"].mean()
        base[f"{label}|hits"] = hits(mine["cost"], mine["ref"]).groupby(mine["instance"]).sum()
        base[f"{label}|runs"] = mine.groupby("instance").size()
        base[f"{label}|stale"] = stale_flags(mine).groupby(mine["instance"]).sum()
    return base.sort_values(["n", "m"])


def summary_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (solver row, family): runs, instances, runs without a tour, mean and max gap
    to the reference, geometric mean of cost / reference (scale-free, for GTSPLIB), hits (runs
    within HIT_RTOL of it), certified references, and where the
    published best known exists (GTSPLIB) the mean gap to it and hits of it; mean wall and CPU
    seconds per run; and how many of its runs are stale (its label's :data:`STALE_MARK`)."""
    if runs.empty:
        return pd.DataFrame()
    runs = runs.assign(row=row_labels(runs))
    runs["hit"] = hits(runs["cost"], runs["ref"])
    runs["bks"] = runs["instance"].map(GTSPLIB_BEST_KNOWN).astype(float)
    runs["gap_bks"] = 100.0 * (runs["cost"] - runs["bks"]) / runs["bks"]
    runs["hit_bks"] = hits(runs["cost"], runs["bks"]) & runs["bks"].notna()
    rows = []
    for (row, fam), g in runs.groupby(["row", "family"], sort=False):
        per_instance = g.groupby("instance")["certified"].first()
        rows.append(
            {
                "solver": row,
                "family": fam,
                "budget": g["budget"].iloc[0],
                "runs": len(g),
                "stale": int(stale_flags(g).sum()),
                "instances": g["instance"].nunique(),
                "seeds": g["seed"].nunique(),
                "no_tour": int(g["cost"].isna().sum()),
                "mean_gap": g["gap"].mean(),
                "max_gap": g["gap"].max(),
                "geo_ratio": float(np.exp(np.log(g["cost"] / g["ref"]).mean())),
                "hits": int(g["hit"].sum()),
                "certified_refs": int(per_instance.fillna(False).astype(bool).sum()),
                "bks_instances": int(g.groupby("instance")["bks"].first().notna().sum()),
                "mean_gap_bks": g["gap_bks"].mean(),
                "hits_bks": int(g["hit_bks"].sum()),
                "mean_wall_s": g["wall_s"].mean(),
                "mean_cpu_s": g["cpu_s"].mean(),
            }
        )
    order = {r: i for i, r in enumerate(row_order(runs))}
    table = pd.DataFrame(rows)
    return table.sort_values(["solver", "family"], key=lambda s: s.map(order) if s.name == "solver" else s).reset_index(
        drop=True
    )


SUMMARY_HIT_NOTE = (
    f"hits: runs whose cost is within a relative {HIT_RTOL:g} of the reference "
    "(hits_bks: of GLNS's published best known, where there is one)."
)


def budget_notes(runs: pd.DataFrame) -> list[str]:
    per_row = runs.assign(row=row_labels(runs)).groupby("row")["budget"].first()
    text = "; ".join(f"{r}: {b}" for r, b in per_row.items())
    return [f"Budgets per run (t = wall-clock limit, tpc = seconds per cluster, w = work limit): {text}."]


def machine_notes(runs: pd.DataFrame) -> list[str]:
    machines = {m for m in runs["machine"].dropna()}
    cpus = sorted({decoded_mapping(m).get("cpu", "?") for m in machines})
    hosts = sorted({decoded_mapping(m).get("host", "?") for m in machines})
    note = f"Hardware: {', '.join(cpus)} ({len(hosts)} host{'s' if len(hosts) != 1 else ''})."
    if len(cpus) > 1:
        note += " This table mixes machines: times are not comparable across rows."
    return [note] + environment_notes(runs) + stale_notes(runs) + declared_notes(runs)


def gap_note(
    refs: pd.DataFrame, families: tuple[str, ...], gap: str = GAP_REFERENCE, runs: pd.DataFrame | None = None
) -> str:
    """The gap's definition, with how many references of ``families`` (of the instances in
    ``runs``, when given) are certified."""
    fam_refs = refs[refs.index.get_level_values("family").isin(families)]
    if runs is not None:
        keys = pd.MultiIndex.from_frame(runs[["family", "instance"]].drop_duplicates())
        fam_refs = fam_refs[fam_refs.index.isin(keys)]
    return GAP_NOTES[gap].format(certified=int(fam_refs["certified"].sum()), total=len(fam_refs))


def best_known_note(table: pd.DataFrame) -> str:
    """How the references of an instance table compare with the published best-known costs."""
    known = table[table["best_known"].notna()]
    below = known[known["ref"] < known["best_known"] - 1e-9]
    above = known[known["ref"] > known["best_known"] + 1e-9]
    text = (
        f"Best known: GLNS's published best-known cost (gtspbench.instances.best_known), for "
        f"{len(known)} of {len(table)} instances; the reference equals it on "
        f"{len(known) - len(below) - len(above)}"
    )
    if len(above):
        text += f", is above it on {len(above)} ({', '.join(above.index)})"
    if len(below):
        text += f", and BELOW it on {len(below)} ({', '.join(below.index)}): check these tours"
    return text + "."
