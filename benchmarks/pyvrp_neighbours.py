"""Why ``pyvrp`` widens PyVRP's granular neighbourhood: gap by neighbourhood size, same budget.

For each instance the settings run back to back (so they share the machine's load) at 1 s per
20 clusters, seed 0; gaps are to the best cost in the shared store.  Settings: PyVRP's default
50 neighbours, ``k`` n/m neighbours for k in 10, 20, 30, and all vertices.

    OMP_NUM_THREADS=1 nice .venv/bin/python benchmarks/pyvrp_neighbours.py

writes ``results/benchmarks/pyvrp_neighbours.csv`` (one row per instance and setting) and
prints the mean gap per collection and setting.
"""
from __future__ import annotations

import argparse
import math

import pandas as pd

from gtspbench.collections import load_collection
from gtspbench.instance import Instance
from gtspbench.references import references
from gtspbench.solver_api import Budget
from gtspbench.store import Store
from solvers.pyvrp_groups import PYVRP_DEFAULT_NEIGHBOURS, PyVRPSolver

COLLECTIONS = (("n200-m40", "0-4"), ("n150-m30", "0-4"), ("small", "0-4"),
               ("gtsplib", "20gr96,22pr107,24gr120,28gr137,30kroA150,32u159,35si175,"
                           "36brg180,39rat195,40d198"))
TIME_PER_CLUSTER = 0.05


def settings(inst: Instance) -> dict[str, int]:
    """Neighbourhood sizes to compare on ``inst``."""
    out = {"pyvrp-default": PYVRP_DEFAULT_NEIGHBOURS}
    for k in (10, 20, 30):
        out[f"k{k}"] = max(PYVRP_DEFAULT_NEIGHBOURS, math.ceil(k * inst.n / inst.m))
    out["all"] = inst.n
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", default="results/gtspbench.sqlite")
    parser.add_argument("--out", default="results/benchmarks/pyvrp_neighbours.csv")
    args = parser.parse_args()
    with Store(args.store) as store:
        refs = references(store.runs())
    rows = []
    for family, selection in COLLECTIONS:
        for inst in load_collection(family, selection):
            ref = refs.loc[(inst.family, inst.name), "ref"]
            budget = Budget(time_limit=round(TIME_PER_CLUSTER * inst.m, 6))
            for label, k in settings(inst).items():
                sol = PyVRPSolver(num_neighbours=k).solve(inst, budget, 0)
                iters = sum(r["iterations"] for r in sol.metadata.get("runs", []))
                rows.append({"family": inst.family, "instance": inst.name, "n": inst.n,
                             "m": inst.m, "setting": label, "num_neighbours": k,
                             "status": sol.status.value, "cost": sol.cost, "ref": ref,
                             "gap": 100 * (sol.cost - ref) / ref if sol.cost is not None else None,
                             "iterations": iters, "wall_s": sol.wall_s, "cpu_s": sol.cpu_s})
            print(inst.name, " ".join(f"{r['setting']}={r['gap']:.2f}" for r in rows[-5:]),
                  flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(args.out, index=False, float_format="%.6f")
    print(table.pivot_table(index="family", columns="setting", values="gap", aggfunc="mean")
          .round(3).to_string())


if __name__ == "__main__":
    main()
