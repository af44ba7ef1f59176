"""MMFL's decode settings as points on the time axis: batch-1 latency against batch-30
throughput, with the device and torch's thread count recorded (CUDA when present).

Batch 1 is how the sweep runs a neural solver (``solve``: one instance, everything from the
instance to its tour timed); batch 30 is the paper's unit (``solve_many`` in one padded batch
of 30, its time over 30 instances).  Interleaved per setting, so load hits both alike.

    nice .venv/bin/python benchmarks/mmfl_latency_throughput.py --families n100-m20 \
        --settings greedy-x1,greedy-x8,sample16-x8 --instances 30

Writes results/scratch/benchmarks/mmfl_latency_throughput.csv (not committed: a measurement
of this machine, not a result of the stored runs).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import pandas as pd
import torch

from gtspbench.instances.families import generate
from gtspbench.registry import solver_class
from gtspbench.solver_api import Budget

SETTINGS = {
    "greedy-x1": {"mode": "greedy", "augment": 1},
    "greedy-x8": {"mode": "greedy", "augment": 8},
    "sample16-x8": {"mode": "sample", "samples": 16, "augment": 8},
    "sample64-x8": {"mode": "sample", "samples": 64, "augment": 8},
    "sample256-x8": {"mode": "sample", "samples": 256, "augment": 8},
}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--solver", default="mmfl")
    ap.add_argument("--families", default="n100-m20,n200-m40")
    ap.add_argument("--settings", default="greedy-x1,greedy-x8,sample16-x8")
    ap.add_argument("--instances", type=int, default=30)
    ap.add_argument("--batch1", type=int, default=10, help="instances timed one at a time")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (the sweep's: 1)")
    ap.add_argument("--out", type=Path, default=Path("results/scratch/benchmarks/mmfl_latency_throughput.csv"))
    args = ap.parse_args()
    rows = []
    for setting in args.settings.split(","):
        solver = solver_class(args.solver)(batch_size=args.instances, threads=args.threads, **SETTINGS[setting])
        solver.warm_up()
        for fam in args.families.split(","):
            insts = [generate(fam, i) for i in range(args.instances)]
            walls = [solver.solve(inst, Budget(), 0).wall_s for inst in insts[: args.batch1]]
            start = time.perf_counter()
            batch = solver.solve_many(insts, Budget(), 0)
            batch_wall = time.perf_counter() - start
            rows.append(
                {
                    "solver": args.solver,
                    "setting": setting,
                    "family": fam,
                    "device": batch[0].metadata.get("device"),
                    "torch_threads": torch.get_num_threads(),
                    "load_1min": round(os.getloadavg()[0], 2),
                    "batch1_instances": len(walls),
                    "batch1_median_s": statistics.median(walls),
                    "batch30_instances": len(insts),
                    "batch30_wall_s": batch_wall,
                    "batch30_per_instance_s": batch_wall / len(insts),
                    "mean_cost_batch30": statistics.fmean(s.cost for s in batch),
                }
            )
            print(rows[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(args.out, index=False, float_format="%.5f")
    return 0


if __name__ == "__main__":
    sys.exit(main())
