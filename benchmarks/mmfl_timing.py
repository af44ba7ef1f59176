"""Inference time per instance of mmfl, mmfl-nofusion and pomo at n = 100 and n = 200, the way
the harness calls them: ``solve`` one instance at a time, the model loaded in ``warm_up``.

    OMP_NUM_THREADS=1 nice .venv/bin/python benchmarks/mmfl_timing.py --instances 10

Writes results/benchmarks/mmfl_timing.csv.  One torch thread; a shared, contended CPU.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import pandas as pd
import torch

from gtspbench.families import generate
from gtspbench.registry import get
from gtspbench.solver_api import Budget


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--solvers", default="mmfl,mmfl-nofusion,pomo")
    ap.add_argument("--families", default="n100-m20,n200-m40")
    ap.add_argument("--instances", type=int, default=10)
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks/mmfl_timing.csv"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    rows = []
    for name in args.solvers.split(","):
        for augment in (1, 8):
            solver = get(name, augment=augment)
            solver.warm_up()
            for fam in args.families.split(","):
                walls, cpus = [], []
                for i in range(args.instances):
                    sol = solver.solve(generate(fam, i), Budget(), seed=0)
                    walls.append(sol.wall_s)
                    cpus.append(sol.cpu_s)
                rows.append({"solver": name, "family": fam, "augment": augment,
                             "instances": args.instances,
                             "median_wall_s": statistics.median(walls),
                             "mean_wall_s": statistics.fmean(walls),
                             "mean_cpu_s": statistics.fmean(cpus), "model": sol.metadata["model"]})
                print(rows[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(args.out, index=False, float_format="%.4f")
    return 0


if __name__ == "__main__":
    sys.exit(main())
