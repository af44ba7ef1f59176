"""Numba-compiled kernels shared by every heuristic solver (one copy each, imported by all).

Data layout used by every kernel:
- ``costs``: (n, n), arc i -> j; asymmetric allowed, diagonal zero; float64, or int32 when
  every cost is an integer (:func:`solvers.kernels.matrix.compact_costs`, exact either way);
- clusters in CSR form ``ptr, verts``: cluster c holds ``verts[ptr[c]:ptr[c + 1]]``
  (:attr:`gtspbench.instance.Instance.cluster_csr`);
- a (partial) tour is an int64 buffer ``tour`` of which the first ``k`` entries are used,
  read as a cycle.

Kernels that never allocate are compiled :func:`solvers.kernels.jit.allocation_free`, without
numba's reference counting.
"""

from solvers.kernels.cluster_opt import cluster_optimise, cluster_optimise_into, tour_length
from solvers.kernels.insertion import (
    best_cluster_insertion,
    best_position,
    cheapest_insertion_tour,
    insert_at,
    removal_delta,
    remove_at,
)
from solvers.kernels.local_search import move_opt

__all__ = [
    "best_cluster_insertion",
    "best_position",
    "cheapest_insertion_tour",
    "cluster_optimise",
    "cluster_optimise_into",
    "insert_at",
    "move_opt",
    "removal_delta",
    "remove_at",
    "tour_length",
]
