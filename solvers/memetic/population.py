"""A generation: distinct tours, kept sorted by cost (GK 2010 keep no two equal chromosomes).

Tours are stored in a canonical form so that equal cycles compare equal: rotated to start at
the vertex of cluster 0 and, on symmetric costs, read in the direction whose second cluster
has the smaller index (a reversed symmetric tour is the same solution).  The population is a
pair of arrays, ``tours`` (capacity x m) and ``costs`` (capacity), of which the first ``size``
rows are used.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from solvers.kernels.local_search import IMPROVEMENT_EPS


@njit(cache=True)
def canonicalise(tour: np.ndarray, cluster_of: np.ndarray, symmetric: bool, out: np.ndarray) -> None:
    """Write the canonical form of the cycle ``tour`` into ``out``."""
    m = tour.shape[0]
    start = 0
    for i in range(m):
        if cluster_of[tour[i]] == 0:
            start = i
            break
    backward = symmetric and m > 2 and (cluster_of[tour[(start - 1) % m]] < cluster_of[tour[(start + 1) % m]])
    for i in range(m):
        out[i] = tour[(start - i) % m] if backward else tour[(start + i) % m]


@njit(cache=True)
def random_tour(cluster_of: np.ndarray, ptr: np.ndarray, verts: np.ndarray) -> np.ndarray:
    """A uniformly random cluster order with a uniformly random vertex of each cluster."""
    m = ptr.shape[0] - 1
    order = np.random.permutation(m)
    tour = np.empty(m, dtype=np.int64)
    for i in range(m):
        c = order[i]
        tour[i] = verts[np.random.randint(ptr[c], ptr[c + 1])]
    return tour


@njit(cache=True)
def add_unique(
    tours: np.ndarray,
    costs: np.ndarray,
    size: int,
    tour: np.ndarray,
    cost: float,
    cluster_of: np.ndarray,
    symmetric: bool,
) -> int:
    """Append ``tour`` (canonicalised) unless an equal tour is present; returns the new size.
    Tours of different cost differ, so only equal-cost rows are compared entry by entry."""
    m = tour.shape[0]
    canonicalise(tour, cluster_of, symmetric, tours[size])
    for r in range(size):
        if abs(costs[r] - cost) > IMPROVEMENT_EPS:
            continue
        same = True
        for i in range(m):
            if tours[r, i] != tours[size, i]:
                same = False
                break
        if same:
            return size
    costs[size] = cost
    return size + 1


@njit(cache=True)
def sort_by_cost(tours: np.ndarray, costs: np.ndarray, size: int) -> None:
    """Sort the first ``size`` rows by cost, ties in insertion order (stable)."""
    order = np.argsort(costs[:size], kind="mergesort")
    tours[:size] = tours[:size][order]
    costs[:size] = costs[:size][order]
