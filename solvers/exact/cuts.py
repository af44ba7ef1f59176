"""Separation: which valid inequalities does an LP or MIP point (x, y) violate?

Most cuts are generalized subtour elimination constraints (GSECs) for a vertex set S and a set
A = (C_a \\ S) | (C_b & S) of two clusters a != b:

    x(delta(S)) + 2 y(A) >= 2                      ("crossing" form), or, using
    x(E(U)) - y(U) - y(A) <= -1, U = S or V \\ S   ("inside" form, from x(delta(U)) = 2 y(U) - 2 x(E(U))).

Each cut is written in whichever form has fewer non-zeros over the current columns.  The GSEC
of S = {v} | C_B with a = B, x(v : C_B) <= y_v (a visited vertex has one edge at most to
another cluster), is checked directly because it is cheap and often the most violated one.

The others are blossoms of the cluster graph (:mod:`.blossoms`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from solvers.exact.blossoms import Blossom, cluster_load, violated_blossoms
from solvers.exact.clock import MARGIN, Clock
from solvers.exact.maxflow import SCALE, SUPPORT_EPS, PairScan


@dataclass
class Cut:
    """A row ``lower <= sum value * var <= upper`` in the full index space.

    ``vertex_set`` says which edges the row holds, so that edges added as columns later join
    it with coefficient 1: those crossing the set (``crossing``) or those inside it, and, for
    a row of the inside form, those inside any of the ``more_sets`` (a blossom's teeth, none of
    whose edges lie inside another of its sets).  ``key`` identifies the cut (to avoid adding
    it twice).
    """

    index: np.ndarray
    value: np.ndarray
    lower: float
    upper: float
    vertex_set: np.ndarray
    crossing: bool = False
    key: bytes = b""
    more_sets: tuple[np.ndarray, ...] = ()


@dataclass
class Rows:
    """A batch of rows ``lower <= sum values * cols <= upper`` in CSR form."""

    lower: np.ndarray
    upper: np.ndarray
    starts: np.ndarray
    index: np.ndarray
    value: np.ndarray

    @property
    def count(self) -> int:
        return int(self.lower.shape[0])

    @staticmethod
    def stack(cuts: list[Cut]) -> Rows:
        lengths = np.array([c.index.size for c in cuts], dtype=np.int64)
        starts = np.zeros(len(cuts), dtype=np.int32)
        if len(cuts) > 1:
            starts[1:] = np.cumsum(lengths)[:-1]
        index = np.concatenate([c.index for c in cuts]).astype(np.int64) if cuts else np.zeros(0, np.int64)
        value = np.concatenate([c.value for c in cuts]).astype(np.float64) if cuts else np.zeros(0)
        return Rows(
            np.array([c.lower for c in cuts], dtype=np.float64),
            np.array([c.upper for c in cuts], dtype=np.float64),
            starts,
            index,
            value,
        )


class Separator:
    """Finds violated GSECs for points of the model over edges (eu, ev) and n vertices.

    Points and rows use the full index space: x_e is entry e (0 <= e < len(eu)), y_v is entry
    len(eu) + v.  ``alive`` marks the edges that are model columns and not fixed to zero; rows
    hold only those (fixed edges are zero in every tour that can still beat the incumbent).
    """

    def __init__(self, cluster_of: np.ndarray, costs: np.ndarray, eu: np.ndarray, ev: np.ndarray):
        self.cluster_of = cluster_of
        self.costs = costs
        self.eu = eu
        self.ev = ev
        self.n = cluster_of.shape[0]
        self.m = int(cluster_of.max()) + 1
        self.n_edges = eu.shape[0]
        self.alive = np.zeros(self.n_edges, dtype=bool)
        self.in_model: set[bytes] = set()

    @property
    def alive(self) -> np.ndarray:
        return self._alive

    @alive.setter
    def alive(self, mask: np.ndarray) -> None:
        self._alive = mask
        self._alive_index: np.ndarray | None = None

    @property
    def alive_index(self) -> np.ndarray:
        """np.flatnonzero(alive), kept until ``alive`` is set again: every cut row needs it,
        and over the n^2 / 2 edges of n = 1,000 each scan costs about a millisecond."""
        if self._alive_index is None:
            self._alive_index = np.flatnonzero(self._alive)
        return self._alive_index

    # --- building rows ---------------------------------------------------------------------
    def gsec(self, in_s: np.ndarray, in_a: np.ndarray) -> Cut:
        """The GSEC of (S, A) in its sparser form."""
        key = np.packbits(in_s).tobytes() + np.packbits(in_a).tobytes()
        alive = self.alive_index
        su, sv = in_s[self.eu[alive]], in_s[self.ev[alive]]
        crossing = alive[su != sv]
        inside_s, inside_t = alive[su & sv], alive[~su & ~sv]
        n_a = int(in_a.sum())
        nnz_inside_s = inside_s.size + int(in_s.sum()) + n_a
        nnz_inside_t = inside_t.size + self.n - int(in_s.sum()) + n_a
        if crossing.size + n_a <= min(nnz_inside_s, nnz_inside_t):
            a = np.flatnonzero(in_a)
            return Cut(
                np.concatenate([crossing, self.n_edges + a]),
                np.concatenate([np.ones(crossing.size), np.full(a.size, 2.0)]),
                2.0,
                np.inf,
                in_s,
                True,
                key,
            )
        if nnz_inside_s <= nnz_inside_t:
            in_u, edges = in_s, inside_s
        else:
            in_u, edges = ~in_s, inside_t
        ycoef = -(in_u.astype(np.float64) + in_a.astype(np.float64))
        verts = np.flatnonzero(ycoef)
        return Cut(
            np.concatenate([edges, self.n_edges + verts]),
            np.concatenate([np.ones(edges.size), ycoef[verts]]),
            -np.inf,
            -1.0,
            in_u,
            False,
            key,
        )

    def lhs(
        self, x: np.ndarray, y: np.ndarray, in_s: np.ndarray, in_a: np.ndarray, nonzero: np.ndarray | None = None
    ) -> float:
        """x(delta(S)) + 2 y(A) at the point (x, y); ``nonzero``: the alive edges with
        x_e != 0, if known."""
        if nonzero is None:
            nonzero = np.flatnonzero((x != 0) & self.alive)
        crossing = in_s[self.eu[nonzero]] != in_s[self.ev[nonzero]]
        return float(x[nonzero[crossing]].sum() + 2.0 * y[in_a].sum())

    # --- separation ------------------------------------------------------------------------
    def vertex_cluster(self, x: np.ndarray, y: np.ndarray, min_violation: float) -> list[Cut]:
        """Rows x(v : C_B) - y_v <= 0 (a visited vertex has at most one edge to another
        cluster) violated by more than ``min_violation``.  It is the GSEC of S = {v} | C_B
        with a = B, and dominates x_vw <= y_v for w in C_B."""
        support = np.flatnonzero((x > SUPPORT_EPS) & self.alive)
        u, v = self.eu[support], self.ev[support]
        load = np.zeros((self.n, self.m))
        np.add.at(load, (u, self.cluster_of[v]), x[support])
        np.add.at(load, (v, self.cluster_of[u]), x[support])
        cuts = []
        # the alive edges once, not once per cut: over the n^2 / 2 edges of a 1,000-vertex
        # instance that alone took 0.16-0.2 s a round
        alive = self.alive_index
        au, av = self.eu[alive], self.ev[alive]
        for w, b in zip(*np.nonzero(load - y[:, None] > min_violation)):
            key = b"vc%d:%d" % (w, b)
            if key in self.in_model:
                continue
            in_u = self.cluster_of == b
            in_u[w] = True
            edges = alive[in_u[au] & in_u[av]]
            cuts.append(
                Cut(
                    np.concatenate([edges, [self.n_edges + w]]),
                    np.concatenate([np.ones(edges.size), [-1.0]]),
                    -np.inf,
                    0.0,
                    in_u,
                    False,
                    key,
                )
            )
        return cuts

    def pairwise(
        self, x: np.ndarray, y: np.ndarray, min_violation: float, limit: int | None = None, clock: Clock | None = None
    ) -> list[Cut]:
        """GSECs from a minimum cut for every cluster pair, violated by > ``min_violation``;
        the ``limit`` most violated.  With a ``clock`` the max-flows run in batches and
        :class:`~solvers.exact.clock.OutOfTime` ends them (m = 200 clusters: 20,000 pairs,
        0.07-0.2 s of flows a round on 200dsj1000 and 217vm1084)."""
        clock = clock or Clock(None)
        began = time.perf_counter()
        support_v = np.flatnonzero(y > SUPPORT_EPS)
        k = support_v.shape[0]
        local = np.full(self.n, -1, dtype=np.int64)
        local[support_v] = np.arange(k)
        support_e = np.flatnonzero((x > SUPPORT_EPS) & self.alive)
        su, sv = local[self.eu[support_e]], local[self.ev[support_e]]
        keep = (su >= 0) & (sv >= 0)
        su, sv, support_e = su[keep], sv[keep], support_e[keep]
        ecap = np.rint(x[support_e] * SCALE).astype(np.int64)
        ycap = np.rint(2.0 * y[support_v] * SCALE).astype(np.int64)
        clusters = self.cluster_of[support_v]
        cverts = np.argsort(clusters, kind="stable").astype(np.int64)
        cptr = np.zeros(self.m + 1, dtype=np.int64)
        cptr[1:] = np.cumsum(np.bincount(clusters, minlength=self.m))
        threshold = round((2.0 - min_violation) * SCALE)
        scan = PairScan(k, su, sv, ecap, ycap, cptr, cverts, threshold)
        if clock.limited:
            clock.record("support", self.n_edges, time.perf_counter() - began)
        clock.batches("flow", scan.step, lambda: scan.done)
        pa, pb, _, sides = scan.result()
        if pa.shape[0] == 0:
            return []
        # the rows of the cuts found: about 15 passes over the vertices each
        clock.check(
            clock.expect("cut-rows", pa.shape[0], 15.0 * MARGIN * self.n * pa.shape[0] * (clock.rate("support") or 0.0))
        )
        began = time.perf_counter()
        # vertices outside the support go to the side of their nearest support vertex, except
        # those of C_a (to S) and C_b (to the complement), which makes the cut strongest
        zero_v = np.flatnonzero(y <= SUPPORT_EPS)
        nearest = np.argmin(self.costs[np.ix_(zero_v, support_v)], axis=1) if zero_v.size else zero_v
        nonzero = np.flatnonzero((x != 0) & self.alive)
        found: dict[bytes, tuple[float, np.ndarray, np.ndarray]] = {}
        for a, b, side in zip(pa, pb, sides):
            in_s = np.zeros(self.n, dtype=bool)
            in_s[support_v[side]] = True
            in_s[zero_v] = side[nearest]
            ca, cb = self.cluster_of == a, self.cluster_of == b
            in_s[zero_v[ca[zero_v]]] = True
            in_s[zero_v[cb[zero_v]]] = False
            in_a = (ca & ~in_s) | (cb & in_s)
            key = np.packbits(in_s).tobytes() + np.packbits(in_a).tobytes()
            if key in found or key in self.in_model:
                continue
            violation = 2.0 - self.lhs(x, y, in_s, in_a, nonzero)
            if violation > min_violation:
                found[key] = (violation, in_s, in_a)
        best = sorted(found.values(), key=lambda f: -f[0])[:limit]
        rows = [self.gsec(in_s, in_a) for _, in_s, in_a in best]
        if clock.limited:
            clock.record("cut-rows", pa.shape[0], time.perf_counter() - began)
        return rows

    def cluster_blossoms(self, x: np.ndarray, min_violation: float) -> list[Cut]:
        """Rows of the blossoms of the cluster graph violated by more than ``min_violation``."""
        support = np.flatnonzero((x > SUPPORT_EPS) & self.alive)
        z = cluster_load(self.cluster_of, self.eu[support], self.ev[support], x[support])
        return [self.blossom_row(b) for b in violated_blossoms(z, min_violation) if b.key not in self.in_model]

    def blossom_row(self, blossom: Blossom) -> Cut:
        """x(E(U_H)) + sum_t x(E(U_t)) <= rhs over the alive edges, the teeth as ``more_sets``
        (each edge is inside one of the sets at most)."""
        alive = self.alive_index
        cu, cv = self.cluster_of[self.eu[alive]], self.cluster_of[self.ev[alive]]
        handle = blossom.handle
        inside = [alive[handle[cu] & handle[cv]]]
        teeth = []
        for a, b in blossom.teeth:
            inside.append(alive[((cu == a) & (cv == b)) | ((cu == b) & (cv == a))])
            teeth.append((self.cluster_of == a) | (self.cluster_of == b))
        index = np.concatenate(inside)
        in_u = handle[self.cluster_of]
        return Cut(index, np.ones(index.size), -np.inf, blossom.rhs, in_u, False, blossom.key, tuple(teeth))

    def components(self, x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
        """Vertex sets of the connected components of an integral point's edges."""
        chosen = np.flatnonzero(y > 0.5)
        parent = {int(v): int(v) for v in chosen}

        def find(v: int) -> int:
            while parent[v] != v:
                parent[v] = parent[parent[v]]
                v = parent[v]
            return v

        for e in np.flatnonzero(x > 0.5):
            ru, rv = find(int(self.eu[e])), find(int(self.ev[e]))
            if ru != rv:
                parent[ru] = rv
        groups: dict[int, list[int]] = {}
        for v in chosen:
            groups.setdefault(find(int(v)), []).append(int(v))
        return [np.array(g, dtype=np.int64) for g in groups.values()]

    def cluster_union(self, component: np.ndarray) -> Cut | None:
        """x(delta(S)) >= 2 for S = the union of the clusters a subtour visits."""
        in_s = np.isin(self.cluster_of, self.cluster_of[component])
        cut = self.gsec(in_s, np.zeros(self.n, dtype=bool))
        return None if cut.key in self.in_model else cut
