"""The Noon-Bean transformation of a GTSP into an ATSP, and the way back.

The vertices of each cluster are linked in a zero-cost cycle ``v -> succ[v]`` (ascending vertex
order, wrapping round).  An arc ``i -> j`` between clusters costs ``w(succ[i], j) + M``; any
other arc inside a cluster costs ``2 M`` (forbidden).  A tour that enters every cluster once
and walks its cycle from the entry vertex ``e`` leaves from ``pred[e]``, so it pays
``w(e, next entry) + M`` per cluster: ``m * M`` plus the GTSP cost of the entry vertices.

Choice of M: ``M = big_m(PRECISION)`` (``2^23 - 1``: the largest weight, ``2 M``, must stay
below 2^24, where elkai's LKH stops reading integers exactly) and the costs are scaled so that
any ``m`` arcs sum below M (:mod:`solvers.lkh.scaling`).  Then every tour that follows the
structure costs less than ``(m + 1) M``, and every tour that does not (a cluster entered
twice, or a forbidden arc) costs at least that, so the structure is never worth breaking.
LKH solves the ATSP as a symmetric problem on 2n nodes whose "same side" edges cost the
largest weight given (``2 M``), so nothing larger than ``2 M`` ever enters its arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gtspbench.instance import Instance
from solvers.lkh.scaling import IntegerScaling, choose_scaling


class BrokenTransformedTour(RuntimeError):
    """An ATSP tour that does not visit each cluster as one block: no GTSP tour to read."""


def cluster_successors(instance: Instance) -> np.ndarray:
    """``succ[v]``: the next vertex of v's cluster in its zero-cost cycle (the order of
    ``instance.cluster_csr``)."""
    succ = np.empty(instance.n, dtype=np.int64)
    for verts in instance.clusters:
        succ[verts] = np.roll(verts, -1)
    return succ


@dataclass
class NoonBean:
    """The transformed ATSP of one instance: ``matrix`` (int64, n x n) and how to read tours."""

    cluster_of: np.ndarray
    succ: np.ndarray
    scaling: IntegerScaling
    matrix: np.ndarray
    cycles: tuple[np.ndarray, np.ndarray]  # (ptr, verts): cluster c's cycle is verts[ptr[c]:ptr[c+1]]

    @classmethod
    def build(cls, instance: Instance, precision: int) -> NoonBean:
        scaling = choose_scaling(instance.costs, instance.m, precision)
        w = scaling.weights(instance.costs)
        succ = cluster_successors(instance)
        big = scaling.bound
        matrix = w[succ, :] + big
        same = instance.cluster_of[:, None] == instance.cluster_of[None, :]
        matrix[same] = 2 * big
        matrix[np.arange(instance.n), succ] = 0
        np.fill_diagonal(matrix, 0)
        return cls(instance.cluster_of, succ, scaling, matrix, instance.cluster_csr)

    @property
    def offset(self) -> int:
        """What every structured tour pays on top of its GTSP cost: ``m * M``."""
        return int(self.cluster_of.max() + 1) * self.scaling.bound

    def atsp_cost(self, atsp_tour: list[int] | np.ndarray) -> int:
        """The transformed problem's (integer) cost of a closed ATSP tour."""
        tour = np.asarray(atsp_tour, dtype=np.int64)
        return int(self.matrix[tour, np.roll(tour, -1)].sum())

    def structured(self, gtsp_tour: list[int] | np.ndarray) -> np.ndarray:
        """The ATSP tour of a GTSP tour: each cluster entered at the tour's vertex and walked
        round its cycle (what :meth:`decode` reads back).  Given to LKH as its initial tour, its
        first trial starts from clusters kept together, where a trial from scratch on a cheap
        candidate set left them broken."""
        tour = np.asarray(gtsp_tour, dtype=np.int64)
        ptr, verts = self.cycles
        position = np.empty(len(verts), dtype=np.int64)  # of each vertex in its cycle
        position[verts] = np.arange(len(verts)) - np.repeat(ptr[:-1], np.diff(ptr))
        clusters = self.cluster_of[tour]
        sizes = ptr[clusters + 1] - ptr[clusters]
        step = np.arange(sizes.sum()) - np.repeat(np.cumsum(sizes) - sizes, sizes)
        along = (np.repeat(position[tour], sizes) + step) % np.repeat(sizes, sizes)
        return verts[np.repeat(ptr[clusters], sizes) + along]

    def _entries(self, tour: np.ndarray) -> np.ndarray:
        """The vertices through which the tour enters a cluster, in tour order."""
        cl = self.cluster_of[tour]
        starts = np.flatnonzero(cl != np.roll(cl, 1))
        return tour[starts] if starts.size else tour[:1].copy()  # one cluster: no boundary

    def first_entries(self, atsp_tour: list[int] | np.ndarray) -> np.ndarray:
        """A GTSP tour from any ATSP tour: each cluster's vertex of first entry, in order."""
        entries = self._entries(np.asarray(atsp_tour, dtype=np.int64))
        _, first = np.unique(self.cluster_of[entries], return_index=True)
        return entries[np.sort(first)]

    def decode(self, atsp_tour: np.ndarray) -> np.ndarray:
        """The GTSP tour of an ATSP tour: the vertex through which each cluster is entered.

        Raises :class:`BrokenTransformedTour` if a cluster is entered more than once.
        """
        entries = self._entries(np.asarray(atsp_tour, dtype=np.int64))
        counts = np.bincount(self.cluster_of[entries], minlength=int(self.cluster_of.max()) + 1)
        if np.any(counts != 1):
            c = int(np.flatnonzero(counts != 1)[0])
            raise BrokenTransformedTour(f"cluster {c} is entered {counts[c]} times by the ATSP tour")
        return entries
