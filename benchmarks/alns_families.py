"""Mean gap and time of the ``alns`` solver on the 13 families, at 1 s per 20 clusters.

Reads the shared store; the runs come from the runner:

    nice gtspbench run --family all --instances 0-9 --solvers alns --time-per-cluster 0.05
    .venv/bin/python benchmarks/alns_families.py

Only runs of the latest alns configuration (code fingerprint, options) count.  The reference of an instance is
the best cost any stored solver found (any budget), so a gap is only as good as the solvers
stored when the script ran; the CSV lists which solvers the references came from.
Writes results/benchmarks/alns_families.csv (one row per family, and a last row "ALL"); with
``--solver alns:cold_trials=100000`` (GLNS's persistent use: cold trials until the time limit)
results/benchmarks/alns_families_cold_trials100000.csv.
"""
from __future__ import annotations

import argparse
import json

import pandas as pd

from gtspbench.families import FAMILIES
from gtspbench.paths import default_store, results_dir
from gtspbench.references import references, with_gaps
from gtspbench.reports import latest_configuration
from gtspbench.runner import SolverSpec
from gtspbench.store import Store

AT_REF_RTOL = 1e-9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", default="tpc=0.05s", help="budget label of the runs")
    parser.add_argument("--solver", default="alns",
                        help="solver spec, e.g. alns:cold_trials=100000 (GLNS's persistent use)")
    parser.add_argument("--store", default=str(default_store()))
    args = parser.parse_args()
    spec = SolverSpec.parse(args.solver)
    with Store(args.store) as store:
        runs = store.runs(list(FAMILIES))
    refs = references(runs)
    mine = latest_configuration(runs[(runs["solver"] == spec.label)
                                     & (runs["budget"] == args.budget)])
    mine = with_gaps(mine, refs).join(refs[["ref_solver"]], on=["family", "instance"])
    mine["at_ref"] = mine["cost"] <= mine["ref"] * (1 + AT_REF_RTOL)
    mine["stopped_by"] = mine["metadata"].map(lambda s: json.loads(s).get("stopped_by"))
    table = (mine.groupby("family")
             .agg(runs=("cost", "size"), no_tour=("cost", lambda c: int(c.isna().sum())),
                  m=("m", "mean"), gap_pct=("gap", "mean"), at_ref=("at_ref", "sum"),
                  wall_s=("wall_s", "mean"), cpu_s=("cpu_s", "mean"),
                  converged=("stopped_by", lambda s: int((s == "converged").sum())),
                  ref_solvers=("ref_solver", lambda s: ",".join(sorted(set(s.dropna())))))
             .reindex([f for f in FAMILIES if f in set(mine["family"])]).reset_index())
    total = {"family": "ALL", "runs": table["runs"].sum(), "no_tour": table["no_tour"].sum(),
             "m": mine["m"].mean(), "gap_pct": mine["gap"].mean(), "at_ref": table["at_ref"].sum(),
             "wall_s": mine["wall_s"].mean(), "cpu_s": mine["cpu_s"].mean(),
             "converged": table["converged"].sum(),
             "ref_solvers": ",".join(sorted(set(mine["ref_solver"].dropna())))}
    table = pd.concat([table, pd.DataFrame([total])], ignore_index=True)
    out = results_dir() / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    name = "alns_families" + ("" if args.solver == "alns" else "_" + args.solver.split(":", 1)[1]
                              .replace("=", "").replace(":", "_"))
    table.to_csv(out / f"{name}.csv", index=False, float_format="%.6g")
    with pd.option_context("display.width", 200):
        print(table.to_string(index=False, float_format="%.4g"))


if __name__ == "__main__":
    main()
