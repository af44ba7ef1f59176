"""Quality bar of the ``alns`` solver (GLNS): the 45 GTSPLIB instances from 31pr152 to 217vm1084.

The instance set and the best-known costs are GLNS's benchmark, shared with the memetic
benchmark (``benchmarks/memetic_gtsplib.py``: 48 files of ../shared/gtsplib have 31..217
clusters and at most 1,100 vertices; GLNS's set leaves out 49usa1097, 200C1k.0, 200E1k.0).
Runs use GLNS's own stopping rule in the chosen mode (budget "default": no time limit beyond
the mode's max_time), go through the harness runner into the shared store (resumable, and
they feed the references).  The tables use the latest stored configuration of alns (code
fingerprint, options), as the project's reports do.

Gaps are given against two references:
- ``bks``: GLNS's best-known costs (frozen copy published with glns-cpp,
  docs/benchmark-2026-09-14/reference.csv);
- ``ref``: the best cost any gtspbench solver stored for the instance (alns included).
The anchor, GLNS.jl in default mode (same source, 10 runs each on an Apple M4 Pro): mean gap
0.048% to bks, 339 of 450 runs at bks, 0.08 s (31pr152) to 20 s (212u1060) per run.

    nice .venv/bin/python benchmarks/alns_gtsplib.py --seeds 0,1,2
    nice .venv/bin/python benchmarks/alns_gtsplib.py --seeds 0-9 --report-only

Writes results/benchmarks/alns_gtsplib_runs.csv (one row per run) and
results/benchmarks/alns_gtsplib.csv (one row per instance, and a last row "ALL").
"""
from __future__ import annotations

import argparse
import json
import os

import pandas as pd
from memetic_gtsplib import HIT_RTOL, benchmark_files

from gtspbench.best_known import GTSPLIB_BEST_KNOWN
from gtspbench.collections import GTSPLIB, parse_selection
from gtspbench.gtsplib import read_gtsplib
from gtspbench.paths import default_store, results_dir
from gtspbench.references import references
from gtspbench.reports import latest_configuration
from gtspbench.runner import SolverSpec, Sweep, run_sweep
from gtspbench.store import Store

SOLVER = "alns"


def file_stem(name: str, stems: list[str]) -> str | None:
    """The file stem (a key of GTSPLIB_BEST_KNOWN) of a stored instance name: older runs carry the
    file's NAME field (40kroA200, 113pa561.tsp), newer ones the stem (40kroa200)."""
    key = name.lower().removesuffix(".tsp")
    return next((s for s in stems if s.lower() == key), None)


def per_run_table(store: Store, spec: SolverSpec, seeds: list[int],
                  stems: list[str]) -> pd.DataFrame:
    runs = store.runs([GTSPLIB])
    refs = references(runs)
    mine = latest_configuration(runs[(runs["solver"] == spec.label)
                                     & (runs["budget"] == "default")])
    mine = mine.assign(instance=mine["instance"].map(lambda name: file_stem(name, stems)))
    mine = mine[mine["seed"].isin(seeds) & mine["instance"].notna()]
    refs = refs.reset_index()
    refs["instance"] = refs["instance"].map(lambda name: file_stem(name, stems))
    refs = refs.dropna(subset="instance").groupby(["family", "instance"]).agg(
        ref=("ref", "min"), ref_solver=("ref_solver", "first"))
    mine = mine.join(refs[["ref", "ref_solver"]], on=["family", "instance"])
    mine["bks"] = mine["instance"].map(GTSPLIB_BEST_KNOWN).astype(float)
    for ref in ("bks", "ref"):
        mine[f"gap_{ref}"] = 100.0 * (mine["cost"] - mine[ref]) / mine[ref]
        mine[f"hit_{ref}"] = mine["cost"] <= mine[ref] * (1 + HIT_RTOL)
    meta = mine["metadata"].map(json.loads)
    mine["iterations"] = meta.map(lambda d: d.get("iterations"))
    mine["stopped_by"] = meta.map(lambda d: d.get("stopped_by"))
    mine["m"] = mine["m"].astype(int)
    return mine[["instance", "n", "m", "seed", "status", "cost", "bks", "gap_bks", "hit_bks",
                 "ref", "ref_solver", "gap_ref", "hit_ref", "wall_s", "cpu_s", "iterations",
                 "stopped_by"]].sort_values(["n", "instance", "seed"])


def per_instance_table(per_run: pd.DataFrame) -> pd.DataFrame:
    table = (per_run.groupby("instance", sort=False)
             .agg(n=("n", "first"), m=("m", "first"), runs=("cost", "size"),
                  bks=("bks", "first"), ref=("ref", "first"), ref_solver=("ref_solver", "first"),
                  best=("cost", "min"), mean_cost=("cost", "mean"),
                  mean_gap_bks=("gap_bks", "mean"), hits_bks=("hit_bks", "sum"),
                  mean_gap_ref=("gap_ref", "mean"), hits_ref=("hit_ref", "sum"),
                  mean_wall_s=("wall_s", "mean"), mean_cpu_s=("cpu_s", "mean"),
                  mean_iterations=("iterations", "mean"))
             .reset_index())
    total = {"instance": "ALL", "n": table["n"].sum(), "m": table["m"].sum(),
             "runs": table["runs"].sum(), "hits_bks": table["hits_bks"].sum(),
             "hits_ref": table["hits_ref"].sum(),
             "mean_gap_bks": table["mean_gap_bks"].mean(),
             "mean_gap_ref": table["mean_gap_ref"].mean(),
             "mean_wall_s": table["mean_wall_s"].mean(),
             "mean_cpu_s": table["mean_cpu_s"].mean(),
             "mean_iterations": table["mean_iterations"].mean()}
    return pd.concat([table, pd.DataFrame([total])], ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9", help="seed range, e.g. 0,1,2 or 0-9")
    parser.add_argument("--mode", default="default", choices=("fast", "default", "slow"))
    parser.add_argument("--instances", help="a comma list of names (default: all 45)")
    parser.add_argument("--store", default=str(default_store()))
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    seeds = parse_selection(args.seeds, 10_000)
    files = benchmark_files()
    if args.instances:
        wanted = set(args.instances.split(","))
        files = [p for p in files if p.stem in wanted]
    stems = [p.stem for p in files]
    spec = SolverSpec.parse(SOLVER if args.mode == "default" else f"{SOLVER}:mode={args.mode}")
    with Store(args.store) as store:
        if not args.report_only:
            run_sweep(Sweep([read_gtsplib(p) for p in files], [spec], seeds), store,
                      progress=not args.no_progress)
        per_run = per_run_table(store, spec, seeds, stems)
    per_instance = per_instance_table(per_run)
    suffix = "" if args.mode == "default" else f"_{args.mode}"
    out = results_dir() / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    per_run.to_csv(out / f"alns_gtsplib{suffix}_runs.csv", index=False, float_format="%.6g")
    per_instance.to_csv(out / f"alns_gtsplib{suffix}.csv", index=False, float_format="%.6g")
    with pd.option_context("display.width", 220, "display.max_rows", 100):
        print(per_instance.drop(columns=["ref_solver"]).to_string(index=False,
                                                                  float_format="%.4g"))
    total = per_instance.iloc[-1]
    print(f"\nalns {args.mode}, {len(per_instance) - 1} instances x seeds {args.seeds} "
          f"({int(total['runs'])} runs): mean gap to bks {total['mean_gap_bks']:.4f}%, hits "
          f"{int(total['hits_bks'])}; mean gap to the best stored {total['mean_gap_ref']:.4f}%, "
          f"hits {int(total['hits_ref'])}; mean time per run {total['mean_wall_s']:.2f} s wall, "
          f"{total['mean_cpu_s']:.2f} s CPU")


if __name__ == "__main__":
    main()
