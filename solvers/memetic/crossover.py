"""The memetic algorithm's crossover: a variant of the ordered crossover (OX) on cluster orders.

As in GK 2010, the child takes a random stretch of the first parent, then the remaining
clusters in the cyclic order of the second parent; here that order starts after the stretch's
last cluster in the second parent, so that adjacencies of both parents survive.  Every cluster keeps the vertex of
the parent it came from; the local search then re-chooses vertices.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def ordered_crossover(p1: np.ndarray, p2: np.ndarray, cluster_of: np.ndarray, position_in_p2: np.ndarray) -> np.ndarray:
    """A child of the tours ``p1`` and ``p2``; ``position_in_p2`` is scratch of size m."""
    m = p1.shape[0]
    child = np.empty(m, dtype=np.int64)
    if m < 3:
        child[:] = p1
        return child
    start = np.random.randint(0, m)
    length = np.random.randint(1, m)  # 1 .. m-1 clusters from p1
    taken = np.zeros(m, dtype=np.bool_)
    for s in range(length):
        v = p1[(start + s) % m]
        child[s] = v
        taken[cluster_of[v]] = True
    for i in range(m):
        position_in_p2[cluster_of[p2[i]]] = i
    w = length
    q = position_in_p2[cluster_of[child[length - 1]]]
    for _ in range(m):
        q = (q + 1) % m
        v = p2[q]
        if not taken[cluster_of[v]]:
            child[w] = v
            w += 1
    return child
