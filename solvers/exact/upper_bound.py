"""The first incumbent: a given tour, the best stored tour, or a quick local search.

A good upper bound matters for the exact solver twice: reduced-cost fixing removes every
edge whose reduced cost exceeds UB - LB, and the tree prunes with it from its first node.
The local search is an iterated local search (double-bridge kicks; 2-opt and or-opt on the
vertex sequence, cluster re-insertion, and the exact re-choice of vertices for the cluster
order); it is always run, and the best of it, the stored tour and a given tour is kept.
"""
from __future__ import annotations

import os
import sqlite3
import time

import numpy as np
from numba import njit

from gtspbench.errors import InvalidTourError
from gtspbench.instance import Instance
from gtspbench.store import Store, StoreError
from solvers.kernels import cheapest_insertion_tour, cluster_optimise, move_opt


@njit(cache=True)
def _two_opt_or_opt(tour: np.ndarray, costs: np.ndarray) -> bool:
    """One first-improvement pass of 2-opt and or-opt (segments of 1-3, either orientation)
    on the symmetric cycle ``tour``, in place; True if it improved."""
    m = tour.shape[0]
    improved = False
    for i in range(m - 1):
        a, b = tour[i], tour[i + 1]
        for j in range(i + 2, m if i > 0 else m - 1):
            c, d = tour[j], tour[(j + 1) % m]
            if costs[a, c] + costs[b, d] < costs[a, b] + costs[c, d] - 1e-12:
                tour[i + 1:j + 1] = tour[i + 1:j + 1][::-1].copy()
                a, b = tour[i], tour[i + 1]
                improved = True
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
                j = (i + off) % m       # insert between tour[j] and tour[j + 1]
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
def _descend(tour: np.ndarray, costs: np.ndarray, cluster_of: np.ndarray, ptr: np.ndarray,
             verts: np.ndarray) -> tuple[np.ndarray, float]:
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
def _iterated_local_search(tour: np.ndarray, costs: np.ndarray, cluster_of: np.ndarray,
                           ptr: np.ndarray, verts: np.ndarray, kicks: int,
                           seed: int) -> tuple[np.ndarray, float]:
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


def heuristic_tour(instance: Instance, starts: int = 4, kicks_per_cluster: int = 25,
                   seed: int = 0, deadline: float | None = None) -> tuple[np.ndarray, float]:
    """Iterated local search (``kicks_per_cluster`` * m double-bridge kicks each) from
    cheapest-insertion tours grown from ``starts`` vertices; it stops early, with what it
    has, at ``deadline`` (a time.perf_counter() value).  Without a deadline the kicks run in
    chunks of 100; with one, each chunk is sized to a quarter of the time left at the rate
    of the last (a kick on 217vm1084 costs 35 ms: 100 of them overran a 1 s budget 4-fold)."""
    ptr, verts = instance.cluster_csr
    order = np.argsort(instance.cluster_sizes, kind="stable")
    candidates = np.concatenate([instance.clusters[c] for c in order])[:starts]
    best_tour, best_cost = None, np.inf
    for i, s in enumerate(candidates):
        tour = cheapest_insertion_tour(int(s), instance.costs, instance.cluster_of, ptr, verts)
        left = kicks_per_cluster * instance.m
        chunk, step = 0, 100 if deadline is None else 1
        while True:
            began = time.perf_counter()
            tour, cost = _iterated_local_search(tour, instance.costs, instance.cluster_of, ptr,
                                                verts, min(left, step), seed + 1000 * i + chunk)
            if cost < best_cost:
                best_tour, best_cost = tour, cost
            left -= step
            chunk += 1
            if deadline is not None:
                per_kick = (time.perf_counter() - began) / step
                step = int(min(100, max(1, (deadline - time.perf_counter()) / 4 / max(per_kick, 1e-6))))
            if left <= 0 or (deadline is not None and time.perf_counter() > deadline):
                break
        if deadline is not None and time.perf_counter() > deadline:
            break
    return best_tour, float(best_cost)


def stored_tour(instance: Instance, store_path: str | None) -> tuple[np.ndarray, float] | None:
    """The best tour of this instance in the shared store, if the store exists, can be read
    and holds a tour valid for this instance."""
    if store_path is None or not os.path.exists(store_path):
        return None
    try:
        with Store(store_path, readonly=True) as store:
            found = store.best_tour(instance.name)
    except (sqlite3.Error, ValueError, StoreError):  # being written by others, older, foreign
        return None
    if found is None:
        return None
    try:
        tour = instance.validate(found[0])
    except InvalidTourError:
        return None
    return tour, instance.tour_cost(tour)


def initial_tour(instance: Instance, given=None, store_path: str | None = None,
                 starts: int = 4, deadline: float | None = None) -> tuple[np.ndarray, float, str]:
    """The best of the given tour, the stored tour and the heuristic: (tour, cost, source)."""
    options = []
    if given is not None:
        tour = instance.validate(given)
        options.append((tour, instance.tour_cost(tour), "given"))
    found = stored_tour(instance, store_path)
    if found is not None:
        options.append((*found, "store"))
    tour, cost = heuristic_tour(instance, starts, deadline=deadline)
    options.append((tour, cost, "heuristic"))
    return min(options, key=lambda o: o[1])
