"""Max-flow separation of the generalized subtour elimination cuts (GSECs), compiled.

For clusters a != b and a vertex set S, every GTSP tour satisfies

    x(delta(S)) + 2 y(C_a \\ S) + 2 y(C_b & S) >= 2,

because a tour that visits C_a inside S and C_b outside S crosses delta(S) twice.  For a fixed
pair (a, b) the most violated S is a minimum s-t cut in the LP support graph (edge capacity
x_e) with an arc s -> i of capacity 2 y_i for i in C_a and j -> t of capacity 2 y_j for j in
C_b: the source side of the cut is S.  It dominates the cut with C_a contracted into the source
(Fischetti, Salazar-Gonzalez and Toth 1997): it reduces to x(delta(S)) >= 2 when C_a lies in S
and C_b outside.

With ``directed`` the support graph's edges are arcs u -> v of capacity x_uv (their reverse
arcs start empty) and the cut counts only the arcs leaving S: the minimum then gives the
directed GSEC x(delta+(S)) + y(C_a \\ S) + y(C_b & S) >= 1 when ``ycap`` holds y (not 2 y)
and the threshold is 1 scaled (:mod:`.directed_cuts`).  One orientation of each pair
suffices there: with in-degree = out-degree at every vertex, x(delta+(S)) = x(delta-(S)), so
the cut of (b, a) is that of (a, b) with S complemented.

Capacities are integers (the LP values scaled by :data:`SCALE` and rounded) so the flow is exact
in its own arithmetic; the caller re-checks every cut in floating point.  Python max-flow was
the bottleneck of an earlier HiGHS cut loop, and networkx with float capacities gave invalid
cuts, hence Dinic's algorithm in numba.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SCALE = 1 << 20
SUPPORT_EPS = 1e-7  # LP values at most this are 0: outside the support graph of every separation


@njit(cache=True)
def build_network(k: int, eu: np.ndarray, ev: np.ndarray, ecap: np.ndarray, directed: bool):
    """Residual network on support vertices 0..k-1, source k, sink k+1.

    Each undirected edge (eu[i], ev[i]) becomes two opposite arcs of capacity ecap[i] that are
    each other's reverse; with ``directed`` the arc eu[i] -> ev[i] has capacity ecap[i] and its
    reverse none.  Every vertex v also gets an arc s -> v (index src_arc[v]) and
    v -> t (index snk_arc[v]), both of zero base capacity, set per cluster pair.
    Returns (ptr, head, rev, base_cap, src_arc, snk_arc) with arcs grouped by tail (CSR).
    """
    n_nodes = k + 2
    s = k
    t = k + 1
    n_edges = eu.shape[0]
    deg = np.zeros(n_nodes + 1, dtype=np.int64)
    for i in range(n_edges):
        deg[eu[i] + 1] += 1
        deg[ev[i] + 1] += 1
    for v in range(k):
        deg[v + 1] += 2  # v -> s (reverse of s -> v) and v -> t
    deg[s + 1] += k
    deg[t + 1] += k
    ptr = np.cumsum(deg)
    fill = ptr[:-1].copy()
    n_arcs = ptr[-1]
    head = np.empty(n_arcs, dtype=np.int64)
    rev = np.empty(n_arcs, dtype=np.int64)
    cap = np.zeros(n_arcs, dtype=np.int64)
    src_arc = np.empty(k, dtype=np.int64)
    snk_arc = np.empty(k, dtype=np.int64)
    for i in range(n_edges):
        u = eu[i]
        v = ev[i]
        a = fill[u]
        fill[u] += 1
        b = fill[v]
        fill[v] += 1
        head[a] = v
        head[b] = u
        rev[a] = b
        rev[b] = a
        cap[a] = ecap[i]
        cap[b] = 0 if directed else ecap[i]
    for v in range(k):
        a = fill[s]
        fill[s] += 1
        b = fill[v]
        fill[v] += 1
        head[a] = v
        head[b] = s
        rev[a] = b
        rev[b] = a
        src_arc[v] = a
        a = fill[v]
        fill[v] += 1
        b = fill[t]
        fill[t] += 1
        head[a] = t
        head[b] = v
        rev[a] = b
        rev[b] = a
        snk_arc[v] = a
    return ptr, head, rev, cap, src_arc, snk_arc


@njit(cache=True)
def _bfs(ptr, head, cap, s, t, level, queue) -> bool:
    """Levels of the residual graph from s; True if t is reachable."""
    level[:] = -1
    level[s] = 0
    qh = 0
    qt = 1
    queue[0] = s
    while qh < qt:
        u = queue[qh]
        qh += 1
        for a in range(ptr[u], ptr[u + 1]):
            v = head[a]
            if cap[a] > 0 and level[v] < 0:
                level[v] = level[u] + 1
                queue[qt] = v
                qt += 1
    return level[t] >= 0


@njit(cache=True)
def max_flow(ptr, head, rev, cap, s, t, limit, level, queue, it, path) -> int:
    """Dinic's max-flow on residual capacities ``cap`` (modified in place), stopped once the
    flow reaches ``limit``.  Afterwards, if the flow is below ``limit``, ``level[v] >= 0``
    marks exactly the source side of a minimum cut."""
    flow = 0
    # the loop ends with flow >= limit or with the last BFS's levels marking the source side
    while flow < limit and _bfs(ptr, head, cap, s, t, level, queue):
        for u in range(ptr.shape[0] - 1):
            it[u] = ptr[u]
        depth = 0
        u = s
        while flow < limit:
            if u == t:
                b = limit - flow
                for d in range(depth):
                    if cap[path[d]] < b:
                        b = cap[path[d]]
                for d in range(depth):
                    a = path[d]
                    cap[a] -= b
                    cap[rev[a]] += b
                flow += b
                depth = 0
                u = s
                continue
            advanced = False
            while it[u] < ptr[u + 1]:
                a = it[u]
                v = head[a]
                if cap[a] > 0 and level[v] == level[u] + 1:
                    path[depth] = a
                    depth += 1
                    u = v
                    advanced = True
                    break
                it[u] += 1
            if not advanced:
                if u == s:
                    break
                level[u] = -2  # dead end for this phase
                depth -= 1
                u = head[rev[path[depth]]]
                it[u] += 1
    return flow


@njit(cache=True)
def _prepare_pairs(
    k: int,
    eu: np.ndarray,
    ev: np.ndarray,
    ecap: np.ndarray,
    ycap: np.ndarray,
    cptr: np.ndarray,
    cverts: np.ndarray,
    directed: bool,
):
    """The network and output buffers of a pair scan (see :func:`separate_cluster_pairs`).
    Output rows are initialised when a cut is found: zeroing m(m - 1)/2 rows of k + m
    entries up front (50 MB at m = 200, k = 1,000) cost more than the flows."""
    ptr, head, rev, base, src_arc, snk_arc = build_network(k, eu, ev, ecap, directed)
    m = cptr.shape[0] - 1
    cluster_mass = np.zeros(m, dtype=np.int64)
    vertex_cluster = np.empty(k, dtype=np.int64)
    for c in range(m):
        for j in range(cptr[c], cptr[c + 1]):
            cluster_mass[c] += ycap[cverts[j]]
            vertex_cluster[cverts[j]] = c
    max_cuts = m * (m - 1) // 2
    pa = np.empty(max_cuts, dtype=np.int64)
    pb = np.empty(max_cuts, dtype=np.int64)
    val = np.empty(max_cuts, dtype=np.int64)
    sides = np.empty((max_cuts, k), dtype=np.bool_)
    crossing = np.empty(max_cuts, dtype=np.int64)  # x(delta(S)) of each cut found
    inside = np.empty((max_cuts, m), dtype=np.int64)  # 2 y(C_c & S) of each cut found
    return (ptr, head, rev, base, src_arc, snk_arc, cluster_mass, vertex_cluster, pa, pb, val, sides, crossing, inside)


@njit(cache=True)
def _scan_pairs(
    state,
    k: int,
    eu: np.ndarray,
    ev: np.ndarray,
    ecap: np.ndarray,
    ycap: np.ndarray,
    cptr: np.ndarray,
    cverts: np.ndarray,
    threshold: int,
    directed: bool,
    a0: int,
    b0: int,
    found: int,
    max_flows: int,
):
    """Scan the pairs (a, b) from (a0, b0) on, in the order a < b, until ``max_flows``
    max-flows have run or every pair is done.  Returns (found, next a, next b, flows run);
    next a = m when the scan is complete."""
    (ptr, head, rev, base, src_arc, snk_arc, cluster_mass, vertex_cluster, pa, pb, val, sides, crossing, inside) = state
    n_nodes = k + 2
    s = k
    t = k + 1
    m = cptr.shape[0] - 1
    level = np.empty(n_nodes, dtype=np.int64)
    queue = np.empty(n_nodes, dtype=np.int64)
    it = np.empty(n_nodes, dtype=np.int64)
    path = np.empty(n_nodes, dtype=np.int64)
    cap = np.empty_like(base)
    flows = 0
    a = a0
    b = b0
    while a < m:
        if b >= m:
            a += 1
            b = a + 1
            continue
        if flows >= max_flows:
            return found, a, b, flows
        covered = False
        for f in range(found):
            if (crossing[f] + cluster_mass[a] - inside[f, a] + inside[f, b]) < threshold:
                covered = True
                break
        if not covered:
            cap[:] = base
            for j in range(cptr[a], cptr[a + 1]):
                v = cverts[j]
                cap[src_arc[v]] = ycap[v]
            for j in range(cptr[b], cptr[b + 1]):
                v = cverts[j]
                cap[snk_arc[v]] = ycap[v]
            flow = max_flow(ptr, head, rev, cap, s, t, threshold, level, queue, it, path)
            flows += 1
            if flow < threshold:
                pa[found] = a
                pb[found] = b
                val[found] = flow
                cross = 0
                for i in range(eu.shape[0]):
                    tail_in, head_in = level[eu[i]] >= 0, level[ev[i]] >= 0
                    if (tail_in and not head_in) or (not directed and head_in and not tail_in):
                        cross += ecap[i]
                crossing[found] = cross
                inside[found, :] = 0
                for v in range(k):
                    inside_v = level[v] >= 0
                    sides[found, v] = inside_v
                    if inside_v:
                        inside[found, vertex_cluster[v]] += ycap[v]
                found += 1
        b += 1
    return found, m, m, flows


@njit(cache=True)
def separate_cluster_pairs(
    k: int,
    eu: np.ndarray,
    ev: np.ndarray,
    ecap: np.ndarray,
    ycap: np.ndarray,
    cptr: np.ndarray,
    cverts: np.ndarray,
    threshold: int,
    directed: bool = False,
):
    """Minimum GSEC cut for the cluster pairs (a < b) of the support graph.

    ``cptr, cverts``: support vertices of each cluster (CSR over 0..k-1); ``ycap[v]`` is
    2 y_v scaled.  A pair that a cut found earlier in the call already violates (below
    ``threshold`` for that pair) is skipped: with m clusters there are m(m-1)/2 pairs but far
    fewer distinct cuts, and the flows were the cost.  Returns (pair_a, pair_b, cut_value,
    source_side) for the pairs whose minimum cut is below ``threshold``; source_side[i] is a
    bool mask over the k vertices.  ``directed``: arcs, not edges (see the module docstring).
    :class:`PairScan` runs the same scan in batches.
    """
    state = _prepare_pairs(k, eu, ev, ecap, ycap, cptr, cverts, directed)
    found, _, _, _ = _scan_pairs(
        state, k, eu, ev, ecap, ycap, cptr, cverts, threshold, directed, 0, 1, 0, np.iinfo(np.int64).max
    )
    pa, pb, val, sides = state[8], state[9], state[10], state[11]
    return pa[:found], pb[:found], val[:found], sides[:found]


class PairScan:
    """:func:`separate_cluster_pairs` in batches of max-flows, so that a caller with a
    deadline can stop between two batches (the cuts found so far stay valid)."""

    def __init__(
        self,
        k: int,
        eu: np.ndarray,
        ev: np.ndarray,
        ecap: np.ndarray,
        ycap: np.ndarray,
        cptr: np.ndarray,
        cverts: np.ndarray,
        threshold: int,
        directed: bool = False,
    ):
        self.args = (k, eu, ev, ecap, ycap, cptr, cverts, threshold, directed)
        self.state = _prepare_pairs(k, eu, ev, ecap, ycap, cptr, cverts, directed)
        self.m = cptr.shape[0] - 1
        self.a, self.b, self.found = 0, 1, 0

    @property
    def done(self) -> bool:
        return self.a >= self.m

    def step(self, max_flows: int) -> int:
        """Run up to ``max_flows`` more max-flows; returns how many ran."""
        self.found, self.a, self.b, flows = _scan_pairs(self.state, *self.args, self.a, self.b, self.found, max_flows)
        return int(flows)

    def result(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        pa, pb, val, sides = self.state[8], self.state[9], self.state[10], self.state[11]
        f = self.found
        return pa[:f], pb[:f], val[:f], sides[:f]
