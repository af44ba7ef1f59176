"""Separation for the directed formulation (:mod:`.directed_model`): which generalized
subtour elimination cuts does a point (x, y) violate?

For a vertex set S and clusters a != b, every tour satisfies the y-lifted directed GSEC

    x(delta+(S)) + y(C_a \\ S) + y(C_b & S) >= 1,

since a tour whose C_a vertex is in S and whose C_b vertex is not leaves S at least once.
With out-degree = y_v, x(delta+(S)) = y(S) - x(A(S)) (A(S): the arcs inside S), so the same
cut reads x(A(S)) - y(S) - y(A) <= -1 with A = (C_a \\ S) | (C_b & S), and, because
x(delta+(S)) = x(delta-(S)) = x(delta+(V \\ S)), also with V \\ S for S; each cut is written
in whichever of the three forms has the fewest non-zeros.  The most violated S of a pair is a
minimum cut of the support graph (:mod:`.maxflow`, directed).  Also checked directly: a
visited vertex v has at most one arc to and from another cluster B together,
x(v -> C_B) + x(C_B -> v) <= y_v (m >= 3), which forbids the 2-cycles through v.  And the
blossoms of the cluster graph (:mod:`.blossoms`), with z_ab the arcs both ways.
"""

from __future__ import annotations

import time

import numpy as np

from solvers.exact.blossoms import cluster_load, violated_blossoms
from solvers.exact.clock import Clock
from solvers.exact.directed_model import ArcCut, ArcModel
from solvers.exact.maxflow import SCALE, SUPPORT_EPS, PairScan


class ArcSeparator:
    """Finds violated cuts for points of an :class:`ArcModel` (full index space)."""

    def __init__(self, model: ArcModel, cluster_of: np.ndarray, costs: np.ndarray):
        self.model = model
        self.cluster_of = cluster_of
        self.costs = costs
        self.tail, self.head = model.tail, model.head
        self.n, self.m, self.n_arcs = model.n, model.m, model.n_arcs

    def gsec(self, in_s: np.ndarray, in_a: np.ndarray, key: bytes) -> ArcCut:
        """The GSEC of (S, A) in its sparsest form."""
        st, sh = in_s[self.tail], in_s[self.head]
        ya = self.n_arcs + np.flatnonzero(in_a)
        leaving = np.flatnonzero(st & ~sh)
        forms = [
            (leaving.size, None),
            (int((st & sh).sum()) + int(in_s.sum()), in_s),
            (int((~st & ~sh).sum()) + self.n - int(in_s.sum()), ~in_s),
        ]
        _, inside = min(forms, key=lambda f: f[0])
        if inside is None:
            return ArcCut(np.concatenate([leaving, ya]), np.ones(leaving.size + ya.size), 1.0, np.inf, key)
        arcs = np.flatnonzero(inside[self.tail] & inside[self.head])
        ys = np.flatnonzero(inside | in_a)
        coef = -(inside[ys].astype(np.float64) + in_a[ys].astype(np.float64))
        return ArcCut(
            np.concatenate([arcs, self.n_arcs + ys]), np.concatenate([np.ones(arcs.size), coef]), -np.inf, -1.0, key
        )

    def lhs(self, x: np.ndarray, y: np.ndarray, in_s: np.ndarray, in_a: np.ndarray) -> float:
        """x(delta+(S)) + y(A) at the point (x, y)."""
        return float(x[in_s[self.tail] & ~in_s[self.head]].sum() + y[in_a].sum())

    def vertex_cluster(self, x: np.ndarray, y: np.ndarray, min_violation: float) -> list[ArcCut]:
        """Rows x(v -> C_B) + x(C_B -> v) - y_v <= 0 violated by more than ``min_violation``."""
        support = np.flatnonzero(x > SUPPORT_EPS)
        u, v = self.tail[support], self.head[support]
        load = np.zeros((self.n, self.m))
        np.add.at(load, (u, self.cluster_of[v]), x[support])
        np.add.at(load, (v, self.cluster_of[u]), x[support])
        cuts = []
        for w, b in zip(*np.nonzero(load - y[:, None] > min_violation)):
            key = b"vc%d:%d" % (w, b)
            if key in self.model.keys:
                continue
            in_b = self.cluster_of == b
            arcs = np.flatnonzero(((self.tail == w) & in_b[self.head]) | ((self.head == w) & in_b[self.tail]))
            cuts.append(
                ArcCut(
                    np.concatenate([arcs, [self.n_arcs + w]]),
                    np.concatenate([np.ones(arcs.size), [-1.0]]),
                    -np.inf,
                    0.0,
                    key,
                )
            )
        return cuts

    def pairwise(
        self, x: np.ndarray, y: np.ndarray, min_violation: float, limit: int | None = None, clock: Clock | None = None
    ) -> list[ArcCut]:
        """GSECs from a minimum cut for every cluster pair, violated by > ``min_violation``;
        the ``limit`` most violated.  With a ``clock`` the max-flows run in batches and
        :class:`~solvers.exact.clock.OutOfTime` ends them."""
        clock = clock or Clock(None)
        support_v = np.flatnonzero(y > SUPPORT_EPS)
        local = np.full(self.n, -1, dtype=np.int64)
        local[support_v] = np.arange(support_v.size)
        support = np.flatnonzero(x > SUPPORT_EPS)
        su, sv = local[self.tail[support]], local[self.head[support]]
        keep = (su >= 0) & (sv >= 0)
        su, sv, support = su[keep], sv[keep], support[keep]
        clusters = self.cluster_of[support_v]
        cverts = np.argsort(clusters, kind="stable").astype(np.int64)
        cptr = np.zeros(self.m + 1, dtype=np.int64)
        cptr[1:] = np.cumsum(np.bincount(clusters, minlength=self.m))
        scan = PairScan(
            support_v.size,
            su,
            sv,
            np.rint(x[support] * SCALE).astype(np.int64),
            np.rint(y[support_v] * SCALE).astype(np.int64),
            cptr,
            cverts,
            round((1.0 - min_violation) * SCALE),
            directed=True,
        )
        clock.batches("flow", scan.step, lambda: scan.done)
        pa, pb, _, sides = scan.result()
        began = time.perf_counter()
        # vertices outside the support go to the side of their nearest support vertex, except
        # those of C_a (to S) and C_b (to the complement), which makes the cut strongest
        zero_v = np.flatnonzero(y <= SUPPORT_EPS)
        nearest = (
            np.argmin(self.costs[np.ix_(zero_v, support_v)], axis=1)
            if zero_v.size and support_v.size
            else np.zeros(zero_v.size, dtype=np.int64)
        )
        found: dict[bytes, tuple[float, np.ndarray, np.ndarray]] = {}
        for a, b, side in zip(pa, pb, sides):
            in_s = np.zeros(self.n, dtype=bool)
            in_s[support_v[side]] = True
            in_s[zero_v] = side[nearest] if support_v.size else False
            ca, cb = self.cluster_of == a, self.cluster_of == b
            in_s[zero_v[ca[zero_v]]] = True
            in_s[zero_v[cb[zero_v]]] = False
            in_a = (ca & ~in_s) | (cb & in_s)
            key = np.packbits(in_s).tobytes() + np.packbits(in_a).tobytes()
            if key in found or key in self.model.keys:
                continue
            violation = 1.0 - self.lhs(x, y, in_s, in_a)
            if violation > min_violation:
                found[key] = (violation, in_s, in_a)
        best = sorted(found.items(), key=lambda f: -f[1][0])[:limit]
        cuts = [self.gsec(in_s, in_a, key) for key, (_, in_s, in_a) in best]
        if clock.limited:
            clock.record("cut-rows", max(1, pa.shape[0]), time.perf_counter() - began)
        return cuts

    def cluster_blossoms(self, x: np.ndarray, min_violation: float) -> list[ArcCut]:
        """Rows x(A(U_H)) + sum_t x(A(U_t)) <= rhs of the blossoms of the cluster graph violated
        by more than ``min_violation``."""
        support = np.flatnonzero(x > SUPPORT_EPS)
        z = cluster_load(self.cluster_of, self.tail[support], self.head[support], x[support])
        ct, ch = self.cluster_of[self.tail], self.cluster_of[self.head]
        cuts = []
        for blossom in violated_blossoms(z, min_violation):
            if blossom.key in self.model.keys:
                continue
            handle = blossom.handle
            inside = handle[ct] & handle[ch]
            for a, b in blossom.teeth:
                inside |= ((ct == a) & (ch == b)) | ((ct == b) & (ch == a))
            arcs = np.flatnonzero(inside)
            cuts.append(ArcCut(arcs, np.ones(arcs.size), -np.inf, blossom.rhs, blossom.key))
        return cuts

    def cycles(self, x: np.ndarray) -> list[np.ndarray]:
        """The cycles of an integral point's arcs, each as its vertices in order."""
        arcs = np.flatnonzero(x > 0.5)
        succ = dict(zip(self.tail[arcs].tolist(), self.head[arcs].tolist()))
        seen: set[int] = set()
        out = []
        for start in succ:
            if start in seen:
                continue
            cycle, v = [], start
            while v not in seen:
                seen.add(v)
                cycle.append(v)
                v = succ[v]
            out.append(np.array(cycle, dtype=np.int64))
        return out

    def subtour_cuts(self, x: np.ndarray, y: np.ndarray, clock: Clock | None = None) -> list[ArcCut]:
        """Cuts that remove an integral point made of several cycles: for each cycle, the
        union S of the clusters it visits must be left, x(delta+(S)) >= 1, plus the pairwise
        minimum cuts of the point."""
        cuts = []
        for cycle in self.cycles(x):
            in_s = np.isin(self.cluster_of, self.cluster_of[cycle])
            key = b"cu" + np.packbits(in_s).tobytes()
            if key not in self.model.keys:
                cuts.append(self.gsec(in_s, np.zeros(self.n, dtype=bool), key))
        return cuts + self.pairwise(x, y, 0.5, clock=clock)
