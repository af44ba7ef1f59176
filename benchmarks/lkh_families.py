"""Mean gap and time of the ``lkh`` solver on the 13 instance families (30 instances each).

Runs go through the harness runner into the shared store (resumable), with the solver's own
stopping rule (budget "default") or ``--time-per-cluster`` seconds per cluster; the gap of a
run is to the best cost any gtspbench solver stored for its instance (``lkh`` included), so it
is 0 where lkh holds the reference.

    nice .venv/bin/python benchmarks/lkh_families.py --seeds 0
    nice .venv/bin/python benchmarks/lkh_families.py --seeds 0 --report-only
    # the ascent under a time limit: LKH's own (the solver's rule) against GLKH's
    nice .venv/bin/python benchmarks/lkh_families.py --families n150-m30,n200-m40,small \
        --instances 0-5 --time-per-cluster 0.05 [--ascent glkh]

Writes results/benchmarks/<stem>_runs.csv (one row per run) and results/benchmarks/<stem>.csv
(one row per family, then a row "ALL"); the stem is lkh_families, followed by the preset,
budget and ascent where they are not the defaults.
"""
from __future__ import annotations

import argparse
import os

import pandas as pd

from gtspbench.collections import load_collection, parse_selection
from gtspbench.families import FAMILIES
from gtspbench.paths import default_store, results_dir
from gtspbench.references import references
from gtspbench.runner import BudgetSpec, SolverSpec, Sweep, run_sweep
from gtspbench.store import Store
from solvers.lkh.parameters import GLKH_ASCENT

HIT_RTOL = 1e-9


def per_run_table(store: Store, spec: SolverSpec, config_hash: str, budget: BudgetSpec,
                  seeds: list[int], indices: list[int], families: list[str]) -> pd.DataFrame:
    runs = store.runs(list(FAMILIES))
    refs = references(runs)
    mine = runs[(runs["solver"] == spec.label) & (runs["config_hash"] == config_hash)
                & (runs["budget"] == budget.label) & runs["seed"].isin(seeds)].copy()
    mine = mine.join(refs[["ref", "ref_solver", "certified"]], on=["family", "instance"])
    mine["gap"] = 100.0 * (mine["cost"] - mine["ref"]) / mine["ref"]
    mine["hit"] = mine["cost"] <= mine["ref"] * (1 + HIT_RTOL)
    wanted = {(f, inst.name) for f in families for inst in load_collection(f, _selection(indices))}
    mine = mine[[(f, i) in wanted for f, i in zip(mine["family"], mine["instance"])]]
    return mine[["family", "instance", "n", "m", "seed", "status", "cost", "ref", "ref_solver",
                 "certified", "gap", "hit", "wall_s", "cpu_s"]]


def _selection(indices: list[int]) -> str:
    return ",".join(map(str, indices))


def per_family_table(per_run: pd.DataFrame, families: list[str]) -> pd.DataFrame:
    table = (per_run.groupby("family", sort=False)
             .agg(n=("n", "first"), m=("m", "mean"), runs=("cost", "size"),
                  mean_gap=("gap", "mean"), max_gap=("gap", "max"), hits=("hit", "sum"),
                  certified_refs=("certified", "sum"), mean_wall_s=("wall_s", "mean"),
                  mean_cpu_s=("cpu_s", "mean"))
             .reindex(families).reset_index())
    total = {"family": "ALL", "runs": table["runs"].sum(), "mean_gap": per_run["gap"].mean(),
             "max_gap": per_run["gap"].max(), "hits": table["hits"].sum(),
             "certified_refs": table["certified_refs"].sum(),
             "mean_wall_s": per_run["wall_s"].mean(), "mean_cpu_s": per_run["cpu_s"].mean()}
    return pd.concat([table, pd.DataFrame([total])], ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0")
    parser.add_argument("--instances", default="0-29", help="indices per family")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--preset", default="default", choices=["fast", "default", "best"])
    parser.add_argument("--time-per-cluster", type=float, default=None)
    parser.add_argument("--ascent", default="solver", choices=["solver", "glkh"],
                        help="glkh: GLKH's ascent even under a time limit")
    parser.add_argument("--store", default=str(default_store()))
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    seeds = parse_selection(args.seeds, 10_000)
    indices = parse_selection(args.instances, 30)
    families = [f for f in args.families.split(",") if f]
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        parser.error(f"unknown families: {', '.join(unknown)}")
    options = [] if args.preset == "default" else [f"preset={args.preset}"]
    if args.ascent == "glkh":
        options += [f"{key.lower()}={value}" for key, value in GLKH_ASCENT.items()]
    spec = SolverSpec.parse(":".join(["lkh", *options]))
    budget = BudgetSpec(time_per_cluster=args.time_per_cluster)
    config_hash = spec.config_hash()  # the code as the sweep starts (it hashes the files)
    with Store(args.store) as store:
        if not args.report_only:
            instances = [i for f in families for i in load_collection(f, _selection(indices))]
            run_sweep(Sweep(instances, [spec], seeds, [budget]), store)
        per_run = per_run_table(store, spec, config_hash, budget, seeds, indices, families)
    per_family = per_family_table(per_run, families)
    out = results_dir() / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    stem = "_".join(["lkh_families",
                     *([args.preset] if args.preset != "default" else []),
                     *([f"tpc{args.time_per_cluster:g}"] if args.time_per_cluster else []),
                     *(["glkh_ascent"] if args.ascent == "glkh" else [])])
    per_run.to_csv(out / f"{stem}_runs.csv", index=False, float_format="%.6g")
    per_family.to_csv(out / f"{stem}.csv", index=False, float_format="%.6g")
    with pd.option_context("display.width", 200):
        print(per_family.to_string(index=False, float_format="%.4g"))
    total = per_family.iloc[-1]
    print(f"\n{spec.label} at {budget.label} on {len(families)} families x instances "
          f"{args.instances} x seeds {args.seeds} ({int(total['runs'])} runs): mean gap to the best stored "
          f"{total['mean_gap']:.4f}% (max {total['max_gap']:.3f}%), hits {int(total['hits'])}; "
          f"mean time per run {total['mean_wall_s']:.2f} s wall, {total['mean_cpu_s']:.2f} s CPU")


if __name__ == "__main__":
    main()
