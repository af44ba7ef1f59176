"""Limit-keeping at tight wall-clock limits, in process (Solver.solve's own wall time).

Each solver is warmed up once, then solved ``--repeats`` times per limit and instance,
interleaved (solver A, B, ... per repeat) so machine load hits all alike.  Prints, per solver
and limit, the median and maximum of wall / limit, the bound t + max(1 ms, 5% t) as a ratio,
and how many solves had a tour.

    PYTHONPATH=. python benchmarks/tight_limits.py --solvers insertion,lkh,alns,memetic,pyvrp,ortools \
        --families n100-m20,n200-m40 --limits 0.002,0.005,0.01,0.02,0.05,0.1 --repeats 3
"""

from __future__ import annotations

import argparse
import os
import statistics

from gtspbench import registry
from gtspbench.instances.families import generate
from gtspbench.solver_api import Budget


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--solvers", default="insertion,lkh,alns,memetic,pyvrp,ortools")
    ap.add_argument("--families", default="n100-m20,n200-m40")
    ap.add_argument("--instance", type=int, default=0)
    ap.add_argument("--limits", default="0.002,0.005,0.01,0.02,0.05,0.1")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    solvers = {name: registry.solver_class(name)() for name in args.solvers.split(",")}
    for s in solvers.values():
        s.warm_up()
    limits = [float(x) for x in args.limits.split(",")]
    print(f"load {os.getloadavg()[0]:.2f}")
    for fam in args.families.split(","):
        inst = generate(fam, args.instance)
        for t in limits:
            walls: dict[str, list[float]] = {n: [] for n in solvers}
            tours: dict[str, int] = {n: 0 for n in solvers}
            for _ in range(args.repeats):
                for name, s in solvers.items():
                    sol = s.solve(inst, Budget(time_limit=t), 0)
                    walls[name].append(sol.wall_s / t)
                    tours[name] += sol.tour is not None
                    if sol.status.value == "failed":
                        print("  FAILED", name, sol.message)
            bound = (t + max(0.001, 0.05 * t)) / t
            for name in solvers:
                w = walls[name]
                flag = "" if statistics.median(w) <= bound else "  OVER"
                print(
                    f"{fam} t={t * 1000:g}ms {name:10s} median {statistics.median(w):6.2f} "
                    f"max {max(w):6.2f} (bound {bound:.2f}) tours {tours[name]}/{args.repeats}{flag}"
                )
    print(f"load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
