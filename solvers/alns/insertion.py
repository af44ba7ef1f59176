"""Insertion (repair) operators of GLNS and its initial tours.

Cluster-to-vertex bounds prune the search for a cluster's best insertion: inserting any vertex
of cluster c between a and b costs at least ``to_set[c, a] + from_set[c, b] - costs[a, b]``.
Positions follow GLNS: "at position i" means between ``tour[i - 1]`` and ``tour[i]``
(cyclically), i.e. :func:`solvers.kernels.insert_at` after position i - 1.

The operators keep ``edges[i] = costs[tour[i - 1], tour[i]]`` beside the tour
(:func:`fill_edges`, :func:`insert_vertex`, :func:`remove_vertex`): a scan of the tour then
reads the cost matrix only where the bound cannot prune (scans about 20% faster on 212u1060,
whose 9 MB matrix does not fit in the cache).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from solvers.alns.selection import below, pdf_select
from solvers.kernels import insert_at, remove_at
from solvers.kernels.jit import allocation_free

RANDPDF, CHEAPEST = 0, 1


@njit(cache=True)
def set_vertex_distances(
    costs: np.ndarray, cluster_of: np.ndarray, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(from_set, to_set, near_set), each (m, n): the cheapest arc from cluster c to vertex v,
    from v to c, and in either direction.  Indexed [c, v] so that scanning a tour for one
    cluster reads one row."""
    n = costs.shape[0]
    from_set = np.full((m, n), np.inf)
    to_set = np.full((m, n), np.inf)
    for u in range(n):
        cu = cluster_of[u]
        for v in range(n):
            d = costs[u, v]
            if d < from_set[cu, v]:
                from_set[cu, v] = d
            cv = cluster_of[v]
            if d < to_set[cv, u]:
                to_set[cv, u] = d
    near_set = np.minimum(from_set, to_set)
    return from_set, to_set, near_set


@allocation_free(inline=True)
def fill_edges(tour: np.ndarray, k: int, costs: np.ndarray, edges: np.ndarray) -> None:
    """``edges[i] = costs[tour[i - 1], tour[i]]`` for the cycle ``tour[:k]``."""
    for i in range(k):
        edges[i] = costs[tour[i - 1] if i > 0 else tour[k - 1], tour[i]]


@allocation_free(inline=True)
def insert_vertex(tour: np.ndarray, edges: np.ndarray, k: int, pos: int, v: int, costs: np.ndarray) -> int:
    """Insert ``v`` at position ``pos`` (0..k) and update ``edges``; returns the new length."""
    k = insert_at(tour, k, pos - 1, v)
    insert_at(edges, k - 1, pos - 1, 0.0)
    edges[pos] = costs[tour[pos - 1] if pos > 0 else tour[k - 1], v]
    nxt = pos + 1 if pos + 1 < k else 0
    edges[nxt] = costs[v, tour[nxt]]
    return k


@allocation_free(inline=True)
def remove_vertex(tour: np.ndarray, edges: np.ndarray, k: int, pos: int, costs: np.ndarray) -> int:
    """Remove position ``pos`` and update ``edges``; returns the new length."""
    k = remove_at(tour, k, pos)
    remove_at(edges, k + 1, pos)
    if k > 0:
        j = pos if pos < k else 0
        edges[j] = costs[tour[j - 1] if j > 0 else tour[k - 1], tour[j]]
    return k


@allocation_free
def best_insertion(
    rng: np.random.Generator,
    tour: np.ndarray,
    edges: np.ndarray,
    k: int,
    c: int,
    noise: float,
    best_v: int,
    best_pos: int,
    best_cost: float,
    costs: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
) -> tuple[int, int, float]:
    """Cheapest (vertex, position, cost) of cluster ``c`` in ``tour[:k]`` if it beats the
    given best; each cost gets ``noise * U(0,1) * |cost|`` added (GLNS's additive noise)."""
    to_c, from_c = to_set[c], from_set[c]
    lo, hi = ptr[c], ptr[c + 1]
    a = tour[k - 1]
    for i in range(k):
        b = tour[i]
        dab = edges[i]
        if not to_c[a] + from_c[b] - dab > best_cost:
            for j in range(lo, hi):
                v = verts[j]
                d = costs[a, v] + costs[v, b] - dab
                if noise > 0.0:
                    d += noise * rng.random() * abs(d)
                if d < best_cost:
                    best_cost = d
                    best_v = v
                    best_pos = i
        a = b
    return best_v, best_pos, best_cost


@allocation_free
def randpdf_insertion(
    rng: np.random.Generator,
    tour: np.ndarray,
    k: int,
    sets: np.ndarray,
    r: int,
    power: float,
    noise: float,
    costs: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
    near_set: np.ndarray,
    buf: np.ndarray,
    edges: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """GLNS's unified insertion: pick the next cluster of ``sets[:r]`` by rank of its distance
    to the tour (power < 0 nearest first, 0 random, > 0 farthest first) and insert its best
    vertex at its best (noisy) position; returns the new length.  ``sets`` is consumed;
    ``buf`` and ``scratch`` are work arrays of length >= r."""
    fill_edges(tour, k, costs, edges)
    for i in range(r):
        c = sets[i]
        md = np.inf
        for t in range(k):
            x = near_set[c, tour[t]]
            if x < md:
                md = x
        buf[i] = md
    last = -1
    while r > 0:
        if last >= 0:
            for i in range(r):
                x = near_set[sets[i], last]
                if x < buf[i]:
                    buf[i] = x
        idx = pdf_select(rng, buf, r, power, scratch)
        v, pos, _ = best_insertion(
            rng, tour, edges, k, sets[idx], noise, -1, 0, np.inf, costs, ptr, verts, from_set, to_set
        )
        k = insert_vertex(tour, edges, k, pos, v, costs)
        last = v
        for i in range(idx, r - 1):
            sets[i] = sets[i + 1]
            buf[i] = buf[i + 1]
        r -= 1
    return k


@allocation_free
def cheapest_insertion(
    rng: np.random.Generator,
    tour: np.ndarray,
    k: int,
    sets: np.ndarray,
    r: int,
    costs: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
    best_cost: np.ndarray,
    best_v: np.ndarray,
    best_tail: np.ndarray,
    edges: np.ndarray,
) -> int:
    """Insert, at each step, the globally cheapest (cluster, vertex, position) of ``sets[:r]``.

    Each cluster's best insertion is cached by the tail vertex of its edge: inserting v into
    edge (a, b) only invalidates clusters whose best edge was (a, b); the others just compare
    the two new edges (a, v) and (v, b).  ``best_*`` are work arrays of length >= r.  No
    noise: ``rng`` is never drawn from.
    """
    fill_edges(tour, k, costs, edges)
    for i in range(r):
        v, pos, d = best_insertion(
            rng, tour, edges, k, sets[i], 0.0, -1, 0, np.inf, costs, ptr, verts, from_set, to_set
        )
        best_cost[i] = d
        best_v[i] = v
        best_tail[i] = tour[pos - 1] if pos > 0 else tour[k - 1]
    while r > 0:
        idx = 0
        for i in range(1, r):
            if best_cost[i] < best_cost[idx]:
                idx = i
        v, a = best_v[idx], best_tail[idx]
        p = 0
        while tour[p] != a:
            p += 1
        k = insert_vertex(tour, edges, k, p + 1, v, costs)
        b = tour[p + 2 if p + 2 < k else p + 2 - k]
        r -= 1
        sets[idx], best_cost[idx] = sets[r], best_cost[r]
        best_v[idx], best_tail[idx] = best_v[r], best_tail[r]
        for i in range(r):
            c = sets[i]
            if best_tail[i] == a:
                u, pos, d = best_insertion(
                    rng, tour, edges, k, c, 0.0, -1, 0, np.inf, costs, ptr, verts, from_set, to_set
                )
                best_cost[i] = d
                best_v[i] = u
                best_tail[i] = tour[pos - 1] if pos > 0 else tour[k - 1]
                continue
            dav, dvb = costs[a, v], costs[v, b]
            for j in range(ptr[c], ptr[c + 1]):
                u = verts[j]
                d = costs[a, u] + costs[u, v] - dav
                if d < best_cost[i]:
                    best_cost[i] = d
                    best_v[i] = u
                    best_tail[i] = a
                d = costs[v, u] + costs[u, b] - dvb
                if d < best_cost[i]:
                    best_cost[i] = d
                    best_v[i] = u
                    best_tail[i] = v
    return k


@njit(cache=True)
def random_insertion_tour(
    rng: np.random.Generator,
    tour: np.ndarray,
    m: int,
    costs: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
) -> None:
    """GLNS's initial tour: clusters in random order, each inserted with its best vertex at its
    best position under noise 0.75 (the first one a random vertex)."""
    order = rng.permutation(m)
    c = order[0]
    tour[0] = verts[ptr[c] + below(rng, ptr[c + 1] - ptr[c])]
    k = 1
    edges = np.zeros(m)
    for i in range(1, m):
        v, pos, _ = best_insertion(
            rng, tour, edges, k, order[i], 0.75, -1, 0, np.inf, costs, ptr, verts, from_set, to_set
        )
        k = insert_vertex(tour, edges, k, pos, v, costs)


@njit(cache=True)
def random_tour(rng: np.random.Generator, tour: np.ndarray, m: int, ptr: np.ndarray, verts: np.ndarray) -> None:
    """A random cluster order with a random vertex of each cluster."""
    order = rng.permutation(m)
    for i in range(m):
        c = order[i]
        tour[i] = verts[ptr[c] + below(rng, ptr[c + 1] - ptr[c])]


@allocation_free
def shuffle_clusters(rng: np.random.Generator, verts: np.ndarray, ptr: np.ndarray, sets: np.ndarray, r: int) -> None:
    """Shuffle the vertex order inside the clusters ``sets[:r]`` so that first-minimum ties
    are broken at random (GLNS's randomize_sets)."""
    for i in range(r):
        c = sets[i]
        lo, hi = ptr[c], ptr[c + 1]
        for j in range(hi - 1, lo, -1):
            t = lo + below(rng, j - lo + 1)
            verts[j], verts[t] = verts[t], verts[j]
