"""``exact``: certified optima of GTSP instances by branch-and-cut.

Symmetric instances go to :mod:`solvers.exact.branch_and_cut` (undirected edges, our own
tree); asymmetric ones to :mod:`solvers.exact.directed` (arcs, a root cut loop, then HiGHS's
MIP with a subtour loop).  At a 60 s limit (2-core machine shared with others, load 1.1-3)
it proved the optimum of every asymmetric GTSPLIB file, 4br17 to 35ftv170, in 0.01-1 s; of
the first five dubins instances (217-321 vertices, 28-41 clusters) two, in 41 and 47 s, the
others ending with gaps of 0.05-3.3%.

Status ``optimal`` means the lower bound meets the tour's cost: UB - LB <= gap_tolerance *
max(1, UB), gap_tolerance = 1e-6 by default (with integral costs the bound is rounded up, so
below 10^6 it must equal the cost; above, 1e-6 UB is more than one unit and the tolerance is
what it says).  Otherwise the status is ``feasible``, ``SolverOutput.lower_bound``
holds the proven bound and the metadata the remaining relative gap.

Work limit: the number of branch-and-bound nodes after the root (asymmetric: HiGHS's MIP
nodes over all its solves); 0 stops after the root cut loop.  Without it the solver runs
until the gap closes or the time limit passes.

Time limit: every phase (start tour, edge tables, LPs, pricing, separation, branching) checks
the deadline or gets the time left (:mod:`solvers.exact.clock`), so a solve ends by it; when
the limit ends a solve before the gap closes the status is ``timeout``, with the best tour
found by then and the bound proven by then (none if no LP was priced in time), or no tour if
not even the nearest-neighbour start was done.

One core: HiGHS runs with one thread (:data:`solvers.exact.model.ONE_CORE_OPTIONS`), and the
BLAS pool (the pricing's matrix products) is held at one thread during a solve: with
OpenBLAS's default 2 threads a solve used 1.7-1.8 cores and was slower (n100-m20-000: 2.2 s
of wall against 1.3 s on one thread).
"""

from __future__ import annotations

import math
import sys
import time
from contextlib import AbstractContextManager
from dataclasses import asdict, fields
from typing import TYPE_CHECKING

import numpy as np

from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Range, Solver, SolverKind, SolverOutput, Status, warm_up_instance
from solvers.exact.branch_and_cut import BranchAndCut, Settings
from solvers.exact.clock import OutOfTime
from solvers.exact.directed import DirectedBranchAndCut
from solvers.exact.maxflow import SCALE, PairScan
from solvers.exact.small import enumerate_small
from solvers.exact.upper_bound import initial_tour

if TYPE_CHECKING:
    from threadpoolctl import ThreadpoolController

# seconds per vertex pair of the edge tables, the first LP and its pricing, to split a time
# limit between the start tour and the bound before either ran: 0.15-0.25 s was measured on
# 200dsj1000 and 217vm1084 (n = 1,000-1,084); a limit below about twice that (0.8 t <
# SETUP_SECONDS_PER_PAIR n^2) goes to the start tour alone, and branch-and-cut is not started
SETUP_SECONDS_PER_PAIR = 3e-7
# the solve plans to end this fraction of its time limit early: a step's time is an estimate,
# and a process on a shared machine can lose the CPU for a few milliseconds at any moment
RESERVE = 0.02
# threadpoolctl's controller and the number of modules loaded when it was made: making one
# scans the loaded libraries (0.75 ms), so it is made again only after more imports, which
# may have loaded another BLAS (scipy brings its own OpenBLAS)
_BLAS: tuple[ThreadpoolController, int] | None = None


def one_blas_thread() -> AbstractContextManager:
    """A context holding the BLAS thread pools at one thread (threadpoolctl comes with
    scikit-learn, a core dependency).  In a sweep's worker OPENBLAS_NUM_THREADS=1 is set
    already; a solve in any other process (a test, a notebook) would use every core."""
    global _BLAS
    if _BLAS is None or _BLAS[1] != len(sys.modules):
        from threadpoolctl import ThreadpoolController

        _BLAS = (ThreadpoolController(), len(sys.modules))
    return _BLAS[0].limit(limits=1, user_api="blas")


# the fields of Settings a user may set (the limits come from the budget), with their ranges:
# no tolerance or count that stops the search from ending (a 0 violation re-adds a cut forever)
TUNING_RANGES = {
    "gap_tolerance": Range(0.0, 1.0),
    "min_violation": Range(1e-6, 1.0),
    "stall_rounds": Range(1, 1000),
    "max_cuts_per_round": Range(1, 10_000),
    "core_neighbours": Range(1, 1000),
    "purge_age": Range(1, 1000),
    "node_rounds": Range(0, 1000),
    "strong_candidates": Range(1, 1000),
    "strong_iterations": Range(1, 100_000),
    "cluster_blossoms": Range(0, 1),
    "blossom_tree_gain": Range(0.0, 1.0),
}
TUNING_TYPES = {f.name: float if f.type == "float" else int for f in fields(Settings) if f.name in TUNING_RANGES}


def _warm_up_separation() -> None:
    """One pair scan, undirected and directed, on four vertices in two clusters joined by
    half-edges: every max-flow kernel of the separation runs once."""
    eu, ev = np.array([0, 1, 0, 1], dtype=np.int64), np.array([2, 3, 3, 2], dtype=np.int64)
    ecap = np.full(4, SCALE // 2, dtype=np.int64)
    ycap = np.full(4, SCALE, dtype=np.int64)
    cptr, cverts = np.array([0, 2, 4], dtype=np.int64), np.arange(4, dtype=np.int64)
    for directed in (False, True):
        scan = PairScan(4, eu, ev, ecap, ycap, cptr, cverts, 2 * SCALE, directed)
        while not scan.done:
            scan.step(10)
        scan.result()


class ExactSolver(Solver):
    """Options: ``initial_tour`` (a tour to start from: a warm start, say a store's best tour,
    is the caller's to read), ``heuristic_starts`` (4), and any field of
    :class:`~solvers.exact.branch_and_cut.Settings` (``gap_tolerance``, ``min_violation``,
    ...) except the limits, which come from the budget."""

    name = "exact"
    # 2: one core (one BLAS thread, HiGHS scheduler reset), keeps time limits; 3: a gap closed
    # by the rounded bound of integral costs reads as closed (the bound was rounded twice);
    # 4: an LP that HiGHS ends "unknown" is solved again from a cleared solver; the warm-up
    # compiles the separation kernels (their first compilation fell inside a timed solve); no
    # ``store`` option (a warm start from a store put the store's code on the solve path); the
    # symmetric bound is the Lagrangian of the row duals alone (branch_and_cut.Lagrangian);
    # 5: blossoms of the cluster graph (blossoms.py) in both formulations, in the symmetric
    # tree only where they raised the root bound (BranchAndCut._blossoms_paid); 6: the directed
    # MIP without the columns reduced costs fix and without HiGHS presolve, which neither its
    # time limit nor the interrupt callback could stop (directed_model.MIP_OPTIONS)
    version = "6"
    capabilities = Capabilities(asymmetric=True, deterministic=True)
    kind = SolverKind.EXACT
    option_types = {
        "initial_tour": (list, str, type(None)),
        "heuristic_starts": int,
        **TUNING_TYPES,
    }
    option_ranges = {"heuristic_starts": Range(1, 10_000), **TUNING_RANGES}

    def warm_up(self) -> None:
        """Compile and load the kernels of both paths: a timed solve runs its own start-tour
        and separation kernels, whose first call from Python costs 10-20 ms each, and whose
        compilation, with a cold numba cache, about 3 s.  The warm-up instance's root LP is a
        tour at once, so its solves never separate: the max-flow kernels are called here on a
        small network of their own (the bench rerun of exact 3 paid their compilation inside
        the first timed solve of each worker: n20-m4-000 and -001 took 3.1-3.3 s, not 0.01 s)."""
        for asymmetric in (False, True):
            for budget in (Budget(), Budget(time_limit=60.0)):
                ExactSolver()._solve(warm_up_instance(asymmetric=asymmetric), budget, 0)
        _warm_up_separation()

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        with one_blas_thread():
            return self._solve_on_one_core(instance, budget)

    def _solve_on_one_core(self, instance: Instance, budget: Budget) -> SolverOutput:
        start = time.perf_counter()
        if instance.m <= 3:
            tour, cost = enumerate_small(instance)
            return SolverOutput(tour, Status.OPTIMAL, lower_bound=cost, metadata={"method": "enumeration", "gap": 0.0})
        opts = self.options
        t = budget.time_limit
        deadline = None if t is None else start + (1.0 - RESERVE) * t
        # the local search may use a fifth of the time: a bound matters more than its polish;
        # all of it when the edge tables and a first LP are not expected to fit in the rest
        bound_in_time = t is None or SETUP_SECONDS_PER_PAIR * instance.n**2 < 0.8 * t
        ls_deadline = None
        if t is not None:
            ls_deadline = start + 0.2 * t if bound_in_time else deadline
        tour, cost, source = initial_tour(
            instance, opts.get("initial_tour"), int(opts.get("heuristic_starts", 4)), ls_deadline
        )
        if tour is None:
            return SolverOutput(
                None,
                Status.TIMEOUT,
                metadata={"method": "branch-and-cut", "start_source": source},
                message="no tour by the time limit",
            )
        if not bound_in_time:
            return self._start_tour_only(tour, cost, source, "a limit too short for a bound: the start tour")
        tuning = {k: v for k, v in opts.items() if k in Settings.__dataclass_fields__}
        settings = Settings(**tuning, max_nodes=budget.work_limit, deadline=deadline)
        if not instance.is_symmetric:
            return self._solve_directed(instance, tour, cost, source, settings)
        try:
            bc = BranchAndCut(instance, tour, settings)
        except OutOfTime:
            return self._start_tour_only(tour, cost, source, "time limit before the first LP: the start tour")
        bc.run()
        s = bc.stats
        bounded = math.isfinite(bc.lb)  # False only if the time ran out before any LP
        metadata = {
            "method": "branch-and-cut",
            "start_source": source,
            "start_cost": cost,
            "gap": (bc.ub - bc.lb) / max(1.0, abs(bc.ub)) if bounded else None,
            "root_bound": s.root_bound if bounded else None,
            "root_seconds": s.root_seconds,
            "nodes": s.nodes,
            "open_nodes": s.open_nodes,
            "infeasible_lps": s.infeasible_lps,
            "max_depth": s.max_depth,
            "lp_solves": s.lp_solves,
            "cuts": s.cuts,
            "blossoms": s.blossoms,
            "blossom_root_gain": s.blossom_root_gain,
            "blossoms_in_tree": bc.blossoms_in_tree,
            "purged_cuts": s.purged_cuts,
            "priced_edges": s.priced_edges,
            "subtour_points": s.subtour_points,
            "fixed_columns": s.fixed_columns,
            "locally_fixed": s.locally_fixed,
            "eliminated_edges": s.eliminated_edges,
            "edges": bc.n_edges,
            "columns": bc.model.n_cols,
            "rows": bc.model.n_rows,
            "incumbent_updates": s.incumbent_updates,
        }
        return SolverOutput(
            bc.tour,
            self._status(bc.closed(), bc.out_of_time),
            lower_bound=bc.lb if bounded else None,
            metadata=metadata,
        )

    @staticmethod
    def _status(closed: bool, out_of_time: bool) -> Status:
        if closed:
            return Status.OPTIMAL
        if out_of_time:
            return Status.TIMEOUT  # the limit ended it: the best tour and bound by then
        return Status.FEASIBLE  # the work limit ended it

    def _solve_directed(self, instance: Instance, tour, cost: float, source: str, settings: Settings) -> SolverOutput:
        """An asymmetric instance (m >= 4) from its start tour; the tree's settings
        (core_neighbours, purge_age, node_rounds, strong_*) do not apply to it."""
        try:
            bc = DirectedBranchAndCut(instance, tour, settings)
        except OutOfTime:
            return self._start_tour_only(tour, cost, source, "time limit before the first LP: the start tour")
        bc.run()
        bounded = math.isfinite(bc.lb)  # False only if the time ran out before any LP
        metadata = {
            "method": "directed branch-and-cut",
            "start_source": source,
            "start_cost": cost,
            "gap": (bc.ub - bc.lb) / max(1.0, abs(bc.ub)) if bounded else None,
            **asdict(bc.stats),
            "arcs": bc.model.n_arcs,
            "rows": bc.model.n_rows,
        }
        return SolverOutput(
            bc.tour,
            self._status(bc.closed(), bc.out_of_time),
            lower_bound=bc.lb if bounded else None,
            metadata=metadata,
        )

    @staticmethod
    def _start_tour_only(tour, cost: float, source: str, message: str) -> SolverOutput:
        """The answer when the time limit came before any LP: the start tour, no bound."""
        return SolverOutput(
            tour,
            Status.TIMEOUT,
            metadata={
                "method": "branch-and-cut",
                "start_source": source,
                "start_cost": cost,
                "gap": None,
                "nodes": 0,
                "lp_solves": 0,
            },
            message=message,
        )
