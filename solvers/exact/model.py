"""The LP relaxation of the undirected GTSP integer program in HiGHS, over a growing set of
edge columns (branching is done by :mod:`.branch_and_cut`).

Variables live in one "full" index space: x_e for every edge between vertices of different
clusters (index e < n_edges, edges u < v in :func:`inter_cluster_edges` order) and y_v for
every vertex (index n_edges + v).  Rows: x(delta(v)) = 2 y_v for every vertex, y(C) = 1 for
every cluster, then the cuts.  With m >= 3 clusters a tour uses each edge at most once, so x is
binary; smaller instances are enumerated instead (:mod:`.small`).

Only some edges are HiGHS columns (a sparse core, then whatever pricing adds): all y columns
come first, then edge columns in the order they were activated.  An edge that is not a
column is priced from the duals: its reduced cost is c_e - pi_u - pi_v - the duals of the
cut rows it would belong to, so every cut row keeps its vertex sets.  Cut rows that stay slack
for a while are deleted (the separator finds them again if they are ever violated).
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass

import highspy
import numpy as np

from solvers.exact.clock import Clock
from solvers.exact.cuts import Cut, Rows

# expected seconds per unit of K * n^2 of a vertex-set product before one was timed: about
# 0.2e-9 was measured (one BLAS thread, n = 1,000), so this overestimates it 5-fold
GEMM_SECONDS = 1e-9


@dataclass
class LpPoint:
    """An LP optimum in the full index space (inactive edges read as 0), with the row duals."""

    objective: float
    values: np.ndarray
    reduced_costs: np.ndarray  # of active columns; NaN for inactive edges
    row_duals: np.ndarray
    row_values: np.ndarray


_BANNER_SHOWN = False

# HiGHS options set on every Highs object before its first run: one worker slot is one core.
# ``threads`` sizes HiGHS's task scheduler, which is global to the process and made by the first
# run() of any Highs object, so the option alone is not enough (see :func:`_one_thread`);
# ``parallel`` off keeps the LP solver serial whatever the scheduler has.
ONE_CORE_OPTIONS: dict[str, bool | int | str] = {"output_flag": False, "threads": 1, "parallel": "off"}


def _one_thread() -> None:
    """Drop HiGHS's global scheduler if an earlier run made it with more than one thread.

    The scheduler is made once per process (by the first run() of any Highs object) with that
    object's ``threads``, and later objects asking for 1 thread silently get the old one:
    measured with highspy 1.16, a threads=0 run left 2 scheduler threads that a threads=1
    object then used.  Resetting it lets the next run make a 1-thread scheduler."""
    if highspy.Highs.getThreadSchedulerNumThreads() > 1:
        highspy.Highs.resetGlobalScheduler(True)


def new_highs() -> highspy.Highs:
    """A HiGHS instance with :data:`ONE_CORE_OPTIONS`.  The first one of a process prints
    HiGHS' banner to stdout from C++, before any option can silence it, so that one is made
    with stdout (fd 1) on /dev/null: a solver's output must never reach ``solve --json``'s
    document."""
    global _BANNER_SHOWN
    if _BANNER_SHOWN:
        h = highspy.Highs()
    else:
        sys.stdout.flush()
        saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(null, 1)
            h = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            os.close(null)
        _BANNER_SHOWN = True
    for key, value in ONE_CORE_OPTIONS.items():
        check_status(h.setOptionValue(key, value), f"setOptionValue({key})")
    _one_thread()
    return h


def check_status(status: highspy.HighsStatus, what: str) -> None:
    """HiGHS reports bad input by status, not by exception: never let one pass silently."""
    if status == highspy.HighsStatus.kError:
        raise RuntimeError(f"HiGHS {what} failed")


def inter_cluster_edges(cluster_of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All vertex pairs u < v in different clusters."""
    n = cluster_of.shape[0]
    iu, iv = np.triu_indices(n, 1)
    keep = cluster_of[iu] != cluster_of[iv]
    return iu[keep].astype(np.int64), iv[keep].astype(np.int64)


class GtspModel:
    """The HiGHS object holding the formulation, the active edge columns and every cut."""

    def __init__(
        self,
        costs: np.ndarray,
        cluster_of: np.ndarray,
        eu: np.ndarray,
        ev: np.ndarray,
        edge_cost: np.ndarray | None = None,
    ):
        self.n = cluster_of.shape[0]
        self.m = int(cluster_of.max()) + 1
        self.cluster_of = cluster_of
        self.eu, self.ev = eu, ev
        self.n_edges = eu.shape[0]
        self.edge_cost = costs[eu, ev] if edge_cost is None else edge_cost
        self.edge_col = np.full(self.n_edges, -1, dtype=np.int64)
        self.col_edge: list[int] = []
        self.first_cut_row = self.n + self.m
        self.cuts: list[Cut] = []  # row first_cut_row + i holds cuts[i]
        self.keys: set[bytes] = set()  # keys of the cuts in the model
        self.slack_age = np.zeros(0, dtype=np.int64)
        self._set_cache: dict[bool, tuple[np.ndarray, np.ndarray]] | None = None
        h = new_highs()
        self.h = h
        self.infeasible = self.timed_out = False
        self.last_status = highspy.HighsModelStatus.kNotset
        h.addCols(
            self.n,
            np.zeros(self.n),
            np.zeros(self.n),
            np.ones(self.n),
            0,
            np.zeros(0, np.int32),
            np.zeros(0, np.int32),
            np.zeros(0),
        )
        # degree rows 0..n-1 (edge entries come with the columns), cluster rows n..n+m-1
        ys = np.arange(self.n)
        order = np.argsort(cluster_of, kind="stable")
        starts = np.zeros(self.m, dtype=np.int32)
        starts[1:] = np.cumsum(np.bincount(cluster_of, minlength=self.m))[:-1]
        h.addRows(
            self.n,
            np.zeros(self.n),
            np.zeros(self.n),
            self.n,
            ys.astype(np.int32),
            ys.astype(np.int32),
            np.full(self.n, -2.0),
        )
        h.addRows(self.m, np.ones(self.m), np.ones(self.m), self.n, starts, order.astype(np.int32), np.ones(self.n))

    # --- columns ---------------------------------------------------------------------------
    @property
    def n_cols(self) -> int:
        return self.n + len(self.col_edge)

    @property
    def n_rows(self) -> int:
        return self.h.getNumRow()

    @property
    def active(self) -> np.ndarray:
        return self.edge_col >= 0

    def _gsec_sets(self, crossing: bool) -> tuple[np.ndarray, np.ndarray]:
        """(HiGHS row of each set, stacked vertex sets) of the cut rows of one form: a row of
        the inside form with ``more_sets`` (a blossom) has one entry per set."""
        if self._set_cache is None:
            cache = {}
            for form in (False, True):
                rows = [
                    (i, s) for i, c in enumerate(self.cuts) if c.crossing == form for s in (c.vertex_set, *c.more_sets)
                ]
                sets = np.array([s for _, s in rows]) if rows else np.zeros((0, self.n), dtype=bool)
                index = np.array([i for i, _ in rows], dtype=np.int64)
                cache[form] = (self.first_cut_row + index, sets)
            self._set_cache = cache
        return self._set_cache[crossing]

    def activate(self, edges: np.ndarray) -> None:
        """Add edge columns, with their entries in the degree rows and in every GSEC row they
        belong to."""
        edges = edges[self.edge_col[edges] < 0]
        if edges.size == 0:
            return
        u, v = self.eu[edges], self.ev[edges]
        rows_in, sets_in = self._gsec_sets(False)
        rows_x, sets_x = self._gsec_sets(True)
        member_in = sets_in[:, u] & sets_in[:, v]  # (K_in, new)
        member_x = sets_x[:, u] != sets_x[:, v]  # (K_x, new)
        # column j: its degree rows u_j, v_j, then its "inside" GSEC rows, then its crossing
        # ones, each in row order (a per-column Python loop cost 50-80 ms on n = 1,000)
        j_in, k_in = np.nonzero(member_in.T)
        j_x, k_x = np.nonzero(member_x.T)
        new = np.arange(edges.size)
        column = np.concatenate([new, new, j_in, j_x])
        group = np.concatenate(
            [
                np.zeros(2 * edges.size, dtype=np.int64),
                np.ones(j_in.size, dtype=np.int64),
                np.full(j_x.size, 2, dtype=np.int64),
            ]
        )
        rows = np.concatenate([u, v, rows_in[k_in], rows_x[k_x]])
        order = np.lexsort((rows, group, column))
        index = rows[order].astype(np.int32)
        starts = np.zeros(edges.size, dtype=np.int32)
        starts[1:] = np.cumsum(np.bincount(column, minlength=edges.size))[:-1]
        check_status(
            self.h.addCols(
                edges.size,
                self.edge_cost[edges],
                np.zeros(edges.size),
                np.ones(edges.size),
                index.size,
                starts,
                index,
                np.ones(index.size),
            ),
            "addCols",
        )
        self.edge_col[edges] = self.n_cols + np.arange(edges.size)
        self.col_edge.extend(edges.tolist())

    def _to_cols(self, index: np.ndarray) -> np.ndarray:
        """Full-space indices of active variables -> HiGHS columns."""
        is_edge = index < self.n_edges
        cols = np.empty(index.size, dtype=np.int64)
        cols[is_edge] = self.edge_col[index[is_edge]]
        cols[~is_edge] = index[~is_edge] - self.n_edges
        if np.any(cols < 0):
            raise ValueError("row refers to an edge that is not a column")
        return cols

    def to_full(self, col_values: np.ndarray) -> np.ndarray:
        """HiGHS column values -> the full index space (edges that are not columns: 0)."""
        full = np.zeros(self.n_edges + self.n)
        full[self.n_edges :] = col_values[: self.n]
        full[np.array(self.col_edge, dtype=np.int64)] = col_values[self.n :]
        return full

    # --- rows ------------------------------------------------------------------------------
    def add(self, cuts: list[Cut]) -> None:
        """Add cut rows given in the full index space."""
        if not cuts:
            return
        rows = Rows.stack(cuts)
        cols = self._to_cols(rows.index).astype(np.int32)
        check_status(
            self.h.addRows(rows.count, rows.lower, rows.upper, cols.size, rows.starts, cols, rows.value), "addRows"
        )
        self.cuts.extend(cuts)
        self.keys.update(c.key for c in cuts)
        self.slack_age = np.concatenate([self.slack_age, np.zeros(len(cuts), dtype=np.int64)])
        self._set_cache = None

    def purge(self, point: LpPoint, max_age: int) -> int:
        """Delete cut rows that have been slack (by more than 1e-6) for ``max_age`` LP
        points in a row; returns how many."""
        if not self.cuts:
            return 0
        act = point.row_values[self.first_cut_row :]
        lower = np.array([c.lower for c in self.cuts])
        upper = np.array([c.upper for c in self.cuts])
        slack = np.minimum(act - lower, upper - act)
        self.slack_age = np.where(slack > 1e-6, self.slack_age + 1, 0)
        drop = np.flatnonzero(self.slack_age >= max_age)
        if drop.size == 0:
            return 0
        check_status(self.h.deleteRows(drop.size, (self.first_cut_row + drop).astype(np.int32)), "deleteRows")
        keep = np.ones(len(self.cuts), dtype=bool)
        keep[drop] = False
        for i in drop:
            self.keys.discard(self.cuts[i].key)
        self.cuts = [c for c, k in zip(self.cuts, keep) if k]
        self.slack_age = self.slack_age[keep]
        self._set_cache = None
        return int(drop.size)

    def set_bounds(self, index: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Bounds of active variables (full index space, no repeats): fixing and branching."""
        if index.size:
            cols = self._to_cols(index).astype(np.int32)
            check_status(
                self.h.changeColsBounds(
                    cols.size, cols, np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
                ),
                "changeColsBounds",
            )

    def reduced_costs(self, row_duals: np.ndarray, clock: Clock | None = None) -> np.ndarray:
        """Reduced cost of every edge (a column or not) under the given row duals: every cut
        row holds a vertex set that says which edges it contains.  On columns that are not
        fixed it equals HiGHS's reduced cost (a fixed column may be missing from rows made
        while it was fixed).  With a ``clock``, each product of the rows' vertex sets (K n^2
        for K rows: 0.05-0.1 s at n = 1,000 and a few hundred cuts) runs only if it is
        expected to end by the deadline (else OutOfTime)."""
        clock = clock or Clock(None)
        rc = self.edge_cost - row_duals[self.eu] - row_duals[self.ev]
        rows_in, sets_in = self._gsec_sets(False)
        if rows_in.size:
            rc -= self._pair_sums(sets_in, row_duals[rows_in], clock)
        rows_x, sets_x = self._gsec_sets(True)
        if rows_x.size:
            # [u in S] != [v in S]  =  S_u + S_v - 2 S_u S_v
            mu = row_duals[rows_x]
            linear = sets_x.astype(np.float64).T @ mu
            rc -= linear[self.eu] + linear[self.ev]
            rc += 2.0 * self._pair_sums(sets_x, mu, clock)
        return rc

    # --- the Lagrangian bound ------------------------------------------------------------------
    def feasible_duals(self, row_duals: np.ndarray) -> np.ndarray:
        """The row duals with the sign each row's sense allows (a >= row's at least 0, a <= row's
        at most 0; degree and cluster rows are equalities): HiGHS's may be off by its
        tolerance, and a dual of the wrong sign would take an infinite row bound."""
        pi = np.array(row_duals, dtype=np.float64, copy=True)
        if self.cuts:
            lower, upper = self._cut_bounds()
            cut = pi[self.first_cut_row :]
            cut[(cut > 0) & np.isinf(lower)] = 0.0
            cut[(cut < 0) & np.isinf(upper)] = 0.0
        return pi

    def _cut_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([c.lower for c in self.cuts], dtype=np.float64), np.array(
            [c.upper for c in self.cuts], dtype=np.float64
        )

    def vertex_reduced_costs(self, pi: np.ndarray) -> np.ndarray:
        """d_y = 0 - (column of y)^T pi: -2 in its degree row, 1 in its cluster row, and its
        entry in each cut row."""
        d = 2.0 * pi[: self.n] - pi[self.n + self.cluster_of]
        for i, c in enumerate(self.cuts):
            ys = c.index >= self.n_edges
            if ys.any():
                np.subtract.at(d, c.index[ys] - self.n_edges, pi[self.first_cut_row + i] * c.value[ys])
        return d

    def row_term(self, pi: np.ndarray) -> float:
        """Sum over the rows of pi_r times the row bound its sign picks (lower for pi_r > 0)."""
        total = float(pi[self.n : self.n + self.m].sum())  # cluster rows: = 1; degree rows: = 0
        if self.cuts:
            lower, upper = self._cut_bounds()
            cut = pi[self.first_cut_row :]
            pos, neg = cut > 0, cut < 0
            total += float(cut[pos] @ lower[pos] + cut[neg] @ upper[neg])
        return total

    def _pair_sums(self, sets: np.ndarray, weights: np.ndarray, clock: Clock) -> np.ndarray:
        """sum_k weights_k [u in S_k] [v in S_k] for every edge (u, v)."""
        work = float(sets.shape[0]) * self.n * self.n

        def product() -> np.ndarray:
            s = sets.astype(np.float64)
            return (s.T @ (weights[:, None] * s))[self.eu, self.ev]

        return clock.run("gemm", work, product, fallback=GEMM_SECONDS * work)

    # --- solving ---------------------------------------------------------------------------
    def solve_lp(self, time_limit: float) -> LpPoint | None:
        """The LP relaxation with the current columns, bounds and cuts; None unless optimal
        (see :attr:`infeasible`, :attr:`timed_out`, :attr:`last_status`)."""
        # HiGHS's time limit counts its run time over every run() of this object
        self.h.setOptionValue("time_limit", self.h.getRunTime() + max(time_limit, 1e-3))
        self.h.run()
        status = self.h.getModelStatus()
        if status == highspy.HighsModelStatus.kUnknown:
            # HiGHS carries solver state from one run to the next, and after some histories
            # (warehouse-003 after the warm-up's solves) the dual simplex ends "unknown"; the
            # same LP from a cleared solver is optimal.  Once: a second failure is a failure.
            self.h.clearSolver()
            self.h.setOptionValue("time_limit", self.h.getRunTime() + max(time_limit, 1e-3))
            self.h.run()
            status = self.h.getModelStatus()
        self.infeasible = status == highspy.HighsModelStatus.kInfeasible
        self.timed_out = status == highspy.HighsModelStatus.kTimeLimit
        self.last_status = status
        if status != highspy.HighsModelStatus.kOptimal:
            return None
        sol = self.h.getSolution()
        col_dual = np.asarray(sol.col_dual)
        rc = np.full(self.n_edges + self.n, np.nan)
        rc[self.n_edges :] = col_dual[: self.n]
        rc[np.array(self.col_edge, dtype=np.int64)] = col_dual[self.n :]
        return LpPoint(
            self.h.getInfo().objective_function_value,
            self.to_full(np.asarray(sol.col_value)),
            rc,
            np.asarray(sol.row_dual),
            np.asarray(sol.row_value),
        )

    def probe(
        self, index: int, values: tuple[float, ...], iteration_limit: int, time_limit: float = math.inf
    ) -> list[float]:
        """Dual-simplex objective (a lower bound on the LP optimum) with variable ``index``
        fixed to each value in turn, from the current basis each time; inf if infeasible.
        The variable must be free in [0, 1]; bounds and basis are restored.  ``time_limit``:
        seconds for both runs (a probe cut short still gives a valid dual bound)."""
        h = self.h
        basis = h.getBasis()
        col = self._to_cols(np.array([index]))[0]
        out = []
        if math.isfinite(time_limit):  # as in solve_lp: HiGHS counts its run time in total
            h.setOptionValue("time_limit", h.getRunTime() + max(time_limit, 1e-3))
        h.setOptionValue("simplex_iteration_limit", iteration_limit)
        try:
            for value in values:
                check_status(h.changeColBounds(int(col), value, value), "changeColBounds")
                h.run()
                status = h.getModelStatus()
                if status == highspy.HighsModelStatus.kInfeasible:
                    out.append(np.inf)
                else:
                    out.append(h.getInfo().objective_function_value)
                check_status(h.changeColBounds(int(col), 0.0, 1.0), "changeColBounds")
                check_status(h.setBasis(basis), "setBasis")
        finally:
            h.setOptionValue("simplex_iteration_limit", 2**31 - 1)
        return out
