"""Removal (destroy) operators of GLNS on the cycle ``tour[:k]``, in place.

Each removes ``num`` vertices, writes their clusters to ``removed[:num]`` and returns the new
length.  ``buf`` and ``scratch`` are float work arrays of length >= k.
"""

from __future__ import annotations

import numpy as np

from solvers.alns.selection import below, pdf_select
from solvers.kernels import removal_delta, remove_at
from solvers.kernels.jit import allocation_free

WORST, DISTANCE, SEGMENT = 0, 1, 2


@allocation_free
def worst_removal(
    rng: np.random.Generator,
    tour: np.ndarray,
    k: int,
    num: int,
    power: float,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    removed: np.ndarray,
    buf: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """Remove vertices one at a time, picked by rank of the cost they add to the tour
    (power > 0 favours the costliest, 0 is uniform, < 0 favours the cheapest)."""
    for i in range(k):
        buf[i] = removal_delta(tour, k, i, costs)
    for r in range(num):
        idx = pdf_select(rng, buf, k, power, scratch)
        removed[r] = cluster_of[tour[idx]]
        k = remove_at(tour, k, idx)
        remove_at(buf, k + 1, idx)  # only the two neighbours' savings change
        if k > 0:
            prev = idx - 1 if idx > 0 else k - 1
            nxt = idx if idx < k else 0
            buf[prev] = removal_delta(tour, k, prev, costs)
            buf[nxt] = removal_delta(tour, k, nxt, costs)
    return k


@allocation_free
def distance_removal(
    rng: np.random.Generator,
    tour: np.ndarray,
    k: int,
    num: int,
    power: float,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    removed: np.ndarray,
    buf: np.ndarray,
    removed_vertices: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """Remove a random vertex, then vertices picked by rank of their distance (either
    direction) to a random already-removed vertex (power < 0 favours the nearest)."""
    idx = below(rng, k)
    removed_vertices[0] = tour[idx]
    removed[0] = cluster_of[tour[idx]]
    k = remove_at(tour, k, idx)
    for r in range(1, num):
        s = removed_vertices[below(rng, r)]
        for i in range(k):
            t = tour[i]
            buf[i] = min(costs[s, t], costs[t, s])
        idx = pdf_select(rng, buf, k, power, scratch)
        removed_vertices[r] = tour[idx]
        removed[r] = cluster_of[tour[idx]]
        k = remove_at(tour, k, idx)
    return k


@allocation_free
def segment_removal(
    rng: np.random.Generator, tour: np.ndarray, k: int, num: int, cluster_of: np.ndarray, removed: np.ndarray
) -> int:
    """Remove ``num`` consecutive vertices of the cycle from a random start."""
    i = below(rng, k)
    for r in range(num):
        if i >= k:
            i = 0
        removed[r] = cluster_of[tour[i]]
        k = remove_at(tour, k, i)
    return k


@allocation_free
def apply_removal(
    rng: np.random.Generator,
    kind: int,
    power: float,
    tour: np.ndarray,
    k: int,
    num: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    removed: np.ndarray,
    buf: np.ndarray,
    removed_vertices: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """Dispatch on the operator ``kind`` (WORST, DISTANCE, SEGMENT)."""
    if kind == WORST:
        return worst_removal(rng, tour, k, num, power, costs, cluster_of, removed, buf, scratch)
    if kind == DISTANCE:
        return distance_removal(rng, tour, k, num, power, costs, cluster_of, removed, buf, removed_vertices, scratch)
    return segment_removal(rng, tour, k, num, cluster_of, removed)
