"""``exact``: certified optima of symmetric GTSP instances by branch-and-cut.

Status ``optimal`` means the lower bound meets the tour's cost: UB - LB <= gap_tolerance *
max(1, UB), gap_tolerance = 1e-6 by default (with integral costs the bound is rounded up, so
it must equal the cost).  Otherwise the status is ``feasible``, ``SolverOutput.lower_bound``
holds the proven bound and the metadata the remaining relative gap.

Work limit: the number of branch-and-bound nodes after the root; 0 stops after the root cut
loop.  Without it the solver runs until the gap closes or the time limit passes.
"""
from __future__ import annotations

import math
import time

from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Solver, SolverOutput, Status
from solvers.exact.branch_and_cut import BranchAndCut, Settings
from solvers.exact.small import enumerate_small
from solvers.exact.upper_bound import initial_tour


class ExactSolver(Solver):
    """Options: ``initial_tour`` (a tour to start from), ``store`` (the path of a SQLite store
    whose best tour of the instance is a candidate start: an explicit warm start, off by
    default, because then the result and time depend on what that store holds, which is not
    part of the run's identity), ``heuristic_starts`` (4), and any field of
    :class:`~solvers.exact.branch_and_cut.Settings` (``gap_tolerance``, ``min_violation``,
    ...) except the limits, which come from the budget."""

    name = "exact"
    version = "1"
    capabilities = Capabilities(asymmetric=False, deterministic=True)
    option_types = {"initial_tour": (list, str, type(None)), "store": (str, type(None)),
                    "heuristic_starts": int}

    def warm_up(self) -> None:
        from gtspbench.families import generate

        ExactSolver()._solve(generate("n20-m4", 0), Budget(), 0)

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        start = time.perf_counter()
        if instance.m <= 3:
            tour, cost = enumerate_small(instance)
            return SolverOutput(tour, Status.OPTIMAL, lower_bound=cost,
                                metadata={"method": "enumeration", "gap": 0.0})
        opts = self.options
        deadline = None if budget.time_limit is None else start + budget.time_limit
        # the local search may use a fifth of the time: a bound matters more than its polish
        ls_deadline = None if deadline is None else start + 0.2 * budget.time_limit
        tour, cost, source = initial_tour(instance, opts.get("initial_tour"),
                                          opts.get("store"),
                                          int(opts.get("heuristic_starts", 4)), ls_deadline)
        tuning = {k: v for k, v in opts.items() if k in Settings.__dataclass_fields__}
        settings = Settings(**tuning, max_nodes=budget.work_limit, deadline=deadline)
        bc = BranchAndCut(instance, tour, settings)
        bc.run()
        s = bc.stats
        bounded = math.isfinite(bc.lb)   # False only if the time ran out before any LP
        metadata = {
            "method": "branch-and-cut", "start_source": source, "start_cost": cost,
            "gap": (bc.ub - bc.lb) / max(1.0, abs(bc.ub)) if bounded else None,
            "root_bound": s.root_bound if bounded else None,
            "root_seconds": s.root_seconds, "nodes": s.nodes, "open_nodes": s.open_nodes,
            "infeasible_lps": s.infeasible_lps,
            "max_depth": s.max_depth, "lp_solves": s.lp_solves, "cuts": s.cuts,
            "purged_cuts": s.purged_cuts, "priced_edges": s.priced_edges,
            "subtour_points": s.subtour_points, "fixed_columns": s.fixed_columns,
            "eliminated_edges": s.eliminated_edges, "edges": bc.n_edges,
            "columns": bc.model.n_cols, "rows": bc.model.n_rows,
            "incumbent_updates": s.incumbent_updates,
        }
        status = Status.OPTIMAL if bc.closed() else Status.FEASIBLE
        return SolverOutput(bc.tour, status, lower_bound=bc.lb if bounded else None,
                            metadata=metadata)
