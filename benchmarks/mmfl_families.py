"""Obj of mmfl, mmfl-nofusion and pomo on the 13 families, each dataset solved in one batch.

    OMP_NUM_THREADS=1 nice .venv/bin/python benchmarks/mmfl_families.py --instances 30

Writes results/benchmarks/mmfl_families_runs.csv (one row per instance) and
results/benchmarks/mmfl_families.csv (per solver and family: mean Obj, dataset wall time, the
model used, the mean gap to the shared store's references when it has them).  Timings on a
shared CPU are contended: they say what this machine did, not what the method costs.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd
import torch

from gtspbench.families import FAMILIES, generate
from gtspbench.registry import get


def references(store: Path) -> pd.DataFrame | None:
    """The shared store's best cost per (family, instance), or None."""
    if not store.exists():
        return None
    try:
        from gtspbench.references import references as refs
        from gtspbench.store import Store

        return refs(Store(store).runs())
    except Exception as exc:  # the store is someone else's: report, do not fail
        print(f"no references from {store}: {exc}", file=sys.stderr)
        return None


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--solvers", default="mmfl,mmfl-nofusion,pomo")
    ap.add_argument("--families", default=",".join(FAMILIES))
    ap.add_argument("--instances", type=int, default=30)
    ap.add_argument("--augment", type=int, default=8)
    ap.add_argument("--store", type=Path, default=Path("results/gtspbench.sqlite"))
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks/mmfl_families.csv"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    rows = []
    for name in args.solvers.split(","):
        solver = get(name, augment=args.augment, batch_size=args.instances)
        solver.warm_up()
        for fam in args.families.split(","):
            insts = [generate(fam, i) for i in range(args.instances)]
            t0 = time.perf_counter()
            sols = solver.solve_many(insts)
            wall = time.perf_counter() - t0
            for inst, sol in zip(insts, sols):
                rows.append({"solver": name, "family": fam, "instance": inst.name,
                             "status": sol.status.value, "cost": sol.cost,
                             "model": sol.metadata.get("model"),
                             "instances_seen": sol.metadata.get("model_instances_seen"),
                             "dataset_wall_s": wall})
            print(f"{name:14s} {fam:10s} obj {pd.Series([s.cost for s in sols]).mean():.4f} "
                  f"{wall:6.1f} s", flush=True)
    runs = pd.DataFrame(rows)
    refs = references(args.store)
    if refs is not None and not refs.empty:
        runs = runs.join(refs[["ref"]], on=["family", "instance"])
        runs["gap"] = 100 * (runs["cost"] - runs["ref"]) / runs["ref"]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    runs.to_csv(args.out.with_name(args.out.stem + "_runs.csv"), index=False)
    agg = {"obj": ("cost", "mean"), "ok": ("status", lambda s: int((s == "ok").sum())),
           "dataset_wall_s": ("dataset_wall_s", "first"), "model": ("model", "first"),
           "instances_seen": ("instances_seen", "first")}
    if "gap" in runs:
        agg["gap_vs_store_ref"] = ("gap", "mean")
    table = runs.groupby(["solver", "family"], sort=False).agg(**agg).reset_index()
    table.to_csv(args.out, index=False, float_format="%.4f")
    print(table.to_string(index=False, float_format=lambda x: f"{x:.4f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
