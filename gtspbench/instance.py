"""The GTSP instance model: vertices, a partition into clusters, a float64 cost matrix.

Every tour that gtspbench records goes through :meth:`Instance.validate` and
:meth:`Instance.tour_cost`, so a solver's own cost claim is never trusted.

An Instance is immutable once built: its derived fields (clusters, sizes, symmetry) are
computed in the constructor and its arrays are read-only, because the sweep pickles
instances in pool threads while the main thread reads them (a cache filled lazily during a
pickle once broke it: "dictionary changed size during iteration").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gtspbench.errors import InvalidInstanceError, InvalidTourError

# A tour of m clusters has m arcs, so m * (largest cost) bounds every tour's cost.  2^53 keeps
# that sum finite and integer costs exact in float64, and keeps each solver's integer scaling
# in range: LKH scales m arcs into 2^23 - 1 (solvers/lkh/scaling.py), OR-Tools and PyVRP
# scale by powers of ten into int64 (solvers/costs.py).
MAX_TOUR_COST = 2.0**53
# LKH's scale is (2^23 - m) / (m * largest): a largest cost near 1e-308 makes it infinite
MIN_LARGEST_COST = 1e-100
MAX_COORDINATE = 2.0**53  # beyond it, distances (and drawing ranges) leave the cost bound


def _check_cost_range(name: str, costs: np.ndarray, m: int) -> None:
    """Refuse costs under which a tour's cost, or a solver's integer scaling, is not finite."""
    flat = int(np.argmax(costs))
    largest = float(costs.flat[flat])
    i, j = divmod(flat, costs.shape[0])
    if largest > MAX_TOUR_COST / m:  # (as the reader checks: largest * m may round up)
        raise InvalidInstanceError(
            f"{name}: cost {i + 1}->{j + 1} is too large: with {m} clusters a tour could cost "
            f"more than 2^53 = {MAX_TOUR_COST:.0f} (the largest cost may be 2^53 / {m})"
        )
    if 0.0 < largest < MIN_LARGEST_COST:
        raise InvalidInstanceError(
            f"{name}: every cost is below {MIN_LARGEST_COST:g}, where "
            "the solvers' integer scaling overflows (scale the costs up)"
        )


@dataclass(eq=False, frozen=True)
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
    # derived in __post_init__ (never lazily: see the module docstring)
    m: int = field(init=False, repr=False)
    cluster_sizes: np.ndarray = field(init=False, repr=False)
    cluster_csr: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)
    clusters: list[np.ndarray] = field(init=False, repr=False)
    is_symmetric: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        # copies: the caller's arrays stay the caller's, ours become read-only
        put("cluster_of", np.array(self.cluster_of, dtype=np.int64, order="C"))
        put("costs", np.array(self.costs, dtype=np.float64, order="C"))
        n = self.cluster_of.shape[0]
        if n == 0:
            raise InvalidInstanceError(f"{self.name}: no vertices")
        if self.costs.shape != (n, n):
            raise InvalidInstanceError(f"{self.name}: cost matrix is {self.costs.shape}, expected ({n}, {n})")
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
        _check_cost_range(self.name, self.costs, m)
        sizes = np.bincount(self.cluster_of, minlength=m)
        if np.any(sizes == 0):
            raise InvalidInstanceError(f"{self.name}: cluster {int(np.argmin(sizes))} is empty")
        if self.coords is not None:
            put("coords", np.array(self.coords, dtype=np.float64, order="C"))
            if self.coords.shape != (n, 2):
                raise InvalidInstanceError(f"{self.name}: coords must have shape ({n}, 2)")
            if not np.all(np.abs(self.coords) <= MAX_COORDINATE):  # (NaN fails too)
                raise InvalidInstanceError(
                    f"{self.name}: coordinates must be finite and at most 2^53 = {MAX_COORDINATE:.0f} in magnitude"
                )
        if self.depot is not None and sizes[self.cluster_of[self.depot]] != 1:
            raise InvalidInstanceError(f"{self.name}: depot {self.depot} is not alone in its cluster")
        order = np.argsort(self.cluster_of, kind="stable").astype(np.int64)
        ptr = np.zeros(m + 1, dtype=np.int64)
        ptr[1:] = np.cumsum(sizes)
        put("m", m)
        put("cluster_sizes", sizes)
        put("cluster_csr", (ptr, order))
        put("clusters", [order[ptr[c] : ptr[c + 1]] for c in range(m)])
        put("is_symmetric", bool(np.array_equal(self.costs, self.costs.T)))
        put("source", dict(self.source))
        for arr in (self.cluster_of, self.costs, self.coords, sizes, ptr, order):
            if arr is not None:
                arr.setflags(write=False)

    # --- structure -------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of vertices (the depot included)."""
        return int(self.cluster_of.shape[0])

    @property
    def family(self) -> str:
        return str(self.source.get("family", "gtsplib" if "file" in self.source else "adhoc"))

    # --- tours -----------------------------------------------------------------------------
    def validate(self, tour: Sequence[int] | np.ndarray) -> np.ndarray:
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
                f"{self.name}: cluster {int(missing[0])} is missing ({missing.size} of {self.m} clusters missing)"
            )
        return arr

    def tour_cost(self, tour: Sequence[int] | np.ndarray) -> float:
        """Length of the closed tour, the arc from the last vertex back to the first included."""
        arr = np.asarray(tour, dtype=np.int64)
        return float(self.costs[arr, np.roll(arr, -1)].sum())

    def canonical(self, tour: Sequence[int] | np.ndarray) -> np.ndarray:
        """The same cyclic tour rotated to start at the depot (or at its vertex of cluster 0)."""
        arr = np.asarray(tour, dtype=np.int64)
        start = int(np.flatnonzero(self.cluster_of[arr] == 0)[0])
        return np.roll(arr, -start)
