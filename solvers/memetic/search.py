"""The generation loop of Gutin and Karapetyan's memetic algorithm (Natural Computing 2010).

- First generation: 2m (symmetric) or 4m (asymmetric) tours, each improved by the local
  search; duplicates dropped.  The first population's first tour is the shared cheapest
  insertion kernel's (so a tour exists within a millisecond), the rest are random.
- Each next generation, with r = 10 + m/20 + g/5 at generation g: the r best tours of the last
  generation are copied (elitism), then 8r crossover children (first parent among the best
  third, second parent anywhere) and 2r mutants (parent index u^2 * 0.75 * size, biased to the
  best), every child improved; duplicates dropped; sorted by cost.
- Stop when the best cost has not changed for more than max(1.5 * the longest idle streak
  seen before an improvement, m/20 + 5 (symmetric) or m/20 + 10 (asymmetric)) generations,
  or at the generation limit (the work limit) or the time limit.  With a limit, a population
  that GK's rule stops is followed by a fresh one until the limit is reached (see
  :func:`memetic_search`).

The random choices use numba's generator, seeded once from the run's seed, so a run with a
generation limit and no time limit repeats exactly.  Children are bred in batches sized from
the time per child so far (at most ``BATCH``), and no batch starts that would end past the
time limit; the batches do not change the random stream.  The best tour of each batch is
offered to the run's :class:`~solvers.anytime.Incumbent` (its improvement trajectory).

Under a time limit every step looks at the clock: the set-up (relabelling, near clusters)
between its steps; the cheapest insertion, which cannot be interrupted, runs only when its
estimate (:func:`insertion_estimate`) fits the time left, and its tour is offered at once;
the local search stops at the deadline (:func:`~solvers.memetic.local_search.improve`).  At
0.05 s on 1,000 vertices the set-up alone took more than the limit before.  Without a time
limit the clock is never read, so work-limited runs repeat the tours of version 1 exactly.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from gtspbench.instance import Instance
from solvers.anytime import Incumbent
from solvers.kernels import cheapest_insertion_tour, tour_length
from solvers.kernels.local_search import IMPROVEMENT_EPS
from solvers.kernels.matrix import compact_costs
from solvers.memetic.crossover import ordered_crossover
from solvers.memetic.local_search import NEAR_CLUSTERS, improve, near_clusters
from solvers.memetic.mutation import reinsert_segment
from solvers.memetic.population import add_unique, random_tour, sort_by_cost

BATCH = 16  # most children bred between two looks at the clock
CROSSOVER_PARENT_SHARE = 0.33  # the first parent of a crossover is among the best third
MUTATION_PARENT_SHARE = 0.75  # mutants come from the best three quarters, biased to the top
CROSSOVERS_PER_ELITE = 8
MUTATIONS_PER_ELITE = 2
SAFETY = 1.5  # a batch starts if 1.5 x its predicted time fits the time left
INSERTION_PER_SCAN = 0.3  # see insertion_estimate


@njit(cache=True)
def seed_numba(seed: int) -> None:
    """Seed numba's generator (separate from numpy's)."""
    np.random.seed(seed)


@njit(cache=True)
def random_children(
    count: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    near: np.ndarray,
    symmetric: bool,
    deadline: float,
    slowest: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random tours, each improved by the local search (until ``deadline``; see
    :func:`~solvers.memetic.local_search.improve` for ``slowest``)."""
    m = ptr.shape[0] - 1
    tours = np.empty((count, m), dtype=np.int64)
    values = np.empty(count, dtype=np.float64)
    for k in range(count):
        tour = random_tour(cluster_of, ptr, verts)
        values[k] = improve(tour, costs, cluster_of, ptr, verts, near, symmetric, deadline, slowest)
        tours[k] = tour
    return tours, values


@njit(cache=True)
def bred_children(
    parents: np.ndarray,
    size: int,
    count: int,
    crossover: bool,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    near: np.ndarray,
    symmetric: bool,
    deadline: float,
    slowest: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` improved children of the sorted generation ``parents[:size]``: crossover
    children, or mutants (improved until ``deadline``)."""
    m = ptr.shape[0] - 1
    tours = np.empty((count, m), dtype=np.int64)
    values = np.empty(count, dtype=np.float64)
    scratch = np.empty(m, dtype=np.int64)
    for k in range(count):
        if crossover and size >= 2:
            i = np.random.randint(0, max(1, int(size * CROSSOVER_PARENT_SHARE)))
            j = np.random.randint(0, size - 1)
            if j >= i:
                j += 1
            child = ordered_crossover(parents[i], parents[j], cluster_of, scratch)
        else:
            u = np.random.random()
            i = int(u * u * int(size * MUTATION_PARENT_SHARE))
            child = reinsert_segment(parents[i])
        values[k] = improve(child, costs, cluster_of, ptr, verts, near, symmetric, deadline, slowest)
        tours[k] = child
    return tours, values


@njit(cache=True)
def _add_all(
    tours: np.ndarray,
    values: np.ndarray,
    size: int,
    new_tours: np.ndarray,
    new_values: np.ndarray,
    cluster_of: np.ndarray,
    symmetric: bool,
) -> int:
    for k in range(new_tours.shape[0]):
        size = add_unique(tours, values, size, new_tours[k], new_values[k], cluster_of, symmetric)
    return size


def insertion_estimate(scan_s: float, n: int, m: int) -> float:
    """Seconds the cheapest insertion will take, from the seconds ``scan_s`` that
    :func:`near_clusters` took on the same matrix: that scan reads its n^2 entries once, the
    insertion about m^2 / n times as many (m steps, each weighing every vertex left at every
    place of the tour).  ``INSERTION_PER_SCAN`` is the ratio measured on 217vm1084 and
    200dsj1000 (0.17 and 0.12), rounded up."""
    return scan_s * INSERTION_PER_SCAN * m * m / max(n, 1)


def reproductions(m: int, generation: int) -> int:
    """GK's elite count r at generation ``generation`` (the first bred one is 1)."""
    return 10 + m // 20 + generation // 5


def idle_limit(m: int, symmetric: bool, longest_idle: int) -> int:
    """GK's stopping rule: stop once more generations than this pass without improvement."""
    return max(longest_idle * 3 // 2, m // 20 + (5 if symmetric else 10))


@dataclass
class SearchResult:
    tour: np.ndarray
    cost: float
    generations: int  # generations bred after the first ones, over all populations
    restarts: int  # fresh populations started after GK's rule stopped one
    stopped_by: str  # "idle" (GK's rule), "work_limit" or "time_limit"
    children: int  # tours improved by the local search, first generations included
    best_generation: int  # the generation (counted over all populations) that found it
    best_time_s: float  # seconds from the start until it was found


def clustered_labels(instance: Instance) -> tuple[np.ndarray, ...]:
    """The instance with its vertices renumbered cluster by cluster, so that the vertices of
    a cluster are neighbours in memory (the moves scan whole clusters): (label, costs,
    cluster_of, ptr, verts), where new vertex q is the instance's vertex label[q]; the costs
    are :func:`solvers.kernels.matrix.compact_costs` (int32 when integral)."""
    ptr, label = instance.cluster_csr
    costs = compact_costs(_permuted(instance.costs, label))
    return label, costs, instance.cluster_of[label], ptr, np.arange(instance.n, dtype=np.int64)


@njit(cache=True)
def _permuted(costs: np.ndarray, label: np.ndarray) -> np.ndarray:
    """``costs[np.ix_(label, label)]`` in one pass: numpy's took 15 ms of a 50 ms limit on a
    1,084-vertex matrix, this 2-3 ms."""
    n = label.shape[0]
    out = np.empty((n, n), dtype=costs.dtype)
    for i in range(n):
        row = costs[label[i]]
        for j in range(n):
            out[i, j] = row[label[j]]
    return out


@dataclass
class _Problem:
    """What the kernels need, in the clustered labelling."""

    costs: np.ndarray
    cluster_of: np.ndarray
    ptr: np.ndarray
    verts: np.ndarray
    near: np.ndarray
    symmetric: bool
    slowest: np.ndarray = field(default_factory=lambda: np.zeros(1))  # see improve()

    @property
    def m(self) -> int:
        return self.ptr.shape[0] - 1


def _evolve(
    pb: _Problem, clock: Incumbent, max_generations: int | None, label: np.ndarray, constructed: np.ndarray | None
) -> SearchResult | None:
    """One population, from its first generation (``constructed``, if given, then random
    tours) until GK's rule, the generation limit or the clock stops it; None if the clock
    ran out before its first tour."""
    m, symmetric = pb.m, pb.symmetric
    deadline = math.inf if clock.deadline is None else clock.deadline  # perf_counter's clock
    args = (pb.costs, pb.cluster_of, pb.ptr, pb.verts, pb.near, symmetric, deadline, pb.slowest)

    def new_generation(capacity: int) -> tuple[np.ndarray, np.ndarray]:
        return np.empty((capacity, m), dtype=np.int64), np.empty(capacity, dtype=np.float64)

    per_child = [0.0, 1]  # seconds per improved child and size of the latest batch

    def fill(tours, values, size, batches) -> tuple[int, int, bool]:
        """Add the children of ``batches`` (callables of a count) until the clock runs out:
        no batch starts that would end past the limit."""
        made = 0
        for breed, count in batches:
            done, per_child[1] = 0, 0  # a new kind of child: its first batch is one child
            while done < count:
                k = min(BATCH, count - done, max(1, 2 * int(per_child[1])))
                left = clock.left()
                if left is not None and per_child[0] > 0:
                    k = min(k, int(left / (SAFETY * per_child[0])))
                    if k < 1:
                        return size, made, True
                t0 = time.perf_counter()
                new_tours, new_values = breed(k)
                now = time.perf_counter()
                per_child[0], per_child[1] = (now - t0) / k, k
                best = int(np.argmin(new_values))
                clock.offer(label[new_tours[best]], new_values[best], at=now)
                size = _add_all(tours, values, size, new_tours, new_values, pb.cluster_of, symmetric)
                done += k
                made += k
                if clock.expired():
                    return size, made, True
        return size, made, False

    tries = (2 if symmetric else 4) * m
    tours, values = new_generation(tries)
    first = []
    if constructed is not None:

        def constructed_child(k: int) -> tuple[np.ndarray, np.ndarray]:
            tour = constructed.copy()
            return tour[None, :], np.array([improve(tour, *args)])

        first.append((constructed_child, 1))
        tries -= 1
    first.append((lambda k: random_children(k, *args), tries))
    size, children, expired = fill(tours, values, 0, first)
    if size == 0:  # the clock ran out before the first child
        return None
    sort_by_cost(tours, values, size)
    best_cost, best_tour = values[0], tours[0].copy()
    best_generation, best_time = 0, clock.elapsed()

    generation = idle = longest_idle = 0
    stopped_by = "time_limit" if expired else ""
    while not stopped_by:
        if idle > idle_limit(m, symmetric, longest_idle):
            stopped_by = "idle"
            break
        if max_generations is not None and generation >= max_generations:
            stopped_by = "work_limit"
            break
        generation += 1
        r = reproductions(m, generation)
        parents, parent_values, parent_size = tours, values, size
        tours, values = new_generation(r + (CROSSOVERS_PER_ELITE + MUTATIONS_PER_ELITE) * r)
        size = min(r, parent_size)
        tours[:size], values[:size] = parents[:size], parent_values[:size]
        size, made, expired = fill(
            tours,
            values,
            size,
            [
                (lambda k, p=parents, ps=parent_size: bred_children(p, ps, k, True, *args), CROSSOVERS_PER_ELITE * r),
                (lambda k, p=parents, ps=parent_size: bred_children(p, ps, k, False, *args), MUTATIONS_PER_ELITE * r),
            ],
        )
        children += made
        sort_by_cost(tours, values, size)
        if values[0] < best_cost - IMPROVEMENT_EPS:
            best_cost, best_tour = values[0], tours[0].copy()
            best_generation, best_time = generation, clock.elapsed()
            longest_idle = max(longest_idle, idle)
            idle = 0
        else:
            idle += 1
        if expired:
            stopped_by = "time_limit"
    return SearchResult(best_tour, float(best_cost), generation, 0, stopped_by, children, best_generation, best_time)


def memetic_search(
    instance: Instance, seed: int, clock: Incumbent, max_generations: int | None = None
) -> SearchResult | None:
    """Run GK's memetic algorithm on ``instance``, offering its tours to ``clock`` (which
    holds the answer: the best tour found by the time limit); see the module docstring.

    Without limits, GK's rule ends the run.  With a time or generation limit the budget is
    used in full: when GK's rule stops a population, a fresh one starts (the best tour of all
    is returned), so a run at a fixed budget is not cut short by an early convergence.
    None: the clock ran out before the first tour."""
    label, costs, cluster_of, ptr, verts = clustered_labels(instance)
    if clock.expired():
        return None
    scan_started = time.perf_counter()
    near = near_clusters(costs, cluster_of, instance.m, NEAR_CLUSTERS)
    scan_s = time.perf_counter() - scan_started
    if clock.expired():
        return None
    pb = _Problem(costs, cluster_of, ptr, verts, near, instance.is_symmetric)
    seed_numba(int(seed) % (2**32))
    start = 0 if instance.depot is None else int(np.flatnonzero(label == instance.depot)[0])
    constructed = None
    if not clock.stop_before(insertion_estimate(scan_s, instance.n, instance.m)):
        constructed = cheapest_insertion_tour(start, costs, cluster_of, ptr, verts)
        # offered as it is: the answer, should the limit come before its local search ends
        clock.offer(label[constructed], tour_length(constructed, instance.m, costs))
    budgeted = clock.deadline is not None or max_generations is not None
    best: SearchResult | None = None
    generations = children = restarts = 0
    while True:
        left = None if max_generations is None else max_generations - generations
        run = _evolve(pb, clock, left, label, constructed if best is None else None)
        if run is None:
            if best is None:
                return None
            stopped_by = "time_limit"
            break
        if best is None or run.cost < best.cost - IMPROVEMENT_EPS:
            best = run
            best.best_generation += generations
        generations += run.generations
        children += run.children
        done = (
            run.stopped_by != "idle" or not budgeted or (max_generations is not None and generations >= max_generations)
        )
        if done:
            stopped_by = "work_limit" if run.stopped_by == "idle" and budgeted else run.stopped_by
            break
        restarts += 1
    return SearchResult(
        label[best.tour], best.cost, generations, restarts, stopped_by, children, best.best_generation, best.best_time_s
    )
