"""The first incumbent: a given tour, or a quick local search.

A good upper bound matters for the exact solver twice: reduced-cost fixing removes every
edge whose reduced cost exceeds UB - LB, and the tree prunes with it from its first node.
The local search is an iterated local search (double-bridge kicks; 2-opt and or-opt on the
vertex sequence, cluster re-insertion, and the exact re-choice of vertices for the cluster
order); it is always run, and the better of it and a given tour is kept.  A warm start from
a store is the caller's to read (``initial_tour``): a solver that read one would have a result
that depends on what the store holds, and the store's code on its solve path.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from gtspbench.instance import Instance
from solvers.exact.clock import MARGIN, Clock, OutOfTime
from solvers.kernels import (
    best_cluster_insertion,
    cheapest_insertion_tour,
    cluster_optimise,
    insert_at,
    move_opt,
)

# Expected times of the descent's steps before they ran, from the nearest-neighbour tour's
# seconds per lookup (row scans, in order): a 2-opt pass ROUND_VS_NEAREST * 2 m^2 lookups'
# worth, move_opt ROUND_VS_NEAREST * 6 n m; an or-opt pass OR_VS_TWO_OPT times the 2-opt
# pass.  A whole round (2-opt, or-opt, move_opt, cluster optimisation) took 0.75-1.3 times
# (20 m^2 + 6 n m) lookups at that rate on n200-m40 and 89pcb442, 4.7-4.9 times on 200dsj1000
# and 217vm1084 (whose rows the scans read in order, a round at random).
ROUND_VS_NEAREST = 8.0
OR_VS_TWO_OPT = 9.0  # 3 segment lengths x 2 orientations x m^2 / (m^2 / 2) moves
# a batch of insertion steps shorter than this says little about the rate (call overhead)
RELIABLE_BATCH_S = 5e-4


@njit(cache=True)
def _two_opt_or_opt(tour: np.ndarray, costs: np.ndarray) -> bool:
    """One first-improvement pass of 2-opt and or-opt (segments of 1-3, either orientation)
    on the symmetric cycle ``tour``, in place; True if it improved."""
    improved = _two_opt_pass(tour, costs)
    return _or_opt_pass(tour, costs) or improved


@njit(cache=True)
def _two_opt_pass(tour: np.ndarray, costs: np.ndarray) -> bool:
    """The 2-opt half of :func:`_two_opt_or_opt` (about m^2 / 2 moves tried)."""
    m = tour.shape[0]
    improved = False
    for i in range(m - 1):
        a, b = tour[i], tour[i + 1]
        for j in range(i + 2, m if i > 0 else m - 1):
            c, d = tour[j], tour[(j + 1) % m]
            if costs[a, c] + costs[b, d] < costs[a, b] + costs[c, d] - 1e-12:
                tour[i + 1 : j + 1] = tour[i + 1 : j + 1][::-1].copy()
                a, b = tour[i], tour[i + 1]
                improved = True
    return improved


@njit(cache=True)
def _or_opt_pass(tour: np.ndarray, costs: np.ndarray) -> bool:
    """The or-opt half of :func:`_two_opt_or_opt` (about 3 m^2 moves tried, each both ways)."""
    m = tour.shape[0]
    improved = False
    for seg in range(1, 4):
        if seg + 2 > m:
            break
        i = 0
        while i < m:
            # segment tour[i .. i+seg-1] (cyclic), neighbours p and q
            s0 = tour[i % m]
            s1 = tour[(i + seg - 1) % m]
            p = tour[(i - 1) % m]
            q = tour[(i + seg) % m]
            gain = costs[p, s0] + costs[s1, q] - costs[p, q]
            best = 1e-12
            best_j = -1
            best_rev = False
            for off in range(seg, m - 1):
                j = (i + off) % m  # insert between tour[j] and tour[j + 1]
                u, w = tour[j], tour[(j + 1) % m]
                base = -gain - costs[u, w]
                fwd = base + costs[u, s0] + costs[s1, w]
                bwd = base + costs[u, s1] + costs[s0, w]
                if -fwd > best:
                    best, best_j, best_rev = -fwd, j, False
                if -bwd > best:
                    best, best_j, best_rev = -bwd, j, True
            if best_j >= 0:
                segment = np.empty(seg, dtype=np.int64)
                for t in range(seg):
                    segment[t] = tour[(i + t) % m]
                if best_rev:
                    segment = segment[::-1].copy()
                rest = np.empty(m - seg, dtype=np.int64)
                for t in range(m - seg):
                    rest[t] = tour[(i + seg + t) % m]
                # best_j is at offset (best_j - i - seg) mod m in rest
                cut = (best_j - i - seg) % m + 1
                k = 0
                for t in range(cut):
                    tour[k] = rest[t]
                    k += 1
                for t in range(seg):
                    tour[k] = segment[t]
                    k += 1
                for t in range(cut, m - seg):
                    tour[k] = rest[t]
                    k += 1
                improved = True
            i += 1
    return improved


@njit(cache=True)
def _descend(
    tour: np.ndarray, costs: np.ndarray, cluster_of: np.ndarray, ptr: np.ndarray, verts: np.ndarray
) -> tuple[np.ndarray, float]:
    """2-opt / or-opt, cluster re-insertion and cluster optimisation until none improves."""
    m = tour.shape[0]
    tour, cost = cluster_optimise(cluster_of[tour], costs, ptr, verts)
    if m < 4:
        return tour, cost
    while True:
        work = tour.copy()
        _two_opt_or_opt(work, costs)
        move_opt(work, m, costs, cluster_of, ptr, verts)
        work, new_cost = cluster_optimise(cluster_of[work], costs, ptr, verts)
        if new_cost >= cost - 1e-12:
            return tour, cost
        tour, cost = work, new_cost


@njit(cache=True)
def _iterated_local_search(
    tour: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    kicks: int,
    seed: int,
) -> tuple[np.ndarray, float]:
    """Descents from double-bridge kicks of the best tour; deterministic given ``seed``."""
    np.random.seed(seed)
    best, best_cost = _descend(tour, costs, cluster_of, ptr, verts)
    m = best.shape[0]
    if m < 8:
        return best, best_cost
    for _ in range(kicks):
        cuts = np.sort(np.random.choice(np.arange(1, m), 3, replace=False))
        i, j, k = cuts[0], cuts[1], cuts[2]
        kicked = np.concatenate((best[:i], best[j:k], best[i:j], best[k:]))
        cand, cost = _descend(kicked, costs, cluster_of, ptr, verts)
        if cost < best_cost - 1e-12:
            best, best_cost = cand, cost
    return best, best_cost


@njit(cache=True)
def _nearest_neighbour(start: int, costs: np.ndarray, cluster_of: np.ndarray, m: int) -> np.ndarray:
    """The tour from ``start`` that always moves to the nearest vertex of a cluster not
    visited yet: n * m lookups along rows, a tour within a millisecond at n = 1,000."""
    n = costs.shape[0]
    visited = np.zeros(m, dtype=np.bool_)
    tour = np.empty(m, dtype=np.int64)
    tour[0] = start
    visited[cluster_of[start]] = True
    cur = start
    for k in range(1, m):
        best = -1
        best_d = np.inf
        for v in range(n):
            if not visited[cluster_of[v]] and costs[cur, v] < best_d:
                best_d = costs[cur, v]
                best = v
        tour[k] = best
        visited[cluster_of[best]] = True
        cur = best
    return tour


@njit(cache=True)
def _insert_clusters(
    tour: np.ndarray, k: int, visited: np.ndarray, costs: np.ndarray, ptr: np.ndarray, verts: np.ndarray, steps: int
) -> tuple[int, float]:
    """Up to ``steps`` steps of :func:`~solvers.kernels.cheapest_insertion_tour` on the
    partial tour ``tour[:k]`` (same choices, so the same tour in the end), so that a caller
    with a deadline can stop between batches.  Returns (new k, matrix lookups / 3 done)."""
    m = ptr.shape[0] - 1
    work = 0.0
    for _ in range(steps):
        if k >= m:
            break
        bc = -1
        bv = -1
        bp = -1
        bd = np.inf
        for c in range(m):
            if visited[c]:
                continue
            work += k * (ptr[c + 1] - ptr[c])
            v, p, d = best_cluster_insertion(tour, k, c, ptr, verts, costs)
            if d < bd:
                bd = d
                bc = c
                bv = v
                bp = p
        k = insert_at(tour, k, bp, bv)
        visited[bc] = True
    return k, work


class _Best:
    """The best tour the timed heuristic has so far."""

    def __init__(self) -> None:
        self.tour: np.ndarray | None = None
        self.cost = np.inf

    def offer(self, tour: np.ndarray, cost: float) -> None:
        if cost < self.cost:  # a copy: the local search goes on changing its tour in place
            self.tour, self.cost = tour.copy(), float(cost)


def _optimise_work(instance: Instance) -> float:
    """An upper bound on the lookups of :func:`cluster_optimise`: min |C| * sum |C_i|^2."""
    sizes = instance.cluster_sizes.astype(np.float64)
    return float(sizes.min() * (sizes**2).sum())


def _timed_insertion(start: int, instance: Instance, clock: Clock) -> np.ndarray | None:
    """The cheapest-insertion tour from ``start`` in batches of steps, or None if the whole
    of it is not expected to be done by the deadline (checked before each batch)."""
    ptr, verts = instance.cluster_csr
    sizes = instance.cluster_sizes
    m = instance.m
    tour = np.empty(m, dtype=np.int64)
    tour[0] = start
    visited = np.zeros(m, dtype=np.bool_)
    visited[instance.cluster_of[start]] = True
    state = {"k": 1}

    def unvisited() -> float:
        return float(sizes[~visited].sum())

    def cost(steps: int) -> float:  # an upper bound on the work of the next `steps` steps
        k = state["k"]
        return unvisited() * (steps * k + steps * (steps - 1) / 2)

    def rest() -> float:  # the work of all the steps left, with clusters of average size
        k, r = state["k"], m - state["k"]
        return unvisited() * (k * r / 2 + r * r / 6)

    def run(steps: int) -> float:
        began = time.perf_counter()
        k, work = _insert_clusters(tour, state["k"], visited, instance.costs, ptr, verts, steps)
        state["k"] = int(k)
        seconds = time.perf_counter() - began
        # give up early when the rest is not expected to fit (a partial tour is worth
        # nothing), judged at the rate of a batch long enough to measure it
        if state["k"] < m and seconds >= RELIABLE_BATCH_S:
            clock.check(MARGIN * seconds / max(work, 1.0) * rest())
        return work

    try:
        clock.batches("insert", run, lambda: state["k"] >= m, cost, largest=m)
    except OutOfTime:
        return None
    return tour


def _step_fallback(step: str, instance: Instance, clock: Clock) -> float:
    """Expected seconds of a descent step that has not run yet (see ROUND_VS_NEAREST)."""
    m, n = instance.m, instance.n
    per_lookup = MARGIN * ROUND_VS_NEAREST * (clock.rate("nearest") or 0.0)
    if step == "2-opt":
        return per_lookup * 2 * m * m
    if step == "or-opt":
        return OR_VS_TWO_OPT * clock.expect("2-opt", m * m, per_lookup * 2 * m * m)
    return per_lookup * 6 * n * m


def _round_seconds(instance: Instance, clock: Clock) -> float:
    """Expected seconds of a whole descent round (its steps as measured, or their fallbacks)."""
    m, n = instance.m, instance.n
    steps = (("2-opt", m * m), ("or-opt", m * m), ("move-opt", n * m))
    return sum(clock.expect(s, w, _step_fallback(s, instance, clock)) for s, w in steps) + clock.expect(
        "optimise", _optimise_work(instance)
    )


def _timed_descent(tour: np.ndarray, instance: Instance, clock: Clock, best: _Best) -> np.ndarray:
    """:func:`_descend` one step at a time (2-opt pass, or-opt pass, move_opt, cluster
    optimisation: on n = 1,000 a round takes 30-80 ms, past a 0.05 s limit), each step only
    if it is expected to end by the deadline (a step that is not is left out of the round);
    every tour on the way is offered to ``best``.  Returns the last tour when a round gains
    nothing or none of its steps fits."""
    ptr, verts = instance.cluster_csr
    costs, cluster_of, m, n = instance.costs, instance.cluster_of, instance.m, instance.n
    optimise_work = _optimise_work(instance)
    tour, cost = clock.run("optimise", optimise_work, cluster_optimise, cluster_of[tour], costs, ptr, verts)
    best.offer(tour, cost)
    if m < 4:
        return tour
    while True:
        work, ran = tour.copy(), 0
        for step, units, fn, args in (
            ("2-opt", m * m, _two_opt_pass, (work, costs)),
            ("or-opt", m * m, _or_opt_pass, (work, costs)),
            ("move-opt", n * m, move_opt, (work, m, costs, cluster_of, ptr, verts)),
        ):
            try:
                clock.run(step, units, fn, *args, fallback=_step_fallback(step, instance, clock))
            except OutOfTime:
                continue
            ran += 1
            best.offer(work, instance.tour_cost(work))
        if not ran:
            return tour
        work, new_cost = clock.run("optimise", optimise_work, cluster_optimise, cluster_of[work], costs, ptr, verts)
        if new_cost >= cost - 1e-12:
            return tour
        tour, cost = work, new_cost
        best.offer(tour, cost)


def _timed_heuristic(
    instance: Instance, starts: int, kicks_per_cluster: int, seed: int, clock: Clock
) -> tuple[np.ndarray | None, float]:
    """:func:`heuristic_tour` under a deadline, every step of it expected to end by then: a
    nearest-neighbour tour first (so that there is a tour at all), then for each start a
    cheapest-insertion tour, its descent and kicks, as far as the time goes."""
    ptr, verts = instance.cluster_csr
    costs, cluster_of, m, n = instance.costs, instance.cluster_of, instance.m, instance.n
    order = np.argsort(instance.cluster_sizes, kind="stable")
    candidates = np.concatenate([instance.clusters[c] for c in order])[:starts]
    best = _Best()
    optimise_work = _optimise_work(instance)
    try:
        tour = clock.run("nearest", float(n * m), _nearest_neighbour, int(candidates[0]), costs, cluster_of, m)
        best.offer(tour, instance.tour_cost(tour))
        # cluster optimisation: as fast per lookup as the row scans, at most (no rate yet)
        nearest_rate = clock.rate("nearest")
        assert nearest_rate is not None  # just measured: this clock has a deadline
        fallback = MARGIN * nearest_rate * optimise_work
        tour, cost = clock.run(
            "optimise", optimise_work, cluster_optimise, cluster_of[tour], costs, ptr, verts, fallback=fallback
        )
        best.offer(tour, cost)
        for i, s in enumerate(candidates):
            grown = _timed_insertion(int(s), instance, clock)
            if grown is None:  # not in time: improve what there is instead
                if i > 0:
                    break
                grown = best.tour
                assert grown is not None  # the nearest-neighbour tour was offered
            tour = _timed_descent(grown, instance, clock, best)
            left, chunk = kicks_per_cluster * m, 0
            while left > 0:
                per_kick = clock.expect("kick", 1.0, 4.0 * _round_seconds(instance, clock))
                kicks = int(min(100, left, max(1, 0.25 * clock.left() / max(per_kick, 1e-9))))
                clock.check(per_kick * (kicks + 1))
                began = time.perf_counter()
                tour, cost = _iterated_local_search(tour, costs, cluster_of, ptr, verts, kicks, seed + 1000 * i + chunk)
                clock.record("kick", kicks + 1, time.perf_counter() - began)
                best.offer(tour, cost)
                left -= kicks
                chunk += 1
    except OutOfTime:
        pass
    return best.tour, best.cost


def heuristic_tour(
    instance: Instance, starts: int = 4, kicks_per_cluster: int = 25, seed: int = 0, deadline: float | None = None
) -> tuple[np.ndarray | None, float]:
    """Iterated local search (``kicks_per_cluster`` * m double-bridge kicks each) from
    cheapest-insertion tours grown from ``starts`` vertices, the kicks in chunks of 100.
    With a ``deadline`` (a time.perf_counter() value) :func:`_timed_heuristic` runs instead,
    and ends by then with what it has: on 200dsj1000 and 217vm1084 a cheapest insertion takes
    0.06-0.18 s, a descent round 0.03-0.08 s and a kick 35 ms, so a 0.05 s limit gets a
    nearest-neighbour tour; the tour is None if even that did not fit."""
    if deadline is not None:
        return _timed_heuristic(instance, starts, kicks_per_cluster, seed, Clock(deadline))
    ptr, verts = instance.cluster_csr
    order = np.argsort(instance.cluster_sizes, kind="stable")
    candidates = np.concatenate([instance.clusters[c] for c in order])[:starts]
    best_tour, best_cost = None, np.inf
    for i, s in enumerate(candidates):
        tour = cheapest_insertion_tour(int(s), instance.costs, instance.cluster_of, ptr, verts)
        left = kicks_per_cluster * instance.m
        chunk, step = 0, 100
        while True:
            tour, cost = _iterated_local_search(
                tour, instance.costs, instance.cluster_of, ptr, verts, min(left, step), seed + 1000 * i + chunk
            )
            if cost < best_cost:
                best_tour, best_cost = tour, cost
            left -= step
            chunk += 1
            if left <= 0:
                break
    return best_tour, float(best_cost)


def initial_tour(
    instance: Instance, given=None, starts: int = 4, deadline: float | None = None
) -> tuple[np.ndarray | None, float, str]:
    """The better of the given tour and the heuristic's: (tour, cost, source); (None, inf,
    "none") if there is none (the heuristic found none by the deadline)."""
    options = []
    if given is not None:
        tour = instance.validate(given)
        options.append((tour, instance.tour_cost(tour), "given"))
    heuristic, cost = heuristic_tour(instance, starts, deadline=deadline)
    if heuristic is not None:
        options.append((heuristic, cost, "heuristic"))
    return min(options, key=lambda o: o[1], default=(None, np.inf, "none"))
