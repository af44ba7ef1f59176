"""The ``memetic`` solver on the 13 families x 30 instances at 1 s per 20 clusters.

Printed next to alns and lkh at the same budget.  Runs go through the harness runner into the
shared store (resumable), the same sweep as

    nice gtspbench run --family all --solvers memetic --time-per-cluster 0.05

then gaps are taken to the best cost any solver stored for each instance (any budget).

    nice .venv/bin/python benchmarks/memetic_families.py                # run, then report
    nice .venv/bin/python benchmarks/memetic_families.py --report-only

Writes results/benchmarks/memetic_families_runs.csv (one row per instance and solver) and
results/benchmarks/memetic_families.csv (per family and over all: instances, how many
references the exact solver certified, and for memetic and each comparison solver: runs,
runs without a tour, mean gap %, instances at the reference, mean wall seconds).
"""
from __future__ import annotations

import argparse

import pandas as pd

from gtspbench.collections import load_collection
from gtspbench.families import FAMILIES
from gtspbench.paths import default_store, results_dir
from gtspbench.references import references, with_gaps
from gtspbench.runner import BudgetSpec, SolverSpec, Sweep, run_sweep
from gtspbench.store import Store

SOLVERS = ("memetic", "alns", "lkh")
TIME_PER_CLUSTER = 0.05
BUDGET = f"tpc={TIME_PER_CLUSTER:g}s"
AT_REF_RTOL = 1e-9


def per_run_table(store: Store) -> pd.DataFrame:
    """Seed-0 runs at the budget of every solver in SOLVERS on the instances memetic ran."""
    runs = store.runs(list(FAMILIES))
    refs = references(runs)
    runs = runs[runs["solver"].isin(SOLVERS) & (runs["budget"] == BUDGET) & (runs["seed"] == 0)]
    runs = runs.sort_values("id").drop_duplicates(["family", "instance", "solver"], keep="last")
    ran = runs.loc[runs["solver"] == "memetic", ["family", "instance"]].drop_duplicates()
    runs = runs.merge(ran, on=["family", "instance"])
    runs = with_gaps(runs, refs).join(refs[["ref_solver"]], on=["family", "instance"])
    return runs[["family", "instance", "n", "m", "solver", "status", "cost", "ref",
                 "ref_solver", "certified", "gap", "wall_s", "cpu_s"]]


def summary(per_run: pd.DataFrame) -> pd.DataFrame:
    rows = []
    groups = [(f, per_run[per_run["family"] == f]) for f in FAMILIES] + [("ALL", per_run)]
    for family, part in groups:
        if part.empty:
            continue
        ran = part[part["solver"] == "memetic"]
        row = {"family": family, "instances": ran["instance"].nunique(),
               "certified_refs": int(ran["certified"].fillna(False).astype(bool).sum())}
        for solver in SOLVERS:
            mine = part[part["solver"] == solver]
            row[f"{solver}_runs"] = len(mine)
            row[f"{solver}_no_tour"] = int(mine["gap"].isna().sum())
            row[f"{solver}_gap_pct"] = round(mine["gap"].mean(), 4) if len(mine) else None
            row[f"{solver}_at_ref"] = int((mine["gap"].abs() <= 100 * AT_REF_RTOL).sum())
            row[f"{solver}_wall_s"] = round(mine["wall_s"].mean(), 3) if len(mine) else None
        row["ref_solvers"] = ",".join(sorted(part["ref_solver"].dropna().unique()))
        rows.append(row)
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", default="0-29", help="indices per family (default: all 30)")
    parser.add_argument("--store", default=str(default_store()))
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    with Store(args.store) as store:
        if not args.report_only:
            instances = [inst for f in FAMILIES for inst in load_collection(f, args.instances)]
            run_sweep(Sweep(instances, [SolverSpec("memetic")],
                            budgets=[BudgetSpec(time_per_cluster=TIME_PER_CLUSTER)]), store)
        per_run = per_run_table(store)
    table = summary(per_run)
    out = results_dir() / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    per_run.to_csv(out / "memetic_families_runs.csv", index=False, float_format="%.6g")
    table.to_csv(out / "memetic_families.csv", index=False, float_format="%.4g")
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(table.to_string(index=False, float_format="%.4g"))


if __name__ == "__main__":
    main()
