"""alns (or memetic) of several source trees, and optionally the C++ GLNS, run in turn.

A timed A/B on a 2-core machine is only fair when nothing runs beside it, and the machine's
speed drifts over minutes.  So every variant gets one persistent process (imports and numba
compilation done once, untimed), and each (instance, seed) runs on every variant in turn,
``--repeats`` times; a run's CPU time is the minimum over its repeats.  Default mode, each
solver's own stopping rule.  A variant is a source tree (a ``git worktree`` of another commit):
its process imports ``gtspbench`` and ``solvers`` from there.

    git worktree add /tmp/before HEAD~3
    .venv/bin/python benchmarks/alns_ab.py --variant now=. --variant before=/tmp/before \\
        --glns-cpp /opt/glns-cpp/build/glns --repeats 2
    .venv/bin/python benchmarks/alns_ab.py --solver memetic --variant now=. --variant before=/tmp/before
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from gtspbench.instance import Instance
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.paths import gtsplib_dir

INSTANCES = "31pr152,40d198,45tsp225,53gil262,60pr299,64lin318,80rd400,89pcb442,107att532,131p654"


def serve(solver_name: str, folder: Path) -> None:
    """Read 'NAME SEED' lines; solve; print 'cost cpu_s' (this tree's code: the variant's
    ``PYTHONPATH`` puts its ``gtspbench`` and ``solvers`` first)."""
    from gtspbench.registry import get
    from gtspbench.solver_api import Budget
    from solvers.alns.modes import parameters
    from solvers.alns.search import run_search

    def solve(inst, seed: int) -> float:
        if solver_name == "alns":
            return run_search(inst, parameters("default", inst.m), seed, 1e9).cost
        return get(solver_name).solve(inst, Budget(), seed).cost

    solve(read_gtsplib(folder / "11eil51.gtsp"), 0)  # compile or load every kernel
    print("ready", flush=True)
    instances: dict[str, Instance] = {}
    for line in sys.stdin:
        name, seed = line.split()
        if name not in instances:
            instances[name] = read_gtsplib(folder / f"{name}.gtsp")
        inst = instances[name]
        start = time.process_time()
        cost = solve(inst, int(seed))
        print(f"{cost} {time.process_time() - start}", flush=True)


def run_glns_cpp(program: str, path: Path, inst: Instance, seed: str) -> tuple[float, float]:
    """(cost, child CPU s) of one default-mode run of the C++ GLNS; its tour is read and
    validated as the ``command`` solver does, and its cost recomputed."""
    from solvers.command import read_tour_file

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "tour.txt"
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(
            [program, str(path), "-mode=default", f"-seed={seed}", "-verbose=0", f"-output={out}"],
            check=True,
            capture_output=True,
        )
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        tour = read_tour_file(out, inst.n)
    inst.validate(tour)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return inst.tour_cost(tour), cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL=TREE")
    ap.add_argument("--solver", default="alns", help="alns or any registered solver")
    ap.add_argument("--glns-cpp", help="the C++ GLNS binary: a row of its own")
    ap.add_argument("--instances", default=INSTANCES)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--dir", default=str(gtsplib_dir()), help="folder of the .gtsp files")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    folder = Path(args.dir)
    if args.serve:
        serve(args.solver, folder)
        return
    procs = {}
    for spec in args.variant:
        label, tree = spec.split("=", 1)
        env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve()))
        procs[label] = subprocess.Popen(
            [sys.executable, __file__, "--serve", "--solver", args.solver, "--dir", str(folder)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        assert procs[label].stdout.readline().strip() == "ready"
    labels = list(procs) + (["glns-cpp"] if args.glns_cpp else [])
    best: dict[tuple[str, str, str], tuple[float, float]] = {}
    names, seeds = args.instances.split(","), args.seeds.split(",")
    for name in names:
        path = folder / f"{name}.gtsp"
        inst = read_gtsplib(path)
        for seed in seeds:
            for _ in range(args.repeats):
                for label in labels:
                    if label == "glns-cpp":
                        cost, cpu = run_glns_cpp(args.glns_cpp, path, inst, seed)
                    else:
                        procs[label].stdin.write(f"{name} {seed}\n")
                        procs[label].stdin.flush()
                        cost, cpu = map(float, procs[label].stdout.readline().split())
                    key = (label, name, seed)
                    best[key] = (cost, min(cpu, best.get(key, (cost, float("inf")))[1]))
    for p in procs.values():
        p.stdin.close()
    per = defaultdict(list)
    for (label, name, _), value in best.items():
        per[label, name].append(value)
    print("CPU s per run (mean over seeds of the fastest repeat) and mean cost")
    print("| instance | " + " | ".join(labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    total = dict.fromkeys(labels, 0.0)
    for name in names:
        cells = []
        for label in labels:
            runs = per[label, name]
            total[label] += sum(cpu for _, cpu in runs)
            cells.append(
                f"{sum(cpu for _, cpu in runs) / len(runs):.3f} ({sum(cost for cost, _ in runs) / len(runs):.1f})"
            )
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(f"| **{len(names) * len(seeds)} runs** | " + " | ".join(f"**{total[label]:.2f}**" for label in labels) + " |")


if __name__ == "__main__":
    main()
