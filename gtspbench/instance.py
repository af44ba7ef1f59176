"""The GTSP instance model: vertices, a partition into clusters, a float64 cost matrix.

Every tour that gtspbench records goes through :meth:`Instance.validate` and
:meth:`Instance.tour_cost`, so a solver's own cost claim is never trusted.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Sequence

import numpy as np

from gtspbench.errors import InvalidInstanceError, InvalidTourError


@dataclass(eq=False)
class Instance:
    """A GTSP instance.

    ``cluster_of[v]`` is the cluster (0-based) of vertex ``v``; ``costs[i, j]`` is the cost of
    arc i -> j (asymmetric allowed, diagonal zero).  ``coords`` is set for geometric instances;
    ``depot`` is a vertex that forms a cluster of its own (vertex 0 in the paper's families).
    ``source`` says where the instance came from: family/index/seed or a file.
    ``edge_weight_type`` is the TSPLIB rule that produced ``costs`` from ``coords``.
    """

    name: str
    cluster_of: np.ndarray
    costs: np.ndarray
    coords: np.ndarray | None = None
    depot: int | None = None
    edge_weight_type: str = "EXPLICIT"
    source: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.cluster_of = np.ascontiguousarray(self.cluster_of, dtype=np.int64)
        self.costs = np.ascontiguousarray(self.costs, dtype=np.float64)
        n = self.cluster_of.shape[0]
        if n == 0:
            raise InvalidInstanceError(f"{self.name}: no vertices")
        if self.costs.shape != (n, n):
            raise InvalidInstanceError(
                f"{self.name}: cost matrix is {self.costs.shape}, expected ({n}, {n})")
        if not np.all(np.isfinite(self.costs)):
            i, j = np.argwhere(~np.isfinite(self.costs))[0]
            raise InvalidInstanceError(f"{self.name}: cost {i + 1}->{j + 1} is not finite")
        if np.any(self.costs < 0):
            i, j = np.argwhere(self.costs < 0)[0]
            raise InvalidInstanceError(f"{self.name}: cost {i + 1}->{j + 1} is negative")
        np.fill_diagonal(self.costs, 0.0)
        m = int(self.cluster_of.max()) + 1
        if self.cluster_of.min() < 0:
            raise InvalidInstanceError(f"{self.name}: negative cluster index")
        sizes = np.bincount(self.cluster_of, minlength=m)
        if np.any(sizes == 0):
            raise InvalidInstanceError(
                f"{self.name}: cluster {int(np.argmin(sizes))} is empty")
        if self.coords is not None:
            self.coords = np.ascontiguousarray(self.coords, dtype=np.float64)
            if self.coords.shape != (n, 2):
                raise InvalidInstanceError(f"{self.name}: coords must have shape ({n}, 2)")
        if self.depot is not None and sizes[self.cluster_of[self.depot]] != 1:
            raise InvalidInstanceError(f"{self.name}: depot {self.depot} is not alone in its cluster")

    # --- structure -------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of vertices (the depot included)."""
        return int(self.cluster_of.shape[0])

    @cached_property
    def m(self) -> int:
        """Number of clusters (the depot's cluster included)."""
        return int(self.cluster_of.max()) + 1

    @cached_property
    def cluster_sizes(self) -> np.ndarray:
        return np.bincount(self.cluster_of, minlength=self.m)

    @cached_property
    def clusters(self) -> list[np.ndarray]:
        """The vertices of each cluster, ascending."""
        ptr, verts = self.cluster_csr
        return [verts[ptr[c]:ptr[c + 1]] for c in range(self.m)]

    @cached_property
    def cluster_csr(self) -> tuple[np.ndarray, np.ndarray]:
        """(ptr, vertices): cluster c holds vertices[ptr[c]:ptr[c+1]]; the kernels' format."""
        order = np.argsort(self.cluster_of, kind="stable").astype(np.int64)
        ptr = np.zeros(self.m + 1, dtype=np.int64)
        ptr[1:] = np.cumsum(self.cluster_sizes)
        return ptr, order

    @cached_property
    def is_symmetric(self) -> bool:
        return bool(np.array_equal(self.costs, self.costs.T))

    @property
    def family(self) -> str:
        return str(self.source.get("family", "gtsplib" if "file" in self.source else "adhoc"))

    # --- tours -----------------------------------------------------------------------------
    def validate(self, tour: Sequence[int]) -> np.ndarray:
        """Check that ``tour`` is a closed tour with exactly one vertex of every cluster.

        Returns it as an int64 array; raises :class:`InvalidTourError` naming the first
        missing or doubled cluster.
        """
        try:
            arr = np.asarray(tour, dtype=np.int64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InvalidTourError(f"{self.name}: tour is not a sequence of vertex indices ({exc})") from None
        bad = arr[(arr < 0) | (arr >= self.n)]
        if bad.size:
            raise InvalidTourError(f"{self.name}: vertex {int(bad[0])} is not in 0..{self.n - 1}")
        counts = np.bincount(self.cluster_of[arr], minlength=self.m)
        doubled = np.flatnonzero(counts > 1)
        if doubled.size:
            c = int(doubled[0])
            vs = [int(v) for v in arr if self.cluster_of[v] == c]
            raise InvalidTourError(f"{self.name}: cluster {c} is visited {counts[c]} times (vertices {vs})")
        missing = np.flatnonzero(counts == 0)
        if missing.size:
            raise InvalidTourError(
                f"{self.name}: cluster {int(missing[0])} is missing ({missing.size} of {self.m} clusters missing)")
        return arr

    def tour_cost(self, tour: Sequence[int]) -> float:
        """Length of the closed tour, the arc from the last vertex back to the first included."""
        arr = np.asarray(tour, dtype=np.int64)
        return float(self.costs[arr, np.roll(arr, -1)].sum())

    def canonical(self, tour: Sequence[int]) -> np.ndarray:
        """The same cyclic tour rotated to start at the depot (or at its vertex of cluster 0)."""
        arr = np.asarray(tour, dtype=np.int64)
        start = int(np.flatnonzero(self.cluster_of[arr] == 0)[0])
        return np.roll(arr, -start)
