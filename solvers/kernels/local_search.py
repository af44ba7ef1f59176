"""Local-search moves on complete tours shared by the metaheuristics (ALNS, memetic).

``move_opt`` is GLNS's moveopt and the memetic algorithm's cluster-insertion move: take one
vertex out and put the best vertex of its cluster at its best position, while that improves.
"""

from __future__ import annotations

import numpy as np

from solvers.kernels.insertion import best_cluster_insertion, insert_at, removal_delta, remove_at
from solvers.kernels.jit import allocation_free

IMPROVEMENT_EPS = 1e-9


@allocation_free
def move_opt(
    tour: np.ndarray, k: int, costs: np.ndarray, cluster_of: np.ndarray, ptr: np.ndarray, verts: np.ndarray
) -> float:
    """Improve the cycle ``tour[:k]`` in place by cluster re-insertion until no move improves;
    returns the total cost decrease (>= 0)."""
    if k < 3:
        return 0.0
    total = 0.0
    improved = True
    while improved:
        improved = False
        for p in range(k):
            v = tour[p]
            saving = removal_delta(tour, k, p, costs)
            k1 = remove_at(tour, k, p)
            nv, npos, delta = best_cluster_insertion(tour, k1, cluster_of[v], ptr, verts, costs)
            if delta < saving - IMPROVEMENT_EPS:
                insert_at(tour, k1, npos, nv)
                total += saving - delta
                improved = True
            else:
                insert_at(tour, k1, p - 1, v)
    return total
