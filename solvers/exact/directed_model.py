"""The asymmetric GTSP integer program in HiGHS, every inter-cluster arc a column.

Variables live in one "full" index space: x_a for every arc u -> v between vertices of
different clusters (index a < n_arcs, arcs in row-major order of (u, v)) and y_v for every
vertex (index n_arcs + v); the HiGHS columns are the same until :meth:`ArcModel.remove` takes
out the columns that reduced costs fix to 0, after which every point and cut is translated at
this class's boundary (callers see the full space only).  Rows: out-degree
x(delta+(v)) = y_v and in-degree x(delta-(v)) = y_v for every vertex, y(C) = 1 for every
cluster, then the cuts (:mod:`.directed_cuts`).  With m >= 3 clusters a tour uses each arc at
most once, so x is binary; smaller instances are enumerated (:mod:`.small`).

Unlike the undirected :mod:`.model`, every arc is a column from the start: the asymmetric
instances at hand have at most 217 vertices (about 45,000 arcs), where an LP over all arcs
solves in well under a second, so neither a sparse core nor pricing is needed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import highspy
import numpy as np

from gtspbench.instance import Instance
from solvers.exact.model import check_status, new_highs

# MIP options beside mip_rel_gap = 0: HiGHS's restarts and symmetry detection off.  Measured
# (CPU seconds, 2-core machine at load 6): 9p43 7.1 -> 1.1, 12ftv55 0.42 -> 0.32, other files
# unchanged; with mip_heuristic_effort 0 instead, 9p43 took 2.6.
# Presolve off as well: after :meth:`ArcModel.remove` it finds little (dubins-000: 7,251 ->
# 7,229 columns) in 1-3 s that neither its time limit nor the interrupt callback can cut short
# (a MIP started 1.4 s before a 3 s deadline ended 0.8-1.1 s past it).  Measured with the
# columns removed, 2-core AMD EPYC, both settings side by side, seconds to proof at a 90 s
# limit (presolve on -> off): dubins-000 timeout (93.9) -> 69.8, -001 46.0 -> 27.4, -004
# 40.3 -> 13.3, -013 35.1 -> 30.0, -015 45.1 -> 22.4; 65rbg323 20.9 -> 9.7, 72rbg358 13.3 -> 8.9,
# 12ftv55 0.43 -> 1.04; the 3 s solve of dubins-000 ends 0.13 s past its deadline.
MIP_OPTIONS: dict[str, float | bool | str] = {
    "mip_rel_gap": 0.0,
    "mip_allow_restart": False,
    "mip_detect_symmetry": False,
    "presolve": "off",
}
# HiGHS's own time limit is not enough for a MIP: solves of dubins-000 ended 1-3 s past a
# 17-55 s limit, and one of a 60 s sweep 26 s past it (load 6).  A MIP-interrupt callback at
# the deadline still let a dubins-003 solve run 7.5 s past it (its root LP and cuts, where
# that callback is not called); with a simplex-interrupt callback as well, 0.1-0.7 s.


@dataclass
class ArcCut:
    """A row ``lower <= sum value * var <= upper`` in the full index space; ``key`` identifies
    it (the same cut is never added twice)."""

    index: np.ndarray
    value: np.ndarray
    lower: float
    upper: float
    key: bytes


@dataclass
class MipResult:
    """What one MIP solve proved: its status, the best point it found (None if none), that
    point's objective, the dual bound and the branch-and-bound nodes it used."""

    status: highspy.HighsModelStatus
    values: np.ndarray | None
    objective: float
    dual_bound: float
    nodes: int


def _csr(
    rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, n_rows: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(starts, index, value) of the rows given as (row, col, value) triples."""
    order = np.lexsort((cols, rows))
    starts = np.zeros(n_rows, dtype=np.int32)
    starts[1:] = np.cumsum(np.bincount(rows, minlength=n_rows))[:-1]
    return starts, cols[order].astype(np.int32), vals[order].astype(np.float64)


class ArcModel:
    """The HiGHS object holding the directed formulation and every cut added to it."""

    def __init__(self, instance: Instance):
        cluster_of = instance.cluster_of
        self.n, self.m = instance.n, instance.m
        tail, head = np.nonzero(cluster_of[:, None] != cluster_of[None, :])
        self.tail, self.head = tail.astype(np.int64), head.astype(np.int64)
        self.n_arcs = int(self.tail.size)
        self.n_cols = self.n_arcs + self.n
        self.arc_id = np.full((self.n, self.n), -1, dtype=np.int64)
        self.arc_id[self.tail, self.head] = np.arange(self.n_arcs)
        self.cost = instance.costs[self.tail, self.head]
        self.keys: set[bytes] = set()
        self.n_cuts = 0
        self._interrupt_at: float | None = None  # the deadline of the MIP solve under way
        self.full_of_column = np.arange(self.n_cols)  # HiGHS column -> full index
        self.alive_column = np.arange(self.n_cols)  # full index -> HiGHS column (-1: removed)
        self.h = h = new_highs()
        check_status(h.addVars(self.n_cols, np.zeros(self.n_cols), np.ones(self.n_cols)), "addVars")
        check_status(h.changeColsCost(self.n_arcs, np.arange(self.n_arcs, dtype=np.int32), self.cost), "changeColsCost")
        arcs, ys = np.arange(self.n_arcs), self.n_arcs + np.arange(self.n)
        # rows 0..n-1: out-degree of v; n..2n-1: in-degree of v; 2n..2n+m-1: cluster of c
        rows = np.concatenate(
            [self.tail, self.n + self.head, np.arange(self.n), self.n + np.arange(self.n), 2 * self.n + cluster_of]
        )
        cols = np.concatenate([arcs, arcs, ys, ys, ys])
        vals = np.concatenate([np.ones(2 * self.n_arcs), np.full(2 * self.n, -1.0), np.ones(self.n)])
        n_rows = 2 * self.n + self.m
        lower = np.concatenate([np.zeros(2 * self.n), np.ones(self.m)])
        starts, index, value = _csr(rows, cols, vals, n_rows)
        check_status(h.addRows(n_rows, lower, lower, index.size, starts, index, value), "addRows")

    @property
    def n_rows(self) -> int:
        return self.h.getNumRow()

    def add(self, cuts: list[ArcCut]) -> None:
        """Add cut rows (given in the full space; a removed column's term is dropped, as that
        column is 0)."""
        if not cuts:
            return
        columns = [self.alive_column[c.index] for c in cuts]
        alive = [col >= 0 for col in columns]
        lengths = np.array([int(a.sum()) for a in alive])
        starts = np.zeros(len(cuts), dtype=np.int32)
        starts[1:] = np.cumsum(lengths)[:-1]
        index = np.concatenate([col[a] for col, a in zip(columns, alive)]).astype(np.int32)
        value = np.concatenate([c.value[a] for c, a in zip(cuts, alive)]).astype(np.float64)
        check_status(
            self.h.addRows(
                len(cuts),
                np.array([c.lower for c in cuts]),
                np.array([c.upper for c in cuts]),
                index.size,
                starts,
                index,
                value,
            ),
            "addRows",
        )
        self.keys.update(c.key for c in cuts)
        self.n_cuts += len(cuts)

    def point_of(self, tour: np.ndarray) -> np.ndarray:
        """The full-space point of a tour (its arcs and vertices at 1)."""
        values = np.zeros(self.n_cols)
        values[self.arc_id[tour, np.roll(tour, -1)]] = 1.0
        values[self.n_arcs + tour] = 1.0
        return values

    def _interrupt(self, event) -> None:
        """HiGHS's MIP-interrupt callback: stop once the deadline has passed."""
        if self._interrupt_at is not None and time.perf_counter() >= self._interrupt_at:
            event.data_in.user_interrupt = True

    def _run(self, time_limit: float) -> highspy.HighsModelStatus:
        # HiGHS's time limit counts its run time over every run() of this object
        self.h.setOptionValue("time_limit", self.h.getRunTime() + max(time_limit, 1e-3))
        self.h.run()
        return self.h.getModelStatus()

    def solve_lp(self, time_limit: float) -> tuple[highspy.HighsModelStatus, float, np.ndarray]:
        """(status, objective, values) of the LP relaxation with the current cuts; the
        objective and values mean something only when the status is optimal."""
        status = self._run(time_limit)
        if status != highspy.HighsModelStatus.kOptimal:
            return status, np.nan, np.zeros(0)
        values = self._full(np.asarray(self.h.getSolution().col_value, dtype=np.float64))
        return status, self.h.getInfo().objective_function_value, values

    def remove(self, index: np.ndarray) -> None:
        """Delete the columns of full ``index`` (each 0 in every tour the search still wants):
        HiGHS's MIP presolve would remove them itself, but in one pass over every nonzero that
        its time limit and interrupt callback cannot stop (dubins-000: 38,302 of 45,577
        columns, 1.1 M nonzeros; the MIP started 1.4 s before a 3 s deadline ended 0.8 s past
        it, 1.9 s on a slower machine)."""
        if not index.size:
            return
        remove = np.unique(self.alive_column[index])
        remove = remove[remove >= 0].astype(np.int32)
        check_status(self.h.deleteCols(remove.size, remove), "deleteCols")
        keep = np.ones(self.full_of_column.size, dtype=bool)
        keep[remove] = False
        self.full_of_column = self.full_of_column[keep]
        self.alive_column = np.full(self.n_cols, -1, dtype=np.int64)
        self.alive_column[self.full_of_column] = np.arange(self.full_of_column.size)

    def _full(self, column_values: np.ndarray) -> np.ndarray:
        """A full-space vector of per-column values (0 at the removed columns)."""
        values = np.zeros(self.n_cols)
        values[self.full_of_column] = column_values
        return values

    def reduced_costs(self) -> np.ndarray:
        """The column duals of the last LP solved (full space)."""
        return self._full(np.asarray(self.h.getSolution().col_dual, dtype=np.float64))

    def make_integral(self) -> None:
        """Turn every column binary: from here on :meth:`solve_mip` solves the integer
        program with the current cuts (mip_rel_gap 0: its default 1e-4 is not exact)."""
        for key, value in MIP_OPTIONS.items():
            check_status(self.h.setOptionValue(key, value), f"setOptionValue({key})")
        n_columns = self.h.getNumCol()
        integrality = np.full(n_columns, highspy.HighsVarType.kInteger)
        check_status(
            self.h.changeColsIntegrality(n_columns, np.arange(n_columns, dtype=np.int32), integrality),
            "changeColsIntegrality",
        )

    def solve_mip(self, deadline: float | None, node_limit: int | None, start: np.ndarray) -> MipResult:
        """The integer program with the current cuts, from the feasible point ``start``,
        stopped at ``deadline`` (a time.perf_counter() value; None: no limit)."""
        h = self.h
        limit = node_limit if node_limit is not None else highspy.kHighsIInf
        check_status(h.setOptionValue("mip_max_nodes", int(limit)), "setOptionValue(mip_max_nodes)")
        n_columns = h.getNumCol()
        check_status(
            h.setSolution(n_columns, np.arange(n_columns, dtype=np.int32), start[self.full_of_column]), "setSolution"
        )
        self._interrupt_at = deadline
        if deadline is not None:  # once each: a repeat is ignored
            h.cbMipInterrupt.subscribe(self._interrupt)
            h.cbSimplexInterrupt.subscribe(self._interrupt)
        status = self._run(math.inf if deadline is None else deadline - time.perf_counter())
        info = h.getInfo()
        values = None
        if info.primal_solution_status == highspy.SolutionStatus.kSolutionStatusFeasible:
            values = self._full(np.asarray(h.getSolution().col_value, dtype=np.float64))
        return MipResult(status, values, info.objective_function_value, info.mip_dual_bound, int(info.mip_node_count))
