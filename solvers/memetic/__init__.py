"""``memetic``: Gutin and Karapetyan's memetic algorithm for the GTSP (Natural Computing 2010).

A chromosome is a cyclic order of the clusters; its vertices come from cluster optimisation
(the layered shortest path from every vertex of the smallest cluster).  A population of
distinct tours evolves by elitism, an ordered crossover and segment-reinsertion mutation;
every child is improved by a local search (2-opt, or-opt, cluster swaps, cluster insertion
with its best vertex, cluster optimisation) until no move improves.  Asymmetric costs use
the direction-safe moves only.  See :mod:`solvers.memetic.search` for the generation loop.

Work limit: generations (after each population's first), counted over all populations.  With
neither a time nor a work limit, GK's stopping rule (generations without improvement) ends the
run; with a limit, the budget is used in full: a fresh population starts whenever GK's rule
stops one, and the best tour of all is returned.  Options: none.  The population parameters and the
stopping rule are GK's; the 16 near clusters of the neighbour-list moves are this
implementation's (see :mod:`solvers.memetic.local_search`).
"""

from __future__ import annotations

from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Solver, SolverOutput, warm_up_instance
from solvers.anytime import Incumbent
from solvers.memetic.search import memetic_search

__all__ = ["MemeticSolver"]


class MemeticSolver(Solver):
    """Work limit: generations (deterministic with a seed and no time limit)."""

    name = "memetic"
    version = "2"  # 2: the deadline is checked in set-up and inside the local search
    capabilities = Capabilities(asymmetric=True, deterministic=True)

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) every kernel, symmetric and asymmetric, for
        float and for integral costs (int32: :func:`solvers.kernels.matrix.compact_costs`)."""
        for asymmetric in (False, True):
            for integral in (False, True):
                self._solve(warm_up_instance(integral, asymmetric), Budget(work_limit=2), 0)

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        clock = Incumbent(budget)
        result = memetic_search(instance, seed, clock, budget.work_limit)
        if result is None:
            return clock.output({"stopped_by": "time_limit", "children": 0})
        return clock.output(
            {
                "generations": result.generations,
                "restarts": result.restarts,
                "stopped_by": result.stopped_by,
                "children": result.children,
                "best_generation": result.best_generation,
                "best_time_s": round(result.best_time_s, 4),
            }
        )
