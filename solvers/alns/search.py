"""The GLNS search: cold trials (new initial tour), warm restarts, annealed iterations.

The whole search is one resumable state machine in numba (:func:`advance`): its state lives
in small arrays, so Python can run it in batches of iterations and look at the clock between
batches without changing the result.  A run is thus a function of its seed and its iteration
count: a work limit gives the same tour whatever the batch sizes were.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from gtspbench.instance import Instance
from solvers.alns.acceptance import accept, schedule
from solvers.alns.insertion import (
    CHEAPEST,
    cheapest_insertion,
    random_insertion_tour,
    random_tour,
    randpdf_insertion,
    set_vertex_distances,
    shuffle_clusters,
)
from solvers.alns.localopt import improves, opt_cycle, work_arrays
from solvers.alns.modes import Parameters
from solvers.alns.removal import apply_removal
from solvers.alns.selection import below, make_rng, roulette
from solvers.alns.weights import EARLY, LATE, MID, operator_table, record, update_weights
from solvers.anytime import Incumbent
from solvers.kernels import tour_length
from solvers.kernels.jit import allocation_free
from solvers.kernels.matrix import compact_costs

# integer state
STAGE, COLD, WARM, ITER, LATEST, FIRST, PHASE, TOTAL = range(8)
# float state
TEMP, COOL, CUR, BEST, LOWEST = range(5)
# stages
NEW_COLD, NEW_WARM, IN_TRIAL, DONE = range(4)
# integer parameters
Q_COLD, Q_WARM, Q_MIN_REM, Q_MAX_REM, Q_RAND_INIT, Q_FAST, Q_SLOW = range(7)
# float parameters
P_NUM_ITER, P_LATEST, P_FIRST, P_REOPT, P_ACCEPT, P_PCT, P_EPS = range(7)
# rows of the tour array, the integer and the float work arrays
CURRENT, BEST_T, LOWEST_T, TRIAL = range(4)
REMOVED, REMOVED_V, CH_V, CH_TAIL = range(4)
FBUF, CH_COST, EDGES, SCRATCH = range(4)

BATCH_SECONDS = 0.02  # wall time of one numba call: bounds the overshoot of a time limit


# The kernels' arguments, grouped by role in tuples of arrays (numba passes a NamedTuple as a
# plain struct of its arrays: no object, no reference counting in the allocation-free kernels).
class Progress(NamedTuple):
    """Where the search is (``ist``, ``fst``: indices STAGE.. and TEMP..), its parameters
    (``ip``, ``fp``: Q_COLD.., P_NUM_ITER..) and its tours (rows CURRENT..)."""

    ist: np.ndarray
    fst: np.ndarray
    ip: np.ndarray
    fp: np.ndarray
    tours: np.ndarray


class Operators(NamedTuple):
    """The operator table (:func:`solvers.alns.weights.operator_table`) and, per phase, each
    operator's weight, score and use count."""

    kinds: np.ndarray
    values: np.ndarray
    offsets: np.ndarray
    weights: np.ndarray
    scores: np.ndarray
    counts: np.ndarray


class Problem(NamedTuple):
    """The instance as the kernels read it: costs, the clusters (``verts`` is the search's own
    copy: members get shuffled) and the vertex-to-cluster distances."""

    costs: np.ndarray
    cluster_of: np.ndarray
    ptr: np.ndarray
    verts: np.ndarray
    from_set: np.ndarray
    to_set: np.ndarray
    near_set: np.ndarray


class Work(NamedTuple):
    """Scratch rows of the iteration (``iwork``: REMOVED.., ``fwork``: FBUF..) and of the local
    optimisation (:func:`solvers.alns.localopt.work_arrays`)."""

    iwork: np.ndarray
    fwork: np.ndarray
    opt_iwork: np.ndarray
    opt_fwork: np.ndarray


@allocation_free
def remove_insert(rng: np.random.Generator, progress: Progress, ops: Operators, problem: Problem, work: Work) -> float:
    """One GLNS iteration's trial: rotate the current tour at random, remove 2..max_removals
    vertices, re-insert their clusters, maybe re-optimise; score the three operators used.
    Returns the trial's cost (the trial is ``progress.tours[TRIAL]``)."""
    ist, fst, ip, fp, tours = progress
    kinds, values, offsets, weights, scores, counts = ops
    costs, cluster_of, ptr, verts, from_set, to_set, near_set = problem
    iwork, fwork, opt_iwork, opt_fwork = work
    m = tours.shape[1]
    cur, trial = tours[CURRENT], tours[TRIAL]
    shift = below(rng, m)
    for i in range(m):
        j = i + shift
        trial[i] = cur[j - m if j >= m else j]
    num = ip[Q_MIN_REM] + below(rng, ip[Q_MAX_REM] - ip[Q_MIN_REM] + 1)
    phase = ist[PHASE]
    w = weights[phase]
    removed = iwork[REMOVED]
    rem = roulette(rng, w, offsets[0], offsets[1])
    k = apply_removal(
        rng,
        kinds[rem],
        values[rem],
        trial,
        m,
        num,
        costs,
        cluster_of,
        removed,
        fwork[FBUF],
        iwork[REMOVED_V],
        fwork[SCRATCH],
    )
    shuffle_clusters(rng, verts, ptr, removed, num)
    ins = roulette(rng, w, offsets[1], offsets[2])
    noi = roulette(rng, w, offsets[2], offsets[3])
    if kinds[ins] == CHEAPEST:
        cheapest_insertion(
            rng,
            trial,
            k,
            removed,
            num,
            costs,
            ptr,
            verts,
            from_set,
            to_set,
            fwork[CH_COST],
            iwork[CH_V],
            iwork[CH_TAIL],
            fwork[EDGES],
        )
    else:
        randpdf_insertion(
            rng,
            trial,
            k,
            removed,
            num,
            values[ins],
            values[noi],
            costs,
            ptr,
            verts,
            from_set,
            to_set,
            near_set,
            fwork[FBUF],
            fwork[EDGES],
            fwork[SCRATCH],
        )
    if rng.random() < fp[P_REOPT]:
        cost = opt_cycle(
            rng,
            trial,
            m,
            True,
            ip[Q_FAST] == 1,
            ip[Q_MAX_REM],
            costs,
            cluster_of,
            ptr,
            verts,
            from_set,
            to_set,
            opt_iwork,
            opt_fwork,
        )
    else:
        cost = tour_length(trial, m, costs)
    current = fst[CUR]
    score = 100.0 * max(current - cost, 0.0) / current if current > 0.0 else 0.0
    record(scores, counts, phase, rem, score)
    record(scores, counts, phase, ins, score)
    record(scores, counts, phase, noi, score)
    return cost


@allocation_free(inline=True)
def copy_tour(src: np.ndarray, dst: np.ndarray, m: int) -> None:
    for i in range(m):
        dst[i] = src[i]


@allocation_free
def trial_iterations(
    rng: np.random.Generator, budget: int, progress: Progress, ops: Operators, problem: Problem, work: Work
) -> int:
    """Iterations of the trial in progress until it ends (no improvement for too long: the
    stage becomes NEW_WARM, before the budget is checked) or ``budget`` have run; returns
    the number run."""
    ist, fst, ip, fp, tours = progress
    costs, cluster_of, ptr, verts, from_set, to_set, _ = problem
    opt_iwork, opt_fwork = work.opt_iwork, work.opt_fwork
    m = tours.shape[1]
    fast, slow = ip[Q_FAST] == 1, ip[Q_SLOW] == 1
    cur, best, trial = tours[CURRENT], tours[BEST_T], tours[TRIAL]
    done = 0
    while True:
        limit = fp[P_LATEST] if ist[FIRST] == 1 else fp[P_FIRST]
        if ist[LATEST] > limit:
            ist[WARM] += 1
            ist[LATEST] = 1
            ist[FIRST] = 0
            ist[STAGE] = NEW_WARM
            return done
        if done >= budget:
            return done
        if ist[ITER] > fp[P_NUM_ITER] / 2.0 and ist[PHASE] == EARLY:
            ist[PHASE] = MID
        cost = remove_insert(rng, progress, ops, problem, work)
        if accept(rng, cost, fst[CUR], fst[TEMP], fp[P_ACCEPT]):
            if slow:
                cost = opt_cycle(
                    rng,
                    trial,
                    m,
                    False,
                    False,
                    ip[Q_MAX_REM],
                    costs,
                    cluster_of,
                    ptr,
                    verts,
                    from_set,
                    to_set,
                    opt_iwork,
                    opt_fwork,
                )
            copy_tour(trial, cur, m)
            fst[CUR] = cost
        if improves(fst[CUR], fst[BEST]):
            ist[LATEST] = 1
            ist[FIRST] = 1
            if ist[COLD] > 1 and ist[WARM] > 1:
                ist[WARM] = 1
            fst[CUR] = opt_cycle(
                rng,
                cur,
                m,
                False,
                fast,
                ip[Q_MAX_REM],
                costs,
                cluster_of,
                ptr,
                verts,
                from_set,
                to_set,
                opt_iwork,
                opt_fwork,
            )
            copy_tour(cur, best, m)
            fst[BEST] = fst[CUR]
        else:
            ist[LATEST] += 1
        fst[TEMP] *= fst[COOL]
        ist[ITER] += 1
        ist[TOTAL] += 1
        done += 1


@njit(cache=True)
def advance(
    rng: np.random.Generator, max_iters: int, progress: Progress, ops: Operators, problem: Problem, work: Work
) -> int:
    """Run the search for at most ``max_iters`` iterations; returns the number run.  Stage
    changes (new trials) are free and happen before the budget is checked, so the first call
    always builds an initial tour.  ``ist[STAGE] == DONE`` once every cold trial has ended.
    It builds the initial tours, which allocate; the iterations run allocation-free
    (:func:`trial_iterations`)."""
    ist, fst, ip, fp, tours = progress
    weights, scores, counts = ops.weights, ops.scores, ops.counts
    costs, ptr, verts, from_set, to_set = problem.costs, problem.ptr, problem.verts, problem.from_set, problem.to_set
    m = tours.shape[1]
    cur, best, lowest = tours[CURRENT], tours[BEST_T], tours[LOWEST_T]
    done = 0
    while True:
        stage = ist[STAGE]
        if stage == DONE:
            break
        if stage == NEW_COLD:
            if ist[COLD] > ip[Q_COLD]:
                ist[STAGE] = DONE
                break
            if ip[Q_RAND_INIT] == 1 and ist[COLD] > 1 and rng.random() < 0.5:
                random_tour(rng, best, m, ptr, verts)
            else:
                random_insertion_tour(rng, best, m, costs, ptr, verts, from_set, to_set)
            fst[BEST] = tour_length(best, m, costs)
            if fst[BEST] < fst[LOWEST]:
                lowest[:] = best
                fst[LOWEST] = fst[BEST]
            ist[PHASE] = EARLY
            if ist[COLD] > 1:
                update_weights(weights, scores, counts, fp[P_EPS])
            ist[WARM] = 0
            ist[STAGE] = NEW_WARM
            continue
        if stage == NEW_WARM:
            if ist[WARM] > ip[Q_WARM]:
                if fst[BEST] < fst[LOWEST]:
                    lowest[:] = best
                    fst[LOWEST] = fst[BEST]
                ist[WARM] = 0
                ist[COLD] += 1
                ist[STAGE] = NEW_COLD
                continue
            ist[ITER] = 1
            cur[:] = best
            fst[CUR] = fst[BEST]
            fst[TEMP], fst[COOL] = schedule(fst[BEST], fst[LOWEST], fp[P_PCT], fp[P_NUM_ITER], ist[WARM] > 0)
            if ist[WARM] > 0:
                ist[PHASE] = LATE
            ist[STAGE] = IN_TRIAL
            continue
        done += trial_iterations(rng, max_iters - done, progress, ops, problem, work)
        if ist[STAGE] == IN_TRIAL:  # the budget ran out
            break
    return done


@dataclass(frozen=True)
class SearchResult:
    tour: np.ndarray
    cost: float
    iterations: int
    cold_trials_started: int
    stopped_by: str  # "converged" (GLNS's own rule), "time_limit" or "work_limit"


class SearchState:
    """The generator and the arrays of one GLNS run on ``instance`` (m >= 2).  Every work
    array of the iteration loop is allocated here, none in the loop (its kernels are
    :func:`solvers.kernels.jit.allocation_free`, so the compiler would refuse one)."""

    def __init__(self, instance: Instance, params: Parameters, seed: int):
        m, n = instance.m, instance.n
        self.params = params
        ptr, verts = instance.cluster_csr
        costs = compact_costs(instance.costs)  # int32 when integral (exact)
        cluster_of = instance.cluster_of.astype(np.int64)
        from_set, to_set, near_set = (
            bound.astype(costs.dtype)  # minima of costs: the same type, still exact
            for bound in set_vertex_distances(costs, cluster_of, m)
        )
        verts = verts.astype(np.int64)  # a private copy: cluster members get shuffled
        self.problem = Problem(costs, cluster_of, ptr.astype(np.int64), verts, from_set, to_set, near_set)
        kinds, values, offsets = operator_table(params.use_cheapest)
        n_ops = kinds.shape[0]
        self.operators = Operators(
            kinds, values, offsets, np.ones((3, n_ops)), np.zeros((3, n_ops)), np.zeros((3, n_ops), dtype=np.int64)
        )
        ist = np.zeros(8, dtype=np.int64)
        ist[STAGE], ist[COLD], ist[LATEST] = NEW_COLD, 1, 1
        fst = np.zeros(5)
        fst[LOWEST] = np.inf
        ip = np.array(
            [
                params.cold_trials,
                params.warm_trials,
                params.min_removals,
                params.max_removals,
                params.random_initial_tour,
                params.mode == "fast",
                params.mode == "slow",
            ],
            dtype=np.int64,
        )
        fp = np.array(
            [
                params.num_iterations,
                params.latest_improvement,
                params.first_improvement,
                params.prob_reopt,
                params.prob_accept,
                params.accept_percentage,
                params.epsilon,
            ]
        )
        self.progress = Progress(ist, fst, ip, fp, np.zeros((4, m), dtype=np.int64))
        self.work = Work(np.zeros((4, m), dtype=np.int64), np.zeros((4, m)), *work_arrays(n))
        self.rng = make_rng(seed)

    def advance(self, max_iters: int) -> int:
        """Run at most ``max_iters`` more iterations; returns how many ran."""
        return advance(self.rng, max_iters, self.progress, self.operators, self.problem, self.work)

    @property
    def converged(self) -> bool:
        return bool(self.progress.ist[STAGE] == DONE)

    @property
    def iterations(self) -> int:
        return int(self.progress.ist[TOTAL])

    @property
    def cost(self) -> float:
        """The cost of the best tour over all trials so far."""
        fst = self.progress.fst
        return float(min(fst[BEST], fst[LOWEST]))

    def best_tour(self) -> np.ndarray:
        """The best tour over all trials so far (a view of the state's row)."""
        fst = self.progress.fst
        return self.progress.tours[BEST_T if fst[BEST] < fst[LOWEST] else LOWEST_T]

    def result(self, stopped_by: str) -> SearchResult:
        """The best tour over all trials so far."""
        cold = int(min(self.progress.ist[COLD], self.params.cold_trials))
        return SearchResult(self.best_tour().copy(), self.cost, self.iterations, cold, stopped_by)


def run_search(
    instance: Instance,
    params: Parameters,
    seed: int,
    time_limit: float,
    work_limit: int | None = None,
    incumbent: Incumbent | None = None,
) -> SearchResult:
    """Run GLNS on ``instance`` (m >= 2) until its stopping rule, ``time_limit`` seconds or
    ``work_limit`` iterations, whichever comes first; returns the best tour found.  The clock
    is read between numba calls of about ``BATCH_SECONDS`` each (the first is one iteration,
    and no batch is planned to take more than half the time left).  Each batch's best tour,
    when it improves, is offered to ``incumbent`` (the improvement trajectory)."""
    deadline = time.perf_counter() + time_limit
    state = SearchState(instance, params, seed)
    batch = 1
    best = np.inf
    while True:
        n = batch if work_limit is None else max(min(batch, work_limit - state.iterations), 0)
        t0 = time.perf_counter()
        done = state.advance(n)
        now = time.perf_counter()
        if incumbent is not None:
            cost = state.cost
            if cost < best:
                best = cost
                incumbent.offer(state.best_tour(), cost, at=now)
        if state.converged:
            return state.result("converged")
        if work_limit is not None and state.iterations >= work_limit:
            return state.result("work_limit")
        if now >= deadline:
            return state.result("time_limit")
        per_iter = max((now - t0) / max(done, 1), 1e-7)
        batch = int(min(max(min(BATCH_SECONDS, (deadline - now) / 2) / per_iter, 1), 4 * batch))
