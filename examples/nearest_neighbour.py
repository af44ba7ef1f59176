"""A GTSP solver in ten lines: from the depot (or vertex 0), go to the nearest vertex of a
cluster not yet visited.  Run it beside lkh without touching gtspbench:

    gtspbench run --family n20-m4 --instances 0-9 --solvers examples.nearest_neighbour:NearestNeighbour,lkh
"""

import numpy as np

from gtspbench.solver_api import Solver, SolverOutput


class NearestNeighbour(Solver):
    name = "nearest-neighbour"

    def _solve(self, instance, budget, seed):
        here = instance.depot if instance.depot is not None else 0
        tour, seen = [here], {instance.cluster_of[here]}
        while len(seen) < instance.m:
            open_vertices = [v for v in range(instance.n) if instance.cluster_of[v] not in seen]
            here = min(open_vertices, key=lambda v: instance.costs[here, v])
            tour.append(here)
            seen.add(instance.cluster_of[here])
        return SolverOutput(np.array(tour))
