"""Blossoms of the cluster graph, for both formulations.

A tour's edges (or arcs) between clusters form a Hamiltonian cycle of the clusters, so with
z_ab = x(C_a : C_b) (both directions of arcs) every 2-matching inequality of the cluster graph
holds: for a set H of clusters and an odd set T of cluster pairs, each with one cluster in H,

    z(E(H)) + z(T) <= |H| + (|T| - 1) / 2

(half the degree rows of H plus z_t <= 1 for t in T, rounded down).  On the vertices, with U_H
the union of H's clusters and U_t that of a pair t's, z(E(H)) = x(E(U_H)) and z_t = x(E(U_t)):
no edge joins two vertices of one cluster.  Where the clusters are regions (GTSPLIB's, dubins'
headings at one place), the LP points of GSECs alone are half-integral among the clusters:
31pr152's root point violated a blossom by 1.0 and gave a bound 1.57% below the optimum.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from solvers.exact.maxflow import SUPPORT_EPS


@dataclass(frozen=True)
class Blossom:
    """A handle of clusters, its teeth (cluster pairs (a in H, b not in H)) and the bound."""

    handle: np.ndarray  # (m,) bool
    teeth: list[tuple[int, int]]
    rhs: float

    @cached_property
    def key(self) -> bytes:
        return b"bl" + np.packbits(self.handle).tobytes() + np.array(self.teeth, dtype=np.int32).tobytes()


def cluster_load(cluster_of: np.ndarray, u: np.ndarray, v: np.ndarray, x: np.ndarray) -> np.ndarray:
    """z_ab = the x of the edges (or arcs) u - v between clusters a and b, as a symmetric
    (m, m) array."""
    m = int(cluster_of.max()) + 1
    z = np.zeros((m, m))
    np.add.at(z, (cluster_of[u], cluster_of[v]), x)
    return z + z.T


def violated_blossoms(z: np.ndarray, min_violation: float) -> list[Blossom]:
    """Blossoms violated by more than ``min_violation`` at the cluster point ``z``, by the
    odd-component heuristic of Padberg and Hong: each handle H is a connected component of the
    pairs with 0 < z < 1; its teeth are the pairs of delta(H) with z > 1/2, made odd by adding
    or dropping the one with z closest to 1/2 (z_t - 1/2 is what a tooth adds to the
    violation)."""
    m = z.shape[0]
    fractional = (z > SUPPORT_EPS) & (z < 1.0 - SUPPORT_EPS)
    count, label = connected_components(csr_matrix(fractional), directed=False)
    found = []
    for h in range(count):
        in_h = label == h
        size = int(in_h.sum())
        if size < 2 or size > m - 2:
            continue
        inside, outside = np.flatnonzero(in_h), np.flatnonzero(~in_h)
        ia, ib = np.nonzero(z[np.ix_(inside, outside)] > SUPPORT_EPS)
        a, b = inside[ia], outside[ib]
        load = z[a, b]
        teeth = load > 0.5
        if teeth.sum() % 2 == 0 and load.size:
            flip = int(np.argmin(np.abs(load - 0.5)))
            teeth[flip] = not teeth[flip]
        if teeth.sum() < 3:
            continue
        rhs = size + (int(teeth.sum()) - 1) / 2
        if z[np.ix_(inside, inside)].sum() / 2 + load[teeth].sum() - rhs > min_violation:
            found.append(Blossom(in_h, sorted(zip(a[teeth].tolist(), b[teeth].tolist())), rhs))
    return found
