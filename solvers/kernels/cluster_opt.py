"""Cluster optimisation: for a fixed cyclic order of clusters, the best vertex of every cluster.

It is a shortest-path problem on the layered graph of the clusters in tour order, closed back
to its start; starting from every vertex of the smallest cluster makes it exact
(O(min |C| * sum |C_i| |C_i+1|)).  Each vertex belongs to one cluster and so to one layer,
which lets the labels live in arrays indexed by vertex.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from solvers.kernels.jit import allocation_free


@allocation_free
def tour_length(tour: np.ndarray, k: int, costs: np.ndarray) -> float:
    """Length of the cycle ``tour[:k]`` (summed in tour order, closing arc last)."""
    if k == 0:
        return 0.0
    total = 0.0
    for i in range(k - 1):
        total += costs[tour[i], tour[i + 1]]
    return total + costs[tour[k - 1], tour[0]]


@njit(cache=True)
def cluster_optimise(
    order: np.ndarray, costs: np.ndarray, ptr: np.ndarray, verts: np.ndarray
) -> tuple[np.ndarray, float]:
    """Best vertices for the cyclic cluster ``order``; returns (tour, cost).

    The tour lists one vertex per entry of ``order``, in that order, rotated to start at the
    smallest cluster.
    """
    m = order.shape[0]
    n = costs.shape[0]
    best_tour = np.empty(m, dtype=np.int64)
    cost = cluster_optimise_into(
        order, m, costs, ptr, verts, np.empty(m, dtype=np.int64), np.empty(n), np.empty(n, dtype=np.int64), best_tour
    )
    return best_tour, cost


@allocation_free
def cluster_optimise_into(
    order: np.ndarray,
    m: int,
    costs: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    rot: np.ndarray,
    dist: np.ndarray,
    pred: np.ndarray,
    best_tour: np.ndarray,
) -> float:
    """:func:`cluster_optimise` of ``order[:m]`` without allocating: writes the tour to
    ``best_tour[:m]`` and returns its cost.  Work arrays: ``rot`` (>= m), ``dist`` and ``pred``
    (>= n, indexed by vertex).
    """
    # rotate the order so that the smallest cluster comes first: fewest start vertices
    first = 0
    for i in range(1, m):
        c, f = order[i], order[first]
        if ptr[c + 1] - ptr[c] < ptr[f + 1] - ptr[f]:
            first = i
    for i in range(m):
        j = first + i
        rot[i] = order[j - m if j >= m else j]
    c0 = rot[0]
    if m == 1:
        best_tour[0] = verts[ptr[c0]]
        return 0.0
    best_cost = np.inf
    for si in range(ptr[c0], ptr[c0 + 1]):
        s = verts[si]
        c1 = rot[1]
        for j in range(ptr[c1], ptr[c1 + 1]):
            v = verts[j]
            dist[v] = costs[s, v]
            pred[v] = s
        for layer in range(2, m):
            cp, cc = rot[layer - 1], rot[layer]
            for j in range(ptr[cc], ptr[cc + 1]):
                v = verts[j]
                bd = np.inf
                bp = -1
                for i in range(ptr[cp], ptr[cp + 1]):
                    u = verts[i]
                    d = dist[u] + costs[u, v]
                    if d < bd:
                        bd = d
                        bp = u
                dist[v] = bd
                pred[v] = bp
        cl = rot[m - 1]
        bd = np.inf
        bl = -1
        for j in range(ptr[cl], ptr[cl + 1]):
            v = verts[j]
            d = dist[v] + costs[v, s]
            if d < bd:
                bd = d
                bl = v
        if bd < best_cost:
            best_cost = bd
            v = bl
            for layer in range(m - 1, 0, -1):
                best_tour[layer] = v
                v = pred[v]
            best_tour[0] = s
    return best_cost
