"""Quality bar of the ``lkh`` solver: every symmetric GTSPLIB instance with at most 200 vertices.

GLKH (Helsgaun 2015) reaches the best-known value on every one of them; ``lkh`` runs GLKH's
method on elkai's LKH-3.  Runs go through the harness runner into the shared store (resumable;
they feed the references), with the solver's own stopping rule (budget "default").

Gaps are given against:
- ``bks``: best-known costs from GLNS's benchmark spreadsheet (frozen copy published with
  glns-cpp, docs/benchmark-2026-09-14/reference.csv), which covers the instances from
  31pr152 up; blank below;
- ``ref``: the best cost any gtspbench solver stored for the instance (lkh included),
  ``certified`` where the exact solver proved it optimal.

    nice .venv/bin/python benchmarks/lkh_gtsplib.py --seeds 0-2
    nice .venv/bin/python benchmarks/lkh_gtsplib.py --seeds 0-2 --preset best --report-only

Writes results/benchmarks/lkh_gtsplib_runs.csv (one row per run),
results/benchmarks/lkh_gtsplib.csv (one row per instance, then a row "ALL") and
results/benchmarks/lkh_gtsplib_best.csv: the best cost any stored lkh run (any preset,
budget or code version) found on each GTSPLIB file, for others to compare with.
"""
from __future__ import annotations

import argparse
import os

import pandas as pd

from gtspbench.best_known import GTSPLIB_BEST_KNOWN
from gtspbench.collections import GTSPLIB, gtsplib_files, parse_selection
from gtspbench.gtsplib import read_gtsplib
from gtspbench.paths import default_store, results_dir
from gtspbench.references import references
from gtspbench.runner import SolverSpec, Sweep, run_sweep
from gtspbench.store import Store

HIT_RTOL = 1e-9
MAX_VERTICES = 200


def per_run_table(store: Store, spec: SolverSpec, config_hash: str, seeds: list[int],
                  names: dict[str, str]) -> pd.DataFrame:
    runs = store.runs([GTSPLIB])
    refs = references(runs)
    mine = runs[(runs["solver"] == spec.label) & (runs["config_hash"] == config_hash)
                & (runs["budget"] == "default")
                & runs["seed"].isin(seeds) & runs["instance"].isin(names)].copy()
    mine = mine.join(refs[["ref", "ref_solver", "certified"]], on=["family", "instance"])
    mine["file"] = mine["instance"].map(names)
    mine["bks"] = mine["file"].map(GTSPLIB_BEST_KNOWN).astype(float)
    for ref in ("bks", "ref"):
        mine[f"gap_{ref}"] = 100.0 * (mine["cost"] - mine[ref]) / mine[ref]
        mine[f"hit_{ref}"] = mine["cost"] <= mine[ref] * (1 + HIT_RTOL)
    mine["m"] = mine["m"].astype(int)
    return mine[["file", "instance", "n", "m", "seed", "status", "cost", "bks", "gap_bks",
                 "hit_bks", "ref", "ref_solver", "certified", "gap_ref", "hit_ref", "wall_s",
                 "cpu_s"]].sort_values(["n", "file", "seed"])


def per_instance_table(per_run: pd.DataFrame) -> pd.DataFrame:
    table = (per_run.groupby("file", sort=False)
             .agg(n=("n", "first"), m=("m", "first"), runs=("cost", "size"),
                  best=("cost", "min"), mean_cost=("cost", "mean"), bks=("bks", "first"),
                  ref=("ref", "first"), certified=("certified", "first"),
                  mean_gap_ref=("gap_ref", "mean"), hits_ref=("hit_ref", "sum"),
                  hits_bks=("hit_bks", "sum"), mean_wall_s=("wall_s", "mean"),
                  mean_cpu_s=("cpu_s", "mean"))
             .reset_index())
    total = {"file": "ALL", "n": table["n"].sum(), "m": table["m"].sum(),
             "runs": table["runs"].sum(), "hits_ref": table["hits_ref"].sum(),
             "hits_bks": table["hits_bks"].sum(), "mean_gap_ref": table["mean_gap_ref"].mean(),
             "mean_wall_s": table["mean_wall_s"].mean(), "mean_cpu_s": table["mean_cpu_s"].mean()}
    return pd.concat([table, pd.DataFrame([total])], ignore_index=True)


def best_lkh_costs(store: Store) -> pd.DataFrame:
    runs = store.runs([GTSPLIB])
    runs = runs[(runs["solver_name"] == "lkh") & runs["cost"].notna()]
    best = runs.sort_values("cost").groupby("instance", sort=False).first().reset_index()
    return best[["instance", "n", "m", "cost", "solver", "seed", "budget", "wall_s"]].sort_values(
        ["n", "instance"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-2", help="seed range, e.g. 0,1,2 or 0-9")
    parser.add_argument("--preset", default="default", choices=["fast", "default", "best"])
    parser.add_argument("--store", default=str(default_store()))
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    seeds = parse_selection(args.seeds, 10_000)
    files = gtsplib_files(max_vertices=MAX_VERTICES, symmetric=True)
    instances = [read_gtsplib(p) for p in files]
    names = {inst.name: p.stem for inst, p in zip(instances, files)}
    spec = SolverSpec.parse("lkh" if args.preset == "default" else f"lkh:preset={args.preset}")
    config_hash = spec.config_hash()  # the code as the sweep starts (it hashes the files)
    with Store(args.store) as store:
        if not args.report_only:
            run_sweep(Sweep(instances, [spec], seeds), store)
        per_run = per_run_table(store, spec, config_hash, seeds, names)
        best = best_lkh_costs(store)
    per_instance = per_instance_table(per_run)
    out = results_dir() / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    stem = "lkh_gtsplib" if args.preset == "default" else f"lkh_gtsplib_{args.preset}"
    per_run.to_csv(out / f"{stem}_runs.csv", index=False, float_format="%.6g")
    per_instance.to_csv(out / f"{stem}.csv", index=False, float_format="%.6g")
    best.to_csv(out / "lkh_gtsplib_best.csv", index=False, float_format="%.10g")
    with pd.option_context("display.width", 200, "display.max_rows", 200):
        print(per_instance.to_string(index=False, float_format="%.4g"))
    total = per_instance.iloc[-1]
    print(f"\n{spec.label}, {len(files)} symmetric GTSPLIB instances <= {MAX_VERTICES} vertices x "
          f"seeds {args.seeds} ({int(total['runs'])} runs): hits of the best stored "
          f"{int(total['hits_ref'])}, mean gap {total['mean_gap_ref']:.4f}%; hits of the "
          f"published best-known {int(total['hits_bks'])} of "
          f"{int(per_run['bks'].notna().sum())}; mean time per run {total['mean_wall_s']:.2f} s "
          f"wall, {total['mean_cpu_s']:.2f} s CPU")


if __name__ == "__main__":
    main()
