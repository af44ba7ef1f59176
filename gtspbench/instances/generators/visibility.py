"""Shortest obstacle-avoiding paths among axis-aligned rectangular obstacles: the visibility
graph (the points plus the obstacles' corners that lie in free space; an edge wherever the
segment misses every obstacle's open interior) and Dijkstra.  Exact for polygonal obstacles:
a shortest path bends only at obstacle corners.  Obstacles that touch must overlap, not abut
(a segment along a seam between two abutting rectangles would pass between them).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

EPS = 1e-9


def blocked(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """For segments a[i] -> b[i] (k, 2): whether each passes through the open interior of any
    box (x0, y0, x1, y1).  Liang-Barsky clipping against every box at once."""
    d = b - a
    lo = np.zeros((len(a), len(boxes)))
    hi = np.ones((len(a), len(boxes)))
    for axis in (0, 1):
        p = d[:, axis][:, None]
        start = a[:, axis][:, None]
        b0, b1 = boxes[None, :, axis], boxes[None, :, axis + 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (b0 - start) / p, (b1 - start) / p
        moving = np.abs(p) > EPS
        enter = np.where(moving, np.minimum(t0, t1), np.where((start > b0 + EPS) & (start < b1 - EPS), -np.inf, np.inf))
        leave = np.where(moving, np.maximum(t0, t1), np.where((start > b0 + EPS) & (start < b1 - EPS), np.inf, -np.inf))
        lo, hi = np.maximum(lo, enter), np.minimum(hi, leave)
    length = np.linalg.norm(d, axis=1)[:, None]
    return np.any((hi - lo) * length > 1e-7, axis=1)


def free_corners(boxes: np.ndarray) -> np.ndarray:
    """The corners of ``boxes`` not inside (nor on the boundary of) another box."""
    corners = np.concatenate([boxes[:, [0, 1]], boxes[:, [2, 1]], boxes[:, [2, 3]], boxes[:, [0, 3]]])
    inside = np.zeros(len(corners), dtype=bool)
    for x0, y0, x1, y1 in boxes:
        strictly = (
            (corners[:, 0] > x0 + EPS)
            & (corners[:, 0] < x1 - EPS)
            & (corners[:, 1] > y0 + EPS)
            & (corners[:, 1] < y1 - EPS)
        )
        inside |= strictly
    return np.unique(corners[~inside], axis=0)


def shortest_paths(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(k, k) shortest obstacle-avoiding distances between ``points`` (k, 2) in free space;
    inf between points that no path joins."""
    nodes = np.concatenate([points, free_corners(boxes)])
    i, j = np.triu_indices(len(nodes), 1)
    ok = np.zeros(len(i), dtype=bool)
    step = 20000
    for s in range(0, len(i), step):
        ok[s : s + step] = ~blocked(nodes[i[s : s + step]], nodes[j[s : s + step]], boxes)
    w = np.linalg.norm(nodes[i[ok]] - nodes[j[ok]], axis=1)
    graph = np.full((len(nodes), len(nodes)), np.inf)
    graph[i[ok], j[ok]] = w
    graph[j[ok], i[ok]] = w
    keep = np.isfinite(graph)
    sparse = csr_matrix((graph[keep], np.nonzero(keep)), shape=graph.shape)
    dist = dijkstra(sparse, directed=False, indices=np.arange(len(points)))
    d = dist[:, : len(points)]
    return (d + d.T) / 2
