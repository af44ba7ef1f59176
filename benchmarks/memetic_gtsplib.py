"""Quality bar of the ``memetic`` solver: the 45 GTSPLIB instances from 31pr152 to 217vm1084.

The set is GLNS's benchmark (Smith and Imeson 2017): the files of ../shared/gtsplib with 31 to
217 clusters and at most 1,100 vertices, less the three that GLNS's set leaves out
(49usa1097, 200C1k.0, 200E1k.0: 48 files match the rule, 45 remain).  Each run uses the
solver's own stopping rule (budget "default"); runs go through the harness runner into the
shared store, so they are resumable and feed the references.

Gaps are given against two references:
- ``bks``: the best-known costs of GLNS's benchmark spreadsheet (frozen copy published with
  glns-cpp, docs/benchmark-2026-09-14/reference.csv);
- ``ref``: the best cost any gtspbench solver stored for the instance (memetic included).
If ``alns`` rows with the default budget are in the store, its gap and time on the same
instances and seeds are printed alongside (timings of runs taken at different times on a
shared machine: compare CPU seconds rather than wall seconds).

    nice .venv/bin/python benchmarks/memetic_gtsplib.py --seeds 0,1,2
    nice .venv/bin/python benchmarks/memetic_gtsplib.py --seeds 0-9 --report-only

Writes results/benchmarks/memetic_gtsplib_runs.csv (one row per run) and
results/benchmarks/memetic_gtsplib.csv (one row per instance, and a last row "ALL").
"""
from __future__ import annotations

import argparse
import json
import os
import re

import pandas as pd

from gtspbench.best_known import GTSPLIB_BEST_KNOWN
from gtspbench.collections import GTSPLIB, gtsplib_files, parse_selection
from gtspbench.gtsplib import read_gtsplib
from gtspbench.paths import default_store, results_dir
from gtspbench.references import references
from gtspbench.runner import SolverSpec, Sweep, run_sweep
from gtspbench.store import Store

OUTSIDE_GLNS_SET = ("49usa1097", "200C1k.0", "200E1k.0")
SOLVER = "memetic"
HIT_RTOL = 1e-9


def benchmark_files() -> list:
    """The 45 files, ordered by vertices; checks the rule and the count."""
    matching = [p for p in gtsplib_files(max_vertices=1100)
                if 31 <= int(re.match(r"\d+", p.stem).group()) <= 217]
    assert len(matching) == 48, f"{len(matching)} files match the 31..217 / 1,100 rule"
    files = [p for p in matching if p.stem not in OUTSIDE_GLNS_SET]
    assert sorted(p.stem for p in files) == sorted(GTSPLIB_BEST_KNOWN), "not GLNS's 45 instances"
    return files


def per_run_table(store: Store, seeds: list[int], bks: dict[str, float]) -> pd.DataFrame:
    """Every memetic default-budget run of the instances in ``bks`` (instance name -> best
    known) with the chosen seeds, with its gaps."""
    names = list(bks)
    runs = store.runs([GTSPLIB])
    refs = references(runs)
    mine = runs[(runs["solver"] == SOLVER) & (runs["budget"] == "default")
                & runs["seed"].isin(seeds) & runs["instance"].isin(names)]
    # a run's identity includes the solver's code fingerprint: keep the latest run of each
    # (instance, seed), i.e. the current code's once a sweep with it has finished
    mine = mine.sort_values("id").drop_duplicates(["instance", "seed"], keep="last")
    mine = mine.join(refs[["ref", "ref_solver"]], on=["family", "instance"])
    mine["bks"] = mine["instance"].map(bks).astype(float)
    for ref in ("bks", "ref"):
        mine[f"gap_{ref}"] = 100.0 * (mine["cost"] - mine[ref]) / mine[ref]
        mine[f"hit_{ref}"] = mine["cost"] <= mine[ref] * (1 + HIT_RTOL)
    meta = mine["metadata"].map(json.loads)
    mine["generations"] = meta.map(lambda d: d.get("generations"))
    mine["stopped_by"] = meta.map(lambda d: d.get("stopped_by"))
    mine["m"] = mine["m"].astype(int)
    return mine[["instance", "n", "m", "seed", "config_hash", "status", "cost", "bks", "gap_bks", "hit_bks",
                 "ref", "ref_solver", "gap_ref", "hit_ref", "wall_s", "cpu_s", "generations",
                 "stopped_by"]].sort_values(["n", "instance", "seed"])


def per_instance_table(per_run: pd.DataFrame) -> pd.DataFrame:
    table = (per_run.groupby("instance", sort=False)
             .agg(n=("n", "first"), m=("m", "first"), runs=("cost", "size"),
                  bks=("bks", "first"), ref=("ref", "first"), ref_solver=("ref_solver", "first"),
                  best=("cost", "min"), mean_cost=("cost", "mean"),
                  mean_gap_bks=("gap_bks", "mean"), hits_bks=("hit_bks", "sum"),
                  mean_gap_ref=("gap_ref", "mean"), hits_ref=("hit_ref", "sum"),
                  mean_wall_s=("wall_s", "mean"), mean_cpu_s=("cpu_s", "mean"),
                  mean_generations=("generations", "mean"))
             .reset_index())
    total = {"instance": "ALL", "n": table["n"].sum(), "m": table["m"].sum(),
             "runs": table["runs"].sum(), "hits_bks": table["hits_bks"].sum(),
             "hits_ref": table["hits_ref"].sum(),
             "mean_gap_bks": table["mean_gap_bks"].mean(),
             "mean_gap_ref": table["mean_gap_ref"].mean(),
             "mean_wall_s": table["mean_wall_s"].mean(),
             "mean_cpu_s": table["mean_cpu_s"].mean(),
             "mean_generations": table["mean_generations"].mean()}
    return pd.concat([table, pd.DataFrame([total])], ignore_index=True)


def alns_line(store: Store, per_run: pd.DataFrame) -> str:
    """alns default mode on the instances and seeds both solvers ran (same runs only)."""
    runs = store.runs([GTSPLIB], ["alns"])
    runs = runs[(runs["budget"] == "default") & runs["cost"].notna()]
    both = runs.merge(per_run[["instance", "seed", "bks", "cost", "wall_s", "cpu_s"]],
                      on=["instance", "seed"], suffixes=("", "_memetic"))
    if both.empty:
        return "alns default mode: no runs of these instances and seeds stored yet"
    both["gap"] = 100.0 * (both["cost"] - both["bks"]) / both["bks"]
    both["gap_memetic"] = 100.0 * (both["cost_memetic"] - both["bks"]) / both["bks"]
    per = both.groupby("instance")[["gap", "gap_memetic", "wall_s", "wall_s_memetic", "cpu_s",
                                    "cpu_s_memetic"]].mean().mean()
    return (f"on the {both['instance'].nunique()} instances / {len(both)} (instance, seed) runs "
            f"both solved: alns default mean gap to bks {per['gap']:.4f}%, "
            f"{per['wall_s']:.2f} s wall, {per['cpu_s']:.2f} s CPU per run; memetic "
            f"{per['gap_memetic']:.4f}%, {per['wall_s_memetic']:.2f} s wall, "
            f"{per['cpu_s_memetic']:.2f} s CPU")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9", help="seed range, e.g. 0,1,2 or 0-9")
    parser.add_argument("--instances", help="a comma list of names (default: all 45)")
    parser.add_argument("--store", default=str(default_store()))
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    seeds = parse_selection(args.seeds, 10_000)
    files = benchmark_files()
    if args.instances:
        wanted = set(args.instances.split(","))
        files = [p for p in files if p.stem in wanted]
    instances = [read_gtsplib(p) for p in files]
    # the NAME inside a file may differ from its file name (40kroA200, 113pa561.tsp)
    bks = {inst.name: float(GTSPLIB_BEST_KNOWN[p.stem]) for inst, p in zip(instances, files)}
    with Store(args.store) as store:
        if not args.report_only:
            run_sweep(Sweep(instances, [SolverSpec(SOLVER)], seeds), store)
        per_run = per_run_table(store, seeds, bks)
        per_instance = per_instance_table(per_run)
        alns = alns_line(store, per_run)
    out = results_dir() / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    per_run.to_csv(out / "memetic_gtsplib_runs.csv", index=False, float_format="%.6g")
    per_instance.to_csv(out / "memetic_gtsplib.csv", index=False, float_format="%.6g")
    with pd.option_context("display.width", 200, "display.max_rows", 100):
        print(per_instance.drop(columns=["ref_solver"]).to_string(index=False,
                                                                  float_format="%.4g"))
    total = per_instance.iloc[-1]
    print(f"\nmemetic, {len(instances)} instances x seeds {args.seeds} "
          f"({int(total['runs'])} runs): "
          f"mean gap to bks {total['mean_gap_bks']:.4f}%, hits {int(total['hits_bks'])}; "
          f"mean gap to the best stored {total['mean_gap_ref']:.4f}%, hits "
          f"{int(total['hits_ref'])}; mean time per run {total['mean_wall_s']:.2f} s wall, "
          f"{total['mean_cpu_s']:.2f} s CPU")
    print(alns)
    print("memetic config hashes:", ", ".join(f"{h} ({k} runs)" for h, k in
                                               per_run["config_hash"].value_counts().items()))


if __name__ == "__main__":
    main()
