"""The memetic algorithm's local search on complete tours (after Gutin and Karapetyan 2010).

Every child is improved until no move improves it.  The moves:
- ``two_opt_move``: reverse a stretch of the tour (symmetric costs only: a reversal changes
  the direction of every arc inside it);
- ``or_opt_move``: move a stretch of 2..``OR_OPT_MAX_LEN`` clusters elsewhere, keeping its
  direction (3-opt "segment insertion", direction-safe); on symmetric costs the reversed
  stretch is tried too;
- ``swap_move``: exchange the positions of two clusters, each with its best vertex for its new
  neighbours (direction-safe);
- ``insertion_move``: take a cluster out and insert its best vertex at its best place next to
  a neighbouring cluster (the neighbour-list form of the shared ``move_opt``);
- the shared kernels ``cluster_optimise`` (the best vertex of every cluster for the cluster
  order) and ``move_opt`` (cluster insertion over every position): exact, applied once the
  neighbour-list moves are exhausted.

Speed comes from two classic devices: each cluster's partners are its ``near`` clusters (the
closest ones by their closest pair of vertices), and "don't-look bits": a cluster is examined
again only after its neighbourhood changed.  The moves at cluster c read the arcs at c and the
arcs at c's near clusters (2-opt partners, swap partners, insertion places; or-opt stretches
are tried from both ends, each end with its own near clusters, so a stretch's moves are those
of its end clusters).  So each move marks the clusters at the arcs it changed
(``changed``), and ``neighbour_search`` re-examines those clusters and every cluster that
has one of them among its near clusters: when no cluster is dirty, no move improves.  A move
is applied only when it lowers the cost by more than ``IMPROVEMENT_EPS``, so the search
ends.  Tours are int64 arrays of m vertices, one per cluster, read as a cycle; ``pos[c]`` is
the position of cluster c.

Under a time limit the search takes a ``deadline`` (``time.perf_counter()`` seconds): it
looks at the clock every ``CLOCK_EVERY`` examined clusters and before each exact kernel, and
stops there, its tour a valid, partly improved one.  Without it (``inf``) the clock is never
read, and the moves, hence the tours, are the same as with a deadline not yet reached.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit, objmode

from solvers.kernels import cluster_optimise, move_opt, tour_length
from solvers.kernels.local_search import IMPROVEMENT_EPS

OR_OPT_MAX_LEN = 3
NEAR_CLUSTERS = 16
CLOCK_EVERY = 32  # examined clusters between two looks at the clock (about 0.5 us each)


@njit(cache=True)
def _clock(deadline: float) -> float:
    """``time.perf_counter()``; 0 without a deadline (the clock is then never read)."""
    if deadline == math.inf:
        return 0.0
    with objmode(now="float64"):  # numba: objmode hands back only variables it assigns
        now = time.perf_counter()
    return now  # noqa: RET504


@njit(cache=True)
def _past(deadline: float) -> bool:
    """Whether ``deadline`` has passed."""
    return deadline != math.inf and _clock(deadline) >= deadline


@njit(cache=True)
def near_clusters(costs: np.ndarray, cluster_of: np.ndarray, m: int, k: int) -> np.ndarray:
    """For every cluster, its ``k`` closest other clusters (distance: the cheapest arc either
    way between their vertices), closest first; shape (m, min(k, m - 1)).  The matrix is read
    row by row (a column walk costs a cache miss per entry at 1,000 vertices): the cheapest
    arc from each cluster to each, then the cheaper of the two directions."""
    n = costs.shape[0]
    dist = np.full((m, m), np.inf)
    for u in range(n):
        cu = cluster_of[u]
        for v in range(n):
            cv = cluster_of[v]
            if costs[u, v] < dist[cu, cv]:
                dist[cu, cv] = costs[u, v]
    for a in range(m):
        for b in range(a + 1, m):
            d = min(dist[a, b], dist[b, a])
            dist[a, b] = d
            dist[b, a] = d
    k = min(k, m - 1)
    near = np.empty((m, k), dtype=np.int64)
    for c in range(m):
        dist[c, c] = -1.0  # sorts first, then skipped
        order = np.argsort(dist[c], kind="mergesort")
        near[c] = order[1 : k + 1]
    return near


@njit(cache=True)
def reverse_near(near: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The reverse of ``near`` as CSR (ptr, clusters): the clusters that have cluster x among
    their near clusters are ``clusters[ptr[x]:ptr[x + 1]]``."""
    m = near.shape[0]
    ptr = np.zeros(m + 1, dtype=np.int64)
    for c in range(m):
        for t in range(near.shape[1]):
            ptr[near[c, t] + 1] += 1
    for x in range(m):
        ptr[x + 1] += ptr[x]
    fill = ptr[:-1].copy()
    clusters = np.empty(ptr[m], dtype=np.int64)
    for c in range(m):
        for t in range(near.shape[1]):
            x = near[c, t]
            clusters[fill[x]] = c
            fill[x] += 1
    return ptr, clusters


@njit(cache=True)
def _mark(changed: np.ndarray, cluster_of: np.ndarray, a: int, b: int, c: int, d: int) -> None:
    """Mark the clusters of the vertices at an arc a move changed."""
    changed[cluster_of[a]] = True
    changed[cluster_of[b]] = True
    changed[cluster_of[c]] = True
    changed[cluster_of[d]] = True


@njit(cache=True)
def _set_positions(tour: np.ndarray, pos: np.ndarray, cluster_of: np.ndarray) -> None:
    for i in range(tour.shape[0]):
        pos[cluster_of[tour[i]]] = i


@njit(cache=True)
def _reverse_path(tour: np.ndarray, pos: np.ndarray, cluster_of: np.ndarray, p: int, q: int) -> None:
    """Reverse the cyclic stretch of positions p..q, or its complement when that is shorter
    (the same cycle on symmetric costs)."""
    m = tour.shape[0]
    length = (q - p) % m + 1
    if 2 * length > m:
        p, q, length = (q + 1) % m, (p - 1) % m, m - length
    for s in range(length // 2):
        x, y = (p + s) % m, (q - s) % m
        tour[x], tour[y] = tour[y], tour[x]
        pos[cluster_of[tour[x]]] = x
        pos[cluster_of[tour[y]]] = y


@njit(cache=True)
def two_opt_move(
    c: int,
    tour: np.ndarray,
    pos: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    near: np.ndarray,
    changed: np.ndarray,
) -> float:
    """The first improving 2-opt exchange between an arc at cluster ``c`` and an arc at one of
    its near clusters (symmetric costs only); applies it and returns the gain, or 0."""
    m = tour.shape[0]
    if m < 4:
        return 0.0
    i = pos[c]
    a, ap, an = tour[i], tour[(i - 1) % m], tour[(i + 1) % m]
    for t in range(near.shape[1]):
        j = pos[near[c, t]]
        if j == (i + 1) % m or j == (i - 1) % m:
            continue
        b, bp, bn = tour[j], tour[(j - 1) % m], tour[(j + 1) % m]
        # (a, an), (b, bn) -> (a, b), (an, bn): reverse an..b
        delta = costs[a, b] + costs[an, bn] - costs[a, an] - costs[b, bn]
        if delta < -IMPROVEMENT_EPS:
            _reverse_path(tour, pos, cluster_of, (i + 1) % m, j)
            _mark(changed, cluster_of, a, an, b, bn)
            return -delta
        # (ap, a), (bp, b) -> (ap, bp), (a, b): reverse a..bp
        delta = costs[ap, bp] + costs[a, b] - costs[ap, a] - costs[bp, b]
        if delta < -IMPROVEMENT_EPS:
            _reverse_path(tour, pos, cluster_of, i, (j - 1) % m)
            _mark(changed, cluster_of, ap, a, bp, b)
            return -delta
    return 0.0


@njit(cache=True)
def _move_segment(tour: np.ndarray, i: int, seg_len: int, k: int, reverse: bool, buf: np.ndarray) -> None:
    """Move the stretch of ``seg_len`` entries starting at position ``i`` (cyclic) between
    positions ``k`` and ``k + 1`` (k outside the stretch), reversed if ``reverse``."""
    m = tour.shape[0]
    w = 0
    p = (i + seg_len) % m  # the entries after the stretch, up to and including k
    while True:
        buf[w] = tour[p]
        w += 1
        if p == k:
            break
        p = (p + 1) % m
    for s in range(seg_len):
        q = i + (seg_len - 1 - s if reverse else s)
        buf[w] = tour[q % m]
        w += 1
    p = (k + 1) % m  # the rest, up to the entry before the stretch
    while w < m:
        buf[w] = tour[p]
        w += 1
        p = (p + 1) % m
    tour[:] = buf


@njit(cache=True)
def _segment_insertion(
    i0: int,
    seg_len: int,
    tour: np.ndarray,
    pos: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    near: np.ndarray,
    symmetric: bool,
    changed: np.ndarray,
    buf: np.ndarray,
) -> float:
    """Move the stretch at positions i0..i0+seg_len-1 to the first improving arc next to a
    near cluster of one of its ends; returns the gain, or 0."""
    m = tour.shape[0]
    s0, s1 = tour[i0], tour[(i0 + seg_len - 1) % m]
    p, nx = tour[(i0 - 1) % m], tour[(i0 + seg_len) % m]
    gain = costs[p, s0] + costs[s1, nx] - costs[p, nx]
    if gain <= IMPROVEMENT_EPS:
        return 0.0
    for end in range(2):
        e = s0 if end == 0 else s1
        ce = cluster_of[e]
        for t in range(near.shape[1]):
            j = pos[near[ce, t]]
            # the arc k -> k+1 leaving the near cluster, then the arc entering it
            for side in range(2):
                k = j if side == 0 else (j - 1) % m
                if (k - i0 + 1) % m <= seg_len:  # an arc at or inside the stretch
                    continue
                x, y = tour[k], tour[(k + 1) % m]
                # forward: x -> s0 ... s1 -> y; reversed: x -> s1 ... s0 -> y
                forward = (end == 0) == (side == 0)
                if not forward and not symmetric:
                    continue
                if forward:
                    add = costs[x, s0] + costs[s1, y] - costs[x, y]
                else:
                    add = costs[x, s1] + costs[s0, y] - costs[x, y]
                if add < gain - IMPROVEMENT_EPS:
                    _move_segment(tour, i0, seg_len, k, not forward, buf)
                    _set_positions(tour, pos, cluster_of)
                    _mark(changed, cluster_of, p, s0, s1, nx)
                    _mark(changed, cluster_of, x, y, x, y)
                    return gain - add
    return 0.0


@njit(cache=True)
def or_opt_move(
    c: int,
    tour: np.ndarray,
    pos: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    near: np.ndarray,
    symmetric: bool,
    changed: np.ndarray,
    buf: np.ndarray,
) -> float:
    """The first improving move of a stretch of 2..OR_OPT_MAX_LEN clusters that starts or
    ends at cluster ``c``; applies it and returns the gain, or 0."""
    m = tour.shape[0]
    i = pos[c]
    for seg_len in range(2, min(OR_OPT_MAX_LEN, m - 2) + 1):
        g = _segment_insertion(i, seg_len, tour, pos, costs, cluster_of, near, symmetric, changed, buf)
        if g > 0.0:
            return g
        g = _segment_insertion(
            (i - seg_len + 1) % m, seg_len, tour, pos, costs, cluster_of, near, symmetric, changed, buf
        )
        if g > 0.0:
            return g
    return 0.0


@njit(cache=True)
def _best_between(
    p: int, nx: int, cluster: int, costs: np.ndarray, ptr: np.ndarray, verts: np.ndarray
) -> tuple[int, float]:
    """The vertex of ``cluster`` cheapest to visit between ``p`` and ``nx``, and that cost."""
    bv = -1
    bd = np.inf
    for j in range(ptr[cluster], ptr[cluster + 1]):
        v = verts[j]
        d = costs[p, v] + costs[v, nx]
        if d < bd:
            bd = d
            bv = v
    return bv, bd


@njit(cache=True)
def _best_pair(
    p: int, nx: int, first: int, second: int, costs: np.ndarray, ptr: np.ndarray, verts: np.ndarray
) -> tuple[int, int, float]:
    """The cheapest path p -> u -> v -> nx with u in cluster ``first``, v in ``second``."""
    bu = -1
    bv = -1
    bd = np.inf
    for ju in range(ptr[first], ptr[first + 1]):
        u = verts[ju]
        du = costs[p, u]
        for jv in range(ptr[second], ptr[second + 1]):
            v = verts[jv]
            d = du + costs[u, v] + costs[v, nx]
            if d < bd:
                bd = d
                bu = u
                bv = v
    return bu, bv, bd


@njit(cache=True)
def swap_move(
    c: int,
    tour: np.ndarray,
    pos: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    near: np.ndarray,
    changed: np.ndarray,
) -> float:
    """The first improving exchange of cluster ``c`` with a near cluster, each with its best
    vertex for its new neighbours; applies it and returns the gain, or 0."""
    m = tour.shape[0]
    if m < 3:
        return 0.0
    for t in range(near.shape[1]):
        i, j = pos[c], pos[near[c, t]]
        if j == (i + 1) % m or i == (j + 1) % m:
            f = i if j == (i + 1) % m else j  # p -> f -> s -> nx becomes p -> s' -> f' -> nx
            s = (f + 1) % m
            p, a, b, nx = tour[(f - 1) % m], tour[f], tour[s], tour[(s + 1) % m]
            old = costs[p, a] + costs[a, b] + costs[b, nx]
            nb, na, new = _best_pair(p, nx, cluster_of[b], cluster_of[a], costs, ptr, verts)
            if new < old - IMPROVEMENT_EPS:
                tour[f], tour[s] = nb, na
                pos[cluster_of[nb]], pos[cluster_of[na]] = f, s
                _mark(changed, cluster_of, p, nb, na, nx)
                return old - new
            continue
        pa, a, na = tour[(i - 1) % m], tour[i], tour[(i + 1) % m]
        pb, b, nb = tour[(j - 1) % m], tour[j], tour[(j + 1) % m]
        old = costs[pa, a] + costs[a, na] + costs[pb, b] + costs[b, nb]
        vb, db = _best_between(pa, na, cluster_of[b], costs, ptr, verts)
        if db >= old:
            continue
        va, da = _best_between(pb, nb, cluster_of[a], costs, ptr, verts)
        if db + da < old - IMPROVEMENT_EPS:
            tour[i], tour[j] = vb, va
            pos[cluster_of[vb]], pos[cluster_of[va]] = i, j
            _mark(changed, cluster_of, pa, vb, na, na)
            _mark(changed, cluster_of, pb, va, nb, nb)
            return old - db - da
    return 0.0


@njit(cache=True)
def insertion_move(
    c: int,
    tour: np.ndarray,
    pos: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    near: np.ndarray,
    changed: np.ndarray,
) -> float:
    """Take cluster ``c`` out and put its best vertex at the best arc next to one of its near
    clusters, or back in its own place; applies it if that improves and returns the gain."""
    m = tour.shape[0]
    if m < 3:
        return 0.0
    i = pos[c]
    a, ap, an = tour[i], tour[(i - 1) % m], tour[(i + 1) % m]
    saving = costs[ap, a] + costs[a, an] - costs[ap, an]
    best_v, best_k, best_add = -1, -1, np.inf
    for t in range(-1, 2 * near.shape[1]):
        if t < 0:
            k = (i - 1) % m  # its own place, between ap and an
            x, y = ap, an
        else:
            j = pos[near[c, t // 2]]
            k = j if t % 2 == 0 else (j - 1) % m
            if k == i or k == (i - 1) % m:
                continue
            x, y = tour[k], tour[(k + 1) % m]
        for jv in range(ptr[c], ptr[c + 1]):
            v = verts[jv]
            add = costs[x, v] + costs[v, y] - costs[x, y]
            if add < best_add:
                best_v, best_k, best_add = v, k, add
    if best_add >= saving - IMPROVEMENT_EPS:
        return 0.0
    x, y = tour[best_k], tour[(best_k + 1) % m]
    if best_k == (i - 1) % m:
        tour[i] = best_v
    else:  # shift the entries between i and best_k
        if best_k > i:
            for q in range(i, best_k):
                tour[q] = tour[q + 1]
            tour[best_k] = best_v
        else:
            for q in range(i, best_k + 1, -1):
                tour[q] = tour[q - 1]
            tour[best_k + 1] = best_v
        _set_positions(tour, pos, cluster_of)
    _mark(changed, cluster_of, ap, an, x, y)
    changed[c] = True
    return saving - best_add


@njit(cache=True)
def neighbour_search(
    tour: np.ndarray,
    pos: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    near: np.ndarray,
    symmetric: bool,
    dirty: np.ndarray,
    deadline: float = math.inf,
) -> float:
    """Apply the neighbour-list moves at dirty clusters until none is dirty (or the deadline
    passes); a cluster whose moves all fail is cleaned.  After a move, the clusters at the
    arcs it changed and those that have one of them as a near cluster are dirty again.
    Returns the total gain."""
    m = tour.shape[0]
    buf = np.empty(m, dtype=np.int64)
    changed = np.zeros(m, dtype=np.bool_)
    rev_ptr, rev = reverse_near(near)
    total = 0.0
    busy = True
    examined = 0
    while busy:
        busy = False
        for c in range(m):
            if not dirty[c]:
                continue
            busy = True
            examined += 1
            if examined % CLOCK_EVERY == 0 and _past(deadline):
                return total
            dirty[c] = False
            g = 0.0
            if symmetric:
                g = two_opt_move(c, tour, pos, costs, cluster_of, near, changed)
            if g == 0.0:
                g = or_opt_move(c, tour, pos, costs, cluster_of, near, symmetric, changed, buf)
            if g == 0.0:
                g = swap_move(c, tour, pos, costs, cluster_of, ptr, verts, near, changed)
            if g == 0.0:
                g = insertion_move(c, tour, pos, costs, cluster_of, ptr, verts, near, changed)
            if g == 0.0:
                continue
            total += g
            for x in range(m):
                if changed[x]:
                    changed[x] = False
                    dirty[x] = True
                    for r in range(rev_ptr[x], rev_ptr[x + 1]):
                        dirty[rev[r]] = True
    return total


@njit(cache=True)
def improve(
    tour: np.ndarray,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    near: np.ndarray,
    symmetric: bool,
    deadline: float = math.inf,
    slowest=None,
) -> float:
    """Improve ``tour`` in place until no move improves it, or until ``deadline``; returns
    its cost.

    The neighbour-list moves run to exhaustion, then cluster optimisation, then the full
    cluster insertion (``move_opt``); whenever one of these exact kernels improves, every
    cluster is examined again.  ``move_opt`` cannot be interrupted (up to 14 ms at 1,000
    vertices): ``slowest[0]``, when given, holds the longest one of this solve so far, and
    none starts that would end past the deadline by that reckoning."""
    m = tour.shape[0]
    cost = tour_length(tour, m, costs)
    pos = np.empty(m, dtype=np.int64)
    dirty = np.ones(m, dtype=np.bool_)
    while True:
        if _past(deadline):
            return tour_length(tour, m, costs)
        if m >= 3:
            _set_positions(tour, pos, cluster_of)
            neighbour_search(tour, pos, costs, cluster_of, ptr, verts, near, symmetric, dirty, deadline)
            cost = tour_length(tour, m, costs)
            if _past(deadline):
                return cost
        best, c = cluster_optimise(cluster_of[tour], costs, ptr, verts)
        if c < cost - IMPROVEMENT_EPS:
            tour[:] = best
            cost = c
            dirty[:] = True
            continue
        if m < 3:
            return cost
        started = _clock(deadline)
        if slowest is not None and deadline != math.inf and started + slowest[0] >= deadline:
            return cost
        gain = move_opt(tour, m, costs, cluster_of, ptr, verts)
        if slowest is not None:
            slowest[0] = max(slowest[0], _clock(deadline) - started)
        if gain > IMPROVEMENT_EPS:
            cost = tour_length(tour, m, costs)
            dirty[:] = True
            continue
        return cost
