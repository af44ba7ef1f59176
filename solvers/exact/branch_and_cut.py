"""Branch-and-cut for the symmetric GTSP: HiGHS solves the LPs, the search tree is ours.

At every node of a best-first tree:

1. Cut loop on the LP (HiGHS dual simplex, warm): add violated vertex-cluster inequalities,
   pairwise max-flow GSECs and blossoms of the cluster graph (:mod:`.cuts`); price the edges
   that are not columns yet (the LP starts on a sparse core: the k nearest of each vertex,
   plus the incumbent) and add those with negative reduced cost; repeat until nothing is
   added or the bound stalls.  An integral point with subtours gets its subtours cut; an
   integral tour updates the incumbent.
2. The node is pruned when its bound reaches the incumbent; otherwise it branches on a y_v
   chosen by strong branching, or, with y integral, on an x_e
   (:meth:`BranchAndCut.branching_split`).
3. Reduced-cost fixing against the incumbent.  At the root, columns are fixed and edges that
   are not columns are eliminated for good (repeated with the root duals when the incumbent
   improves).  At every other node, the columns its last duals prove out are fixed for its
   subtree only (:meth:`BranchAndCut.local_fixings`): they join its children's decisions.

Cuts found at any node are GSECs, valid for every tour, so they stay in the LP (rows that stay
slack are purged).  A first version handed the root LP to the HiGHS MIP solver and re-solved
whenever its optimum had subtours (HiGHS has no lazy-constraint callback): on the hard n = 100
instances it was up to 6 times slower, the time going to HiGHS presolve, root separation and
strong branching on a model that knows none of the cuts it still needs.

Every LP point gives a Lagrangian bound from its row duals alone: with pi clipped to the sign
each row's sense allows and d = c - A^T pi computed here for every variable (columns or not),
sum_r pi_r b_r(sign) + sum_j min(d_j l_j, d_j u_j) bounds every (x, y) within the node's bounds,
whatever HiGHS's primal and dual tolerances, so a certificate never rests on the LP's own
objective; and it is valid before pricing has finished.
Bounds are clamped to the incumbent's cost: reduced-cost fixing removes only tours that cannot
beat it, so a bound of the restricted problem is valid for min(restricted optimum, incumbent).
With integral costs the bound is rounded up (less a relative 1e-6 for LP round-off), so
below 10^6 a closed gap means the bound equals the cost; above, as for float costs, it means
within the relative ``gap_tolerance``.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np

from gtspbench.instance import Instance
from solvers.exact.clock import Clock, OutOfTime
from solvers.exact.cuts import Cut, Separator
from solvers.exact.model import GtspModel, LpPoint

INTEGRALITY_EPS = 1e-6
PRICING_EPS = 1e-9


@dataclass
class Settings:
    """Tolerances and limits of one run."""

    gap_tolerance: float = 1e-6  # optimal when UB - LB <= gap_tolerance * max(1, UB)
    min_violation: float = 1e-3  # fractional cuts violated by less are not added
    stall_rounds: int = 10  # cut rounds without a 1e-5 relative bound gain end the loop
    max_cuts_per_round: int = 30  # most violated pairwise GSECs added per LP round
    core_neighbours: int = 8  # nearest other-cluster vertices of each vertex in the core
    purge_age: int = 3  # cut rows slack in this many LP points in a row are deleted
    node_rounds: int = 3  # cut rounds at a node (not the root) before branching
    strong_candidates: int = 8  # y variables probed by strong branching
    strong_iterations: int = 30  # dual simplex iterations per probe
    cluster_blossoms: int = 1  # 0: no blossom cuts of the cluster graph (:mod:`.cuts`)
    # blossoms below the root only where, at the root, they closed at least this share of the
    # gap between the GSEC bound and the incumbent (:meth:`BranchAndCut.run`)
    blossom_tree_gain: float = 0.01
    max_nodes: int | None = None  # branch-and-bound nodes after the root (the work limit)
    deadline: float | None = None  # time.perf_counter() value


@dataclass(frozen=True)
class Lagrangian:
    """An LP point's duals as a bound: the rows' term and every variable's reduced cost (full
    index space), from which :meth:`BranchAndCut.bound_of` takes the node's bound."""

    row_term: float
    reduced_costs: np.ndarray


@dataclass
class Stats:
    """Counters reported in the solution's metadata."""

    lp_solves: int = 0
    cuts: int = 0
    blossoms: int = 0  # of the cuts
    blossom_root_gain: float | None = None  # share of the root gap the blossoms closed
    priced_edges: int = 0
    purged_cuts: int = 0
    nodes: int = 0
    infeasible_lps: int = 0
    open_nodes: int = 0
    max_depth: int = 0
    subtour_points: int = 0
    fixed_columns: int = 0
    locally_fixed: int = 0  # column fixings made for a subtree (summed over nodes)
    eliminated_edges: int = 0
    root_bound: float | None = None
    root_seconds: float | None = None
    incumbent_updates: int = 0


@dataclass(frozen=True)
class Fixings:
    """Variables a node fixes (full index space, no repeats) and their values: its branching
    decisions and the reduced-cost fixings of its ancestors, inherited by its subtree."""

    index: np.ndarray
    value: np.ndarray
    branchings: int = 0  # decisions made by branching (the node's depth)

    @staticmethod
    def none() -> Fixings:
        return Fixings(np.zeros(0, dtype=np.int64), np.zeros(0))

    def plus(self, index: np.ndarray, value: np.ndarray, branchings: int = 0) -> Fixings:
        return Fixings(
            np.concatenate([self.index, index]).astype(np.int64),
            np.concatenate([self.value, value]),
            self.branchings + branchings,
        )


@dataclass(order=True)
class Node:
    """An open node: its parent's bound and the fixings that define it."""

    bound: float
    order: tuple[int, int]  # (-depth, creation number)
    fixings: Fixings = field(compare=False)


def edge_tables(
    costs: np.ndarray, cluster_of: np.ndarray, k: int, clock: Clock
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(eu, ev, edge_id, edge cost, core): every edge u < v between vertices of different
    clusters in row-major order (:func:`~solvers.exact.model.inter_cluster_edges`), the
    (n, n) table of edge ids (-1: no edge; read at [min, max]), the edge costs, and the core:
    the edges from every vertex to its k nearest vertices of other clusters (by c_uv + c_vu).

    Built in batches of rows between checks of the ``clock``: on the n^2 / 2 = 500,000 edges
    of a 1,000-vertex instance these took 0.1-0.3 s in one piece, past a 0.05 s limit.  Each
    row gives the same edges and the same nearest vertices as the whole matrix at once."""
    n = cluster_of.shape[0]
    k = min(k, n - 1)
    edge_id = np.empty((n, n), dtype=np.int64)
    index = np.arange(n)
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    nears: list[np.ndarray] = []
    at = {"row": 0, "edges": 0}

    def rows(count: int) -> float:
        r0 = at["row"]
        r1 = min(n, r0 + count)
        other = cluster_of[r0:r1, None] != cluster_of[None, :]
        bu, bv = np.nonzero(other & (index[None, :] > index[r0:r1, None]))
        bu += r0
        edge_id[r0:r1] = -1
        edge_id[bu, bv] = at["edges"] + np.arange(bu.size)
        parts.append((bu, bv, costs[bu, bv]))
        d = np.where(other, costs[r0:r1] + costs[:, r0:r1].T, np.inf)
        nears.append(np.argpartition(d, k - 1, axis=1)[:, :k])
        at["row"], at["edges"] = r1, at["edges"] + bu.size
        return float((r1 - r0) * n)

    clock.batches("edges", rows, lambda: at["row"] >= n, lambda count: float(count * n), largest=n)
    eu, ev, cost = (np.concatenate(a) for a in zip(*parts))
    u = np.repeat(index, k)
    v = np.concatenate(nears).reshape(-1)
    ids = edge_id[np.minimum(u, v), np.maximum(u, v)]
    return (eu.astype(np.int64), ev.astype(np.int64), edge_id, cost, np.unique(ids[ids >= 0]))


class BranchAndCut:
    """One exact solve of one instance from a starting tour."""

    def __init__(self, instance: Instance, tour: np.ndarray, settings: Settings):
        """Builds the edge tables and the LP over the core; raises
        :class:`~solvers.exact.clock.OutOfTime` if the deadline comes first."""
        self.instance = instance
        self.settings = settings
        self.clock = Clock(settings.deadline)
        self.out_of_time = False  # True once the deadline ended (or stopped) the search
        self.t0 = time.perf_counter()
        self.clock.check()
        n = instance.n
        self.eu, self.ev, self.edge_id, edge_cost, start = edge_tables(
            instance.costs, instance.cluster_of, settings.core_neighbours, self.clock
        )
        self.n_edges = self.eu.shape[0]
        self.setup_rate = self.clock.last.get("edges", 0.0)  # seconds per vertex pair
        self.clock.check(self._expect_pass(1.0))
        self.model = GtspModel(instance.costs, instance.cluster_of, self.eu, self.ev, edge_cost)
        self.sep = Separator(instance.cluster_of, instance.costs, self.eu, self.ev)
        self.sep.in_model = self.model.keys
        # the cost as the core will recompute it (same rotation, same summation order), so
        # that a bound clamped to it never exceeds the recorded cost by round-off
        self.tour = instance.canonical(instance.validate(tour))
        self.ub = instance.tour_cost(self.tour)
        self.lb = -math.inf
        self.integral_costs = bool(np.all(instance.costs == np.round(instance.costs)))
        self.fixed = np.zeros(self.n_edges + n, dtype=bool)  # globally, full index space
        self.fixed_value = np.zeros(self.n_edges + n)
        self.eliminated = np.zeros(self.n_edges, dtype=bool)  # edges proven out, never columns
        self.branched = Fixings.none()  # bounds of the current node
        self.root: tuple | None = None  # root (point, bound, cands, rc, every reduced cost)
        self.stats = Stats()
        self.blossom_base: float | None = None  # the root bound when the blossoms began
        self.blossoms_in_tree = False
        self.clock.check(self._expect_pass(1.0))
        self._activate(np.union1d(start, self._tour_edges(self.tour)))

    # --- bookkeeping -----------------------------------------------------------------------
    def time_left(self) -> float:
        return self.clock.left()

    def _expect_pass(self, passes: float) -> float:
        """Expected seconds of ``passes`` numpy passes over the vertex pairs, at the rate the
        edge tables were built (a pass there did several operations per pair)."""
        return passes * self.setup_rate * self.instance.n**2

    def _timed(self, step: str, work: float, fallback_passes: float, fn, *args):
        """``fn(*args)`` if it is expected to end by the deadline (else OutOfTime): ``step``'s
        measured rate on ``work`` units, or ``fallback_passes`` vertex-pair passes."""
        return self.clock.run(step, work, fn, *args, fallback=self._expect_pass(fallback_passes))

    def _rounded(self, value: float) -> float:
        if self.integral_costs and math.isfinite(value):
            return math.ceil(value - 1e-6 * max(1.0, abs(value)))
        return value

    def prunable(self, bound: float) -> bool:
        """A node with this bound holds no tour better than the incumbent (within tolerance)."""
        return self.ub - self._rounded(bound) <= self.settings.gap_tolerance * max(1.0, abs(self.ub))

    def _raise_bound(self, value: float) -> None:
        self.lb = max(self.lb, min(self._rounded(value), self.ub))

    def closed(self) -> bool:
        """The proven bound meets the incumbent (within ``gap_tolerance``).  ``lb`` is rounded
        already: rounding it again took up to another 1e-6 |LB| off it, so with integral costs
        above 10^6 a closed gap read as open (10C1k.0: LB 2,522,583, UB 2,522,585, reported
        ``feasible`` with a relative gap of 7.9e-7)."""
        return self.ub - self.lb <= self.settings.gap_tolerance * max(1.0, abs(self.ub))

    def _tour_edges(self, tour: np.ndarray) -> np.ndarray:
        a, b = tour, np.roll(tour, -1)
        return self.edge_id[np.minimum(a, b), np.maximum(a, b)]

    def _refresh_alive(self) -> None:
        """Rows hold the edge columns not fixed to zero (an edge fixed to one stays in)."""
        fixed_zero = self.fixed[: self.n_edges] & (self.fixed_value[: self.n_edges] == 0.0)
        self.sep.alive = self.model.active & ~fixed_zero

    def _activate(self, edges: np.ndarray) -> None:
        self.model.activate(edges)
        self._refresh_alive()

    def as_tour(self, values: np.ndarray) -> np.ndarray | None:
        """The tour of an integral point, or None if it is fractional or has subtours."""
        if np.any(np.abs(values - np.round(values)) > INTEGRALITY_EPS):
            return None
        x, y = values[: self.n_edges], values[self.n_edges :]
        if len(self.sep.components(x, y)) != 1:
            return None
        chosen = np.flatnonzero(y > 0.5)
        nbrs: dict[int, list[int]] = {int(v): [] for v in chosen}
        for e in np.flatnonzero(x > 0.5):
            nbrs[int(self.eu[e])].append(int(self.ev[e]))
            nbrs[int(self.ev[e])].append(int(self.eu[e]))
        start = int(chosen[0])
        tour, prev, cur = [start], -1, start
        while True:
            nxt = nbrs[cur][0] if nbrs[cur][0] != prev else nbrs[cur][1]
            if nxt == start:
                break
            tour.append(nxt)
            prev, cur = cur, nxt
        return np.array(tour, dtype=np.int64)

    def offer(self, tour: np.ndarray) -> None:
        """A tour found on the way; kept if it beats the incumbent."""
        tour = self.instance.canonical(self.instance.validate(tour))
        cost = self.instance.tour_cost(tour)
        if cost < self.ub - 1e-12 * max(1.0, abs(self.ub)):
            self.tour, self.ub = tour, cost
            self.lb = min(self.lb, self.ub)
            self.stats.incumbent_updates += 1
            self._activate(self._tour_edges(tour))
            # fixing is a speed-up only: skipped when it would end past the deadline
            if self.root is not None and self.clock.fits(
                self.clock.expect("fix", self.n_edges, self._expect_pass(2.0))
            ):
                self._timed("fix", self.n_edges, 2.0, self.reduced_cost_fixing, *self.root)

    # --- bounds from an LP point -----------------------------------------------------------
    def _priced(self, point: LpPoint) -> tuple[np.ndarray, np.ndarray, Lagrangian]:
        """(candidate edges, their reduced costs, the point's Lagrangian) for the edges that
        are not columns and not eliminated."""
        pi = self.model.feasible_duals(point.row_duals)
        d = np.concatenate([self.model.reduced_costs(pi, self.clock), self.model.vertex_reduced_costs(pi)])
        candidates = np.flatnonzero(~self.model.active & ~self.eliminated)
        return candidates, d[candidates], Lagrangian(self.model.row_term(pi), d)

    def bound_of(self, lagrangian: Lagrangian) -> float:
        """The Lagrangian bound within the current node's bounds: eliminated edges at 0,
        global fixings and the node's fixings at their values."""
        lower = np.zeros(self.n_edges + self.instance.n)
        upper = np.ones(self.n_edges + self.instance.n)
        upper[: self.n_edges][self.eliminated] = 0.0
        lower[self.fixed] = upper[self.fixed] = self.fixed_value[self.fixed]
        lower[self.branched.index] = upper[self.branched.index] = self.branched.value
        d = lagrangian.reduced_costs
        return lagrangian.row_term + float(np.where(d >= 0.0, d * lower, d * upper).sum())

    def _fixing_limit(self) -> float:
        """A variable whose fixing would push the bound above this cannot be in a better tour."""
        if self.integral_costs:
            return self.ub - 1.0 + 1e-6 * max(1.0, abs(self.ub))
        return self.ub + 1e-7 * max(1.0, abs(self.ub))

    def reduced_cost_fixing(
        self, point: LpPoint, bound: float, candidates: np.ndarray, rc: np.ndarray, d: np.ndarray
    ) -> None:
        """Fix columns and eliminate non-column edges whose reduced cost ``d`` at the root (of
        the duals that gave the Lagrangian ``bound``) proves that they cannot be in a tour
        cheaper than the incumbent."""
        limit = self._fixing_limit()
        v = point.values
        free = ~self.fixed & np.concatenate([self.model.active, np.ones(self.instance.n, dtype=bool)])
        to_zero = free & (v < INTEGRALITY_EPS) & (bound + d > limit)
        to_one = free & (v > 1 - INTEGRALITY_EPS) & (bound - d > limit)
        out = candidates[bound + np.maximum(rc, 0.0) > limit]
        to_zero[out[self.model.active[out]]] = True  # priced in after the root
        self.eliminated[out[~self.model.active[out]]] = True
        for mask, value in ((to_zero, 0.0), (to_one, 1.0)):
            idx = np.flatnonzero(mask)
            self.model.set_bounds(idx, np.full(idx.size, value), np.full(idx.size, value))
            self.fixed[idx] = True
            self.fixed_value[idx] = value
        dead_y = np.flatnonzero(to_zero[self.n_edges :])
        if dead_y.size:  # edges at a vertex that cannot be visited
            at_dead = np.isin(self.eu, dead_y) | np.isin(self.ev, dead_y)
            self.eliminated |= at_dead & ~self.model.active
        self._refresh_alive()
        self.stats.fixed_columns = int(self.fixed.sum())
        self.stats.eliminated_edges = int(self.eliminated.sum())

    def local_fixings(self, lagrangian: Lagrangian) -> tuple[np.ndarray, np.ndarray]:
        """(index, value) of the free columns that no tour of the current node's subtree
        cheaper than the incumbent can move from their bound, by the Lagrangian of the node's
        last duals: a column at 0 with reduced cost d > 0 raises the bound by d if set to 1,
        one at 1 with d < 0 raises it by -d if set to 0.  Edges that are not columns are
        left free: a descendant may price them in."""
        bound, limit = self.bound_of(lagrangian), self._fixing_limit()
        d = lagrangian.reduced_costs
        free = np.concatenate([self.model.active, np.ones(self.instance.n, dtype=bool)]) & ~self.fixed
        free[self.branched.index] = False
        to_zero = np.flatnonzero(free & (d > 0.0) & (bound + d > limit))
        to_one = np.flatnonzero(free & (d < 0.0) & (bound - d > limit))
        return np.concatenate([to_zero, to_one]), np.concatenate([np.zeros(to_zero.size), np.ones(to_one.size)])

    # --- cut loop --------------------------------------------------------------------------
    def integer_cuts(self, values: np.ndarray) -> list[Cut]:
        """Cuts that remove an integral point with subtours."""
        x, y = values[: self.n_edges], values[self.n_edges :]
        components = self.sep.components(x, y)
        if len(components) == 1:
            return []
        self.stats.subtour_points += 1
        cuts = []
        for comp in components:
            cut = self.sep.cluster_union(comp)
            if cut is not None:
                cuts.append(cut)
        return cuts + self.sep.pairwise(x, y, 0.5, clock=self.clock)

    def _separate(self, values: np.ndarray, blossoms: bool) -> list[Cut]:
        x, y = values[: self.n_edges], values[self.n_edges :]
        if np.all(np.abs(values - np.round(values)) <= INTEGRALITY_EPS):
            return self.integer_cuts(np.round(values))
        cuts = self._timed(
            "vertex-cluster", self.n_edges, 2.0, self.sep.vertex_cluster, x, y, self.settings.min_violation
        )
        self.clock.check(self.clock.expect("support", self.n_edges, self._expect_pass(2.0)))
        cuts += self.sep.pairwise(x, y, self.settings.min_violation, self.settings.max_cuts_per_round, clock=self.clock)
        return cuts + self._blossoms(x) if blossoms else cuts

    def _blossoms(self, x: np.ndarray) -> list[Cut]:
        found = self._timed("blossoms", self.n_edges, 4.0, self.sep.cluster_blossoms, x, self.settings.min_violation)
        self.stats.blossoms += len(found)
        return found

    def _blossoms_paid(self, root_bound: float) -> bool:
        """Whether the tree separates blossoms: only where they raised the root bound.  On
        warehouse (regions of shelves, random picks) the root blossoms closed none of the
        gap, and below the root they cost 1.7 LPs a node instead of 1.1 without saving
        nodes (warehouse-017 went from proven in 44 s to a timeout at 60 s); on 30ch150,
        31pr152 and 45ts225 they closed 8-26% of it, and 31pr152, open after 3,000 nodes
        without them, was proven in 618."""
        if self.blossom_base is None or root_bound == -math.inf:
            return False
        gap = self.ub - self.blossom_base  # an empty LP (root_bound inf) closed all of it
        gain = (min(root_bound, self.ub) - self.blossom_base) / gap if gap > 0 else 0.0
        self.stats.blossom_root_gain = gain
        return gain >= self.settings.blossom_tree_gain

    def cut_loop(self, at_root: bool) -> tuple[LpPoint | None, float, bool]:
        """LP rounds at the current node until no cut is violated (or the bound stalls) and no
        edge prices out, or the node can be pruned.  Returns the last LP point, the node's
        bound (inf for an infeasible node, -inf if no LP was solved) and whether the loop
        finished (False: out of time, see :attr:`out_of_time`; an LP failure with time left
        raises).

        Under a deadline every step after the LP (pricing, fixing, separation) runs only if it
        is expected to end by then (:class:`~solvers.exact.clock.Clock`): an LP point whose
        pricing did not run gives no bound (the edges that are not columns are unpriced)."""
        try:
            return self._cut_rounds(at_root)
        except OutOfTime:
            self.out_of_time = True
            return self._last_point, self._last_bound, False

    def _cut_rounds(self, at_root: bool) -> tuple[LpPoint | None, float, bool]:
        point, node_bound, best, stalled, rounds = None, -math.inf, -math.inf, 0, 0
        # the root adds blossoms once the GSECs are exhausted, so that their gain is measured
        blossoms = bool(self.settings.cluster_blossoms) and not at_root and self.blossoms_in_tree
        self._last_point, self._last_bound = None, -math.inf
        self.last_lagrangian: Lagrangian | None = None
        while True:
            self.clock.check()
            new_point = self.model.solve_lp(self.time_left())
            self.stats.lp_solves += 1
            if new_point is None:
                if self.model.infeasible:
                    self.stats.infeasible_lps += 1
                    missing = np.flatnonzero(~self.model.active & ~self.eliminated)
                    if missing.size:  # the columns may be what is missing
                        self._activate(missing)
                        continue
                    return None, math.inf, True
                if self.model.timed_out or self.time_left() <= 0:
                    self.out_of_time = True
                    return point, node_bound, False
                raise RuntimeError(f"HiGHS LP ended with status {self.model.last_status}")
            # pricing: passes over the edges (timed here) and products of the cut rows'
            # vertex sets (timed as "gemm" in GtspModel.reduced_costs)
            self.clock.check(self.clock.expect("price", self.n_edges, self._expect_pass(4.0)))
            began, gemm = time.perf_counter(), self.clock.spent.get("gemm", 0.0)
            candidates, rc, lagrangian = self._priced(new_point)
            bound = self.bound_of(lagrangian)
            if self.clock.limited:
                self.clock.record(
                    "price", self.n_edges, time.perf_counter() - began - (self.clock.spent.get("gemm", 0.0) - gemm)
                )
            point = new_point
            node_bound = max(node_bound, bound)
            self._last_point, self._last_bound = point, node_bound
            self.last_lagrangian = lagrangian
            if at_root:
                self._raise_bound(bound)
                self.root = (point, bound, candidates, rc, lagrangian.reduced_costs)
            if self.prunable(node_bound):
                break
            if at_root:
                self._timed(
                    "fix",
                    self.n_edges,
                    2.0,
                    self.reduced_cost_fixing,
                    point,
                    bound,
                    candidates,
                    rc,
                    lagrangian.reduced_costs,
                )
            # edges eliminated and columns fixed since pricing no longer weaken the bound
            keep = ~self.eliminated[candidates]
            candidates, rc = candidates[keep], rc[keep]
            bound = self.bound_of(lagrangian)
            node_bound = max(node_bound, bound)
            self._last_bound = node_bound
            if at_root:
                self._raise_bound(bound)
            if self.prunable(node_bound):
                break
            self.stats.purged_cuts += self.model.purge(point, self.settings.purge_age)
            tour = self.as_tour(point.values)
            if tour is not None:
                self.offer(tour)
                if self.prunable(node_bound):
                    break
            integral = bool(np.all(np.abs(point.values - np.round(point.values)) <= INTEGRALITY_EPS))
            rounds += 1
            tired = stalled >= self.settings.stall_rounds or (not at_root and rounds > self.settings.node_rounds)
            stop_cutting = tired and not integral
            cuts = [] if stop_cutting else self._separate(point.values, blossoms)
            negative = np.flatnonzero(rc < -PRICING_EPS)
            if not cuts and negative.size == 0:
                if not (at_root and self.settings.cluster_blossoms and self.blossom_base is None) or integral:
                    break
                self.blossom_base, blossoms, stalled = node_bound, True, 0
                cuts = self._blossoms(point.values[: self.n_edges])
                if not cuts:
                    break
            if cuts:
                self.model.add(cuts)
                self.stats.cuts += len(cuts)
                if best == -math.inf or point.objective > best + 1e-5 * max(1.0, abs(best)):
                    best, stalled = point.objective, 0
                else:
                    stalled += 1
            if negative.size:
                order = negative[np.argsort(rc[negative])][: self.instance.n]
                self._activate(candidates[order])
                self.stats.priced_edges += order.size
        return point, node_bound, True

    # --- the tree --------------------------------------------------------------------------
    def _enter(self, fixings: Fixings) -> bool:
        """Set the LP bounds of a node; False if its fixings contradict global fixings."""
        if np.any(self.fixed[fixings.index] & (self.fixed_value[fixings.index] != fixings.value)):
            return False
        cols = self.branched.index
        if cols.size:
            lower = np.where(self.fixed[cols], self.fixed_value[cols], 0.0)
            upper = np.where(self.fixed[cols], self.fixed_value[cols], 1.0)
            self.model.set_bounds(cols, lower, upper)
        self.model.set_bounds(fixings.index, fixings.value, fixings.value)
        self.branched = fixings
        return True

    def branching_split(self, point: LpPoint, decided: set[int]):
        """The decisions of the two children (each a tuple of (full index, value)), or None
        if the point is integral.  ``decided``: variables the node has fixed already (a
        fixed variable is integral at the point, so only the y candidates need the check).

        With fractional y: strong branching on the y_v closest to 1/2 (a few dual simplex
        iterations for y_v = 0 and y_v = 1 each, product score), because a node costs several
        LPs and cut rounds and a smaller tree pays for the probes; splitting a cluster's
        vertices in halves (SOS-style) gave larger trees here.  With y integral: the x_e
        closest to 1/2.
        """
        y = point.values[self.n_edges :]
        frac = np.minimum(y, 1.0 - y)
        candidates = [
            self.n_edges + int(v)
            for v in np.argsort(-frac, kind="stable")[: self.settings.strong_candidates]
            if frac[v] > INTEGRALITY_EPS
        ]
        candidates = [i for i in candidates if i not in decided and not self.fixed[i]]
        if not candidates:
            x = point.values[: self.n_edges]
            frac = np.minimum(x, 1.0 - x)
            e = int(np.argmax(frac))
            if frac[e] <= INTEGRALITY_EPS:
                return None
            return ((e, 1.0),), ((e, 0.0),)
        best, best_score = candidates[0], -1.0
        if len(candidates) > 1:
            for i in candidates:
                down, up = self.clock.run(
                    "probe", 1.0, self.model.probe, i, (0.0, 1.0), self.settings.strong_iterations, self.time_left()
                )
                score = max(down - point.objective, 1e-6) * max(up - point.objective, 1e-6)
                if score > best_score:
                    best, best_score = i, score
        return ((best, 1.0),), ((best, 0.0),)

    def run(self) -> None:
        """Best-first branch and cut until the gap closes or a limit is reached."""
        point, bound, finished = self.cut_loop(at_root=True)
        if point is None and bound == math.inf:
            self._raise_bound(bound)  # nothing beats the incumbent: the restricted LP is empty
        self.stats.root_bound = self.lb
        self.stats.root_seconds = time.perf_counter() - self.t0
        self.blossoms_in_tree = self._blossoms_paid(bound)
        if point is None or self.closed() or not finished:
            return
        heap: list[Node] = []
        pruned_floor = math.inf  # the least bound of a pruned node: the final bound's cap
        created = 0

        def branch(point: LpPoint, bound: float, fixings: Fixings) -> None:
            nonlocal created, pruned_floor
            if self.prunable(bound):
                pruned_floor = min(pruned_floor, bound)
                return
            if fixings.branchings and self.last_lagrangian is not None:  # the root fixed globally
                index, value = self.local_fixings(self.last_lagrangian)
                self.stats.locally_fixed += int(index.size)
                fixings = fixings.plus(index, value)
            try:
                split = self.branching_split(point, set(fixings.index.tolist()))
            except OutOfTime:  # strong branching cut short: the node stays open, its bound too
                created += 1
                heapq.heappush(heap, Node(bound, (-fixings.branchings, created), fixings))
                raise
            if split is None:
                raise RuntimeError("integral LP point that is neither pruned nor cut off")
            for side in split:
                created += 1
                index = np.array([i for i, _ in side], dtype=np.int64)
                value = np.array([v for _, v in side])
                child = fixings.plus(index, value, branchings=len(side))
                heapq.heappush(heap, Node(bound, (-child.branchings, created), child))

        try:
            branch(point, bound, Fixings.none())
            while heap:
                if self.time_left() <= 0:
                    self.out_of_time = True
                    break
                limit = self.settings.max_nodes
                if limit is not None and self.stats.nodes >= limit:
                    break
                node = heapq.heappop(heap)
                if self.prunable(node.bound):
                    pruned_floor = min(pruned_floor, node.bound)
                    continue
                self._raise_bound(min(node.bound, heap[0].bound) if heap else node.bound)
                self.stats.nodes += 1
                self.stats.max_depth = max(self.stats.max_depth, node.fixings.branchings)
                if not self._enter(node.fixings):
                    continue  # contradicts reduced-cost fixing: no tour there beats the incumbent
                point, bound, finished = self.cut_loop(at_root=False)
                if not finished:
                    heapq.heappush(heap, node)  # out of time: its parent's bound still holds
                    break
                if point is not None:  # else infeasible
                    branch(point, max(bound, node.bound), node.fixings)
        except OutOfTime:
            self.out_of_time = True
        self._enter(Fixings.none())
        self.stats.open_nodes = len(heap)
        self.lb = min(
            self.ub, self._rounded(pruned_floor), min((self._rounded(n.bound) for n in heap), default=math.inf)
        )
