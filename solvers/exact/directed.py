"""Branch-and-cut for asymmetric GTSP instances: a cut loop on the LP, then HiGHS's MIP with a
subtour loop.

1. Root: LP rounds over every arc (:mod:`.directed_model`), each adding the violated
   vertex-cluster rows, pairwise max-flow GSECs and blossoms of the cluster graph
   (:mod:`.directed_cuts`), until none is
   violated by ``min_violation`` or the bound stalls for ``stall_rounds`` rounds.  An integral
   LP point made of several cycles gets its subtours cut; one that is a tour ends the solve.
2. MIP: the columns turn binary and HiGHS's branch-and-bound (mip_rel_gap 0, one thread)
   solves the program with every cut found so far, starting from the incumbent.  When its
   optimum has subtours, their cuts are added and it is solved again (HiGHS has no working
   lazy-constraint callback), until its optimum is one tour.

The symmetric solver's tree (:mod:`.branch_and_cut`) is built on undirected edges, pricing
and vertex-set rows throughout, so it is not reused.  HiGHS's MIP was chosen by measurement
against a best-first tree of our own (this root cut loop at every node, 3 rounds, branching on
the y_v, then the x_a, closest to 1/2), from the same start tours, 60 s each, 2-core machine
at load 4-6 (wall seconds): 9p43 26.6 (3,562 nodes) against 7.5; 12ftv55 2.8 against 1.3;
11ft53 0.8 against 0.35; the other GTSPLIB files alike (the root closes most); dubins-000
unproven by both, bounds 588,201 and 589,116, best tours 608,303 and 607,862.

Bounds: the root LP optimum, then the MIP's optimum or dual bound; every row is valid for every
tour, so each is a bound of a relaxation.  Bounds are clamped to the incumbent's cost and,
with integral costs, rounded up (less a relative 1e-6 for round-off).  Work limit: the
branch-and-bound nodes of all MIP solves together (``Settings.max_nodes``); 0 stops after the
root cut loop.  The time limit: HiGHS gets the time left (and a MIP solve is also stopped by
a callback at the deadline, see :mod:`.directed_model`), the separation runs under the solve's
:class:`~solvers.exact.clock.Clock`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import highspy
import numpy as np

from gtspbench.instance import Instance
from solvers.exact.branch_and_cut import INTEGRALITY_EPS, Settings
from solvers.exact.clock import Clock, OutOfTime
from solvers.exact.directed_cuts import ArcSeparator
from solvers.exact.directed_model import ArcModel

OPTIMAL = highspy.HighsModelStatus.kOptimal
TIME_LIMIT = highspy.HighsModelStatus.kTimeLimit
INTERRUPTED = highspy.HighsModelStatus.kInterrupt  # by the deadline callback
# statuses of a MIP stopped by its node limit (the work limit)
NODE_LIMIT = (highspy.HighsModelStatus.kSolutionLimit, highspy.HighsModelStatus.kIterationLimit)


@dataclass
class DirectedStats:
    """Counters reported in the solution's metadata."""

    lp_solves: int = 0
    mip_solves: int = 0
    nodes: int = 0
    cuts: int = 0
    blossoms: int = 0  # of the cuts
    subtour_points: int = 0
    incumbent_updates: int = 0
    fixed_columns: int = 0
    root_bound: float | None = None
    root_seconds: float | None = None


class DirectedBranchAndCut:
    """One solve of an asymmetric instance from a start tour (m >= 4)."""

    def __init__(self, instance: Instance, tour: np.ndarray, settings: Settings):
        self.instance, self.settings = instance, settings
        self.t0 = time.perf_counter()
        self.clock = Clock(settings.deadline)
        self.clock.check()
        self.model = ArcModel(instance)
        self.sep = ArcSeparator(self.model, instance.cluster_of, instance.costs)
        self.tour = instance.canonical(instance.validate(tour))
        self.ub = instance.tour_cost(self.tour)
        self.lb = -math.inf
        self.integral_costs = bool(np.all(instance.costs == np.round(instance.costs)))
        self.stats = DirectedStats()
        self.out_of_time = False

    # --- bookkeeping -----------------------------------------------------------------------
    def _rounded(self, value: float) -> float:
        if self.integral_costs and math.isfinite(value):
            return math.ceil(value - 1e-6 * max(1.0, abs(value)))
        return value

    def _raise_bound(self, value: float) -> None:
        self.lb = max(self.lb, min(self._rounded(value), self.ub))

    def closed(self) -> bool:
        """The bound meets the incumbent (within ``gap_tolerance``)."""
        return self.ub - self.lb <= self.settings.gap_tolerance * max(1.0, abs(self.ub))

    def offer(self, tour: np.ndarray) -> None:
        """A tour found on the way; kept if it beats the incumbent."""
        tour = self.instance.canonical(self.instance.validate(tour))
        cost = self.instance.tour_cost(tour)
        if cost < self.ub - 1e-12 * max(1.0, abs(self.ub)):
            self.tour, self.ub = tour, cost
            self.lb = min(self.lb, self.ub)
            self.stats.incumbent_updates += 1

    def _split(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return values[: self.model.n_arcs], values[self.model.n_arcs :]

    def _integral_cuts(self, values: np.ndarray) -> list:
        """Subtour cuts of an integral point; a point that is one tour is offered instead."""
        x, y = self._split(np.round(values))
        cycles = self.sep.cycles(x)
        if len(cycles) == 1:
            self.offer(cycles[0])
            return []
        self.stats.subtour_points += 1
        return self.sep.subtour_cuts(x, y, self.clock)

    def _add(self, cuts: list) -> None:
        self.model.add(cuts)
        self.stats.cuts += len(cuts)

    # --- the solve -------------------------------------------------------------------------
    def run(self) -> None:
        """The root cut loop, then MIP solves until the gap closes or a limit is reached."""
        try:
            root = self._root()
            self.stats.root_bound = self.lb
            self.stats.root_seconds = time.perf_counter() - self.t0
            if self.closed() or self.settings.max_nodes == 0:
                return
            self._fix_by_reduced_costs(*root)
            self.model.make_integral()
            self._mip_loop()
        except OutOfTime:
            self.out_of_time = True

    def _root(self) -> tuple[float, np.ndarray]:
        """LP rounds until no cut is violated, the bound stalls or the gap closes; returns
        the last LP's (objective, values)."""
        best, stalled = -math.inf, 0
        while True:
            self.clock.check()
            status, objective, values = self.model.solve_lp(self.clock.left())
            self.stats.lp_solves += 1
            if status == TIME_LIMIT or (status != OPTIMAL and self.clock.left() <= 0):
                raise OutOfTime
            if status != OPTIMAL:  # the start tour satisfies every row: never infeasible
                raise RuntimeError(f"HiGHS LP ended with status {status}")
            self._raise_bound(objective)
            if self.closed():
                return objective, values
            if np.all(np.abs(values - np.round(values)) <= INTEGRALITY_EPS):
                cuts = self._integral_cuts(values)
            else:
                if stalled >= self.settings.stall_rounds:
                    return objective, values
                x, y = self._split(values)
                cuts = self.sep.vertex_cluster(x, y, self.settings.min_violation)
                cuts += self.sep.pairwise(
                    x, y, self.settings.min_violation, self.settings.max_cuts_per_round, self.clock
                )
                if self.settings.cluster_blossoms:
                    blossoms = self.sep.cluster_blossoms(x, self.settings.min_violation)
                    self.stats.blossoms += len(blossoms)
                    cuts += blossoms
            if not cuts:
                return objective, values
            self._add(cuts)
            if objective > best + 1e-5 * max(1.0, abs(best)):
                best, stalled = objective, 0
            else:
                stalled += 1

    def _fix_by_reduced_costs(self, objective: float, values: np.ndarray) -> None:
        """Fix to 0 the columns whose root reduced cost proves them out of every tour cheaper
        than the incumbent (the root LP was the last one solved)."""
        if self.integral_costs:
            limit = self.ub - 1.0 + 1e-6 * max(1.0, abs(self.ub))
        else:
            limit = self.ub + 1e-7 * max(1.0, abs(self.ub))
        out = np.flatnonzero((values < INTEGRALITY_EPS) & (objective + self.model.reduced_costs() > limit))
        self.model.remove(out)
        self.stats.fixed_columns = int(out.size)

    def _mip_loop(self) -> None:
        limit = self.settings.max_nodes
        while True:
            self.clock.check()
            nodes_left = None if limit is None else limit - self.stats.nodes
            if nodes_left is not None and nodes_left <= 0:
                return
            result = self.model.solve_mip(self.settings.deadline, nodes_left, self.model.point_of(self.tour))
            self.stats.mip_solves += 1
            self.stats.nodes += result.nodes
            cuts = [] if result.values is None else self._integral_cuts(result.values)
            if result.status == OPTIMAL:
                self._raise_bound(result.objective)
                if self.closed():
                    return
                if not cuts:
                    raise RuntimeError("a MIP optimum below the incumbent that no cut removes")
                self._add(cuts)
                continue
            if math.isfinite(result.dual_bound):
                self._raise_bound(result.dual_bound)
            self._add(cuts)  # they hold for the next solve, if any
            if result.status in (TIME_LIMIT, INTERRUPTED) or self.clock.left() <= 0:
                self.out_of_time = True
                return
            if result.status in NODE_LIMIT:
                return
            raise RuntimeError(f"HiGHS MIP ended with status {result.status}")
