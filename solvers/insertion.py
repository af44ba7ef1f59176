"""``insertion``: cheapest insertion of clusters, then cluster optimisation.

A simple, deterministic construction heuristic: grow a tour from each vertex of the smallest
cluster (from the depot when there is one) by inserting the globally cheapest vertex of an
unvisited cluster, then re-choose every cluster's vertex for the final cluster order with the
layered shortest path.  It exists so the pipeline works end to end and as a floor for others.
"""

from __future__ import annotations

import time

import numpy as np

from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Solver, SolverOutput
from solvers.anytime import Incumbent
from solvers.kernels import cheapest_insertion_tour, cluster_optimise


class InsertionSolver(Solver):
    """Work limit: the number of start vertices tried (default: all of the smallest cluster).
    A time limit stops it before a start that would end past it; a tour finished after the limit does
    not count (no tour by then: ``timeout``)."""

    name = "insertion"
    version = "1"
    capabilities = Capabilities(asymmetric=True, deterministic=True)

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        ptr, verts = instance.cluster_csr
        if instance.depot is not None:
            starts = np.array([instance.depot])
        else:
            starts = instance.clusters[int(np.argmin(instance.cluster_sizes))]
        if budget.work_limit is not None:
            starts = starts[: max(1, budget.work_limit)]
        best = Incumbent(budget)
        tried = 0
        for s in starts:
            step = time.perf_counter()
            order = instance.cluster_of[
                cheapest_insertion_tour(int(s), instance.costs, instance.cluster_of, ptr, verts)
            ]
            tour, cost = cluster_optimise(order, instance.costs, ptr, verts)
            tried += 1
            best.offer(tour, cost)
            if best.stop_before(time.perf_counter() - step):  # the next start would overrun
                break
        return best.output({"starts_tried": tried})
