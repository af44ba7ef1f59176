"""Runs a probe's solves with the gtspbench of any source tree: ``python probe_worker.py TREE
TASKS.json OUT.json``.

A standalone script, run by path and never imported: the tree under test comes first on
``sys.path``, so ``gtspbench`` and ``solvers`` below are that tree's, old or new
(:mod:`gtspbench.run.equivalence` runs it once on each side).  It uses only what every tree has
had: ``gtspbench.registry.solver_class``, ``gtspbench.solver_api.Budget`` and a GTSPLIB reader.
Each task is ``{"solver", "options", "file", "seed", "work_limit"}``; each result is the
solver's status, tour and cost, with the time left out (a probe compares tours, not speed).
"""

import importlib
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _reader() -> Callable[[str | Path], Any]:
    for module in ("gtspbench.instances.gtsplib", "gtspbench.gtsplib"):  # this layout, the one before
        try:
            return importlib.import_module(module).read_gtsplib
        except ImportError:
            continue
    raise ImportError("no GTSPLIB reader in this tree")


def main(tree: str, tasks_path: str, out_path: str) -> int:
    sys.path.insert(0, tree)
    registry = importlib.import_module("gtspbench.registry")
    budget_class = importlib.import_module("gtspbench.solver_api").Budget
    read = _reader()
    with open(tasks_path) as fh:
        tasks = json.load(fh)
    solvers: dict[tuple[str, str], Any] = {}
    instances: dict[str, Any] = {}
    results = []
    for task in tasks:
        key = (task["solver"], json.dumps(task["options"], sort_keys=True))
        if key not in solvers:
            solver = registry.solver_class(task["solver"])(**task["options"])
            solver.warm_up()
            solvers[key] = solver
        if task["file"] not in instances:
            instances[task["file"]] = read(task["file"])
        solution = solvers[key].solve(instances[task["file"]], budget_class(None, task["work_limit"]), task["seed"])
        results.append(
            {
                "status": str(getattr(solution.status, "value", solution.status)),
                "tour": solution.tour,
                "cost": solution.cost,
            }
        )
    with open(out_path, "w") as fh:
        json.dump(results, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
