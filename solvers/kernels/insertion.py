"""Insertion and removal costs on a partial tour, and cheapest insertion of whole clusters.

Inserting vertex v after position p of the cycle ``tour[:k]`` costs
``c[a, v] + c[v, b] - c[a, b]`` with a = tour[p], b = tour[p + 1]; the same formula serves the
insertion baseline, the ALNS repair operators and the memetic local search.  Neighbours on
the cycle are found by a comparison, not ``%``: a 64-bit division made the scans 2.5 times
slower.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from solvers.kernels.jit import allocation_free


@allocation_free
def best_position(tour: np.ndarray, k: int, v: int, costs: np.ndarray) -> tuple[int, float]:
    """Cheapest place for ``v`` in the cycle ``tour[:k]``: (insert after position p, delta)."""
    if k == 0:
        return -1, 0.0
    bp = 0
    bd = np.inf
    for p in range(k):
        a = tour[p]
        b = tour[p + 1] if p + 1 < k else tour[0]
        d = costs[a, v] + costs[v, b] - costs[a, b]
        if d < bd:
            bd = d
            bp = p
    return bp, bd


@allocation_free
def best_cluster_insertion(
    tour: np.ndarray, k: int, cluster: int, ptr: np.ndarray, verts: np.ndarray, costs: np.ndarray
) -> tuple[int, int, float]:
    """Best (vertex, position, delta) to insert one vertex of ``cluster`` into ``tour[:k]``."""
    bv = -1
    bp = -1
    bd = np.inf
    for j in range(ptr[cluster], ptr[cluster + 1]):
        v = verts[j]
        p, d = best_position(tour, k, v, costs)
        if d < bd:
            bd = d
            bp = p
            bv = v
    return bv, bp, bd


@allocation_free
def insert_at(tour: np.ndarray, k: int, p: int, v: int) -> int:
    """Insert ``v`` after position ``p`` (p = -1: at the front); returns the new length."""
    for i in range(k, p + 1, -1):
        tour[i] = tour[i - 1]
    tour[p + 1] = v
    return k + 1


@allocation_free
def remove_at(tour: np.ndarray, k: int, p: int) -> int:
    """Remove the entry at position ``p``; returns the new length."""
    for i in range(p, k - 1):
        tour[i] = tour[i + 1]
    return k - 1


@allocation_free
def removal_delta(tour: np.ndarray, k: int, p: int, costs: np.ndarray) -> float:
    """Cost saved by removing position ``p`` of the cycle ``tour[:k]`` (k >= 2)."""
    a = tour[p - 1] if p > 0 else tour[k - 1]
    v = tour[p]
    b = tour[p + 1] if p + 1 < k else tour[0]
    return costs[a, v] + costs[v, b] - costs[a, b]


@njit(cache=True)
def cheapest_insertion_tour(
    start: int, costs: np.ndarray, cluster_of: np.ndarray, ptr: np.ndarray, verts: np.ndarray
) -> np.ndarray:
    """Tour grown from ``start`` by inserting, at each step, the globally cheapest
    (cluster, vertex, position) among the clusters not yet visited."""
    m = ptr.shape[0] - 1
    tour = np.empty(m, dtype=np.int64)
    tour[0] = start
    k = 1
    visited = np.zeros(m, dtype=np.bool_)
    visited[cluster_of[start]] = True
    for _ in range(m - 1):
        bc = -1
        bv = -1
        bp = -1
        bd = np.inf
        for c in range(m):
            if visited[c]:
                continue
            v, p, d = best_cluster_insertion(tour, k, c, ptr, verts, costs)
            if d < bd:
                bd = d
                bc = c
                bv = v
                bp = p
        k = insert_at(tour, k, bp, bv)
        visited[bc] = True
    return tour
