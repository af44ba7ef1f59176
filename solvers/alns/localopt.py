"""GLNS's local optimisation of a complete tour: re-opt alternated with moveopt.

re-opt is the shared exact :func:`solvers.kernels.cluster_optimise_into` (best vertex of every
cluster for the tour's cluster order).  moveopt is GLNS's own, not the shared
:func:`solvers.kernels.move_opt` that runs to a local optimum: at most ``MAX_MOVES`` first
improvements, each scan resumed where the last move changed the tour, the set-vertex bounds
pruning the positions (:func:`moveopt`); the partial one (after a repair, and in fast mode)
tries ``iters`` random positions once each.  Nothing here allocates (every kernel is
:func:`solvers.kernels.jit.allocation_free`): the work arrays are the rows of ``iwork``
(int64) and ``fwork`` (float64), each of length >= n (:func:`work_arrays`).
"""

from __future__ import annotations

import numpy as np

from solvers.alns.insertion import fill_edges, insert_vertex, remove_vertex
from solvers.alns.selection import below
from solvers.kernels import cluster_optimise_into, removal_delta, tour_length
from solvers.kernels.jit import allocation_free

IMPROVEMENT_TOL = 1e-9  # relative: smaller cost changes are rounding, not improvement
MAX_MOVES = 10  # GLNS's moveopt stops after this many moves, improving or not
ORDER, ROT, PRED, NEW, POS = range(5)  # rows of iwork
DIST, EDGES = range(2)  # rows of fwork


def work_arrays(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(iwork, fwork) for an instance of n vertices."""
    return np.zeros((5, n), dtype=np.int64), np.zeros((2, n))


@allocation_free(inline=True)
def improves(new: float, old: float) -> bool:
    """``new`` is a real improvement on ``old`` (not a floating-point rounding difference)."""
    return new < old - IMPROVEMENT_TOL * abs(old)


@allocation_free
def reopt(
    tour: np.ndarray,
    m: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    iwork: np.ndarray,
    fwork: np.ndarray,
) -> None:
    """Replace the vertices of ``tour[:m]`` by the best ones for its cluster order, if better."""
    order, new = iwork[ORDER], iwork[NEW]
    for i in range(m):
        order[i] = cluster_of[tour[i]]
    cost = cluster_optimise_into(order, m, costs, ptr, verts, iwork[ROT], fwork[DIST], iwork[PRED], new)
    if improves(cost, tour_length(tour, m, costs)):
        for i in range(m):
            tour[i] = new[i]


@allocation_free(inline=True)
def best_reinsertion(
    tour: np.ndarray,
    edges: np.ndarray,
    k: int,
    i: int,
    saving: float,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
) -> tuple[int, int]:
    """What ``best_insertion`` (no noise) finds for the cluster of ``tour[i]`` in the tour with
    position i removed, starting from (that vertex, i, ``saving``), without removing it: the
    shortened tour's edges are visited in its own order, the edge that closes the gap in its
    place (position i, or 0 when i is the last position).  Returns (vertex, position in the
    shortened tour)."""
    v0 = tour[i]
    c = cluster_of[v0]
    to_c, from_c = to_set[c], from_set[c]
    lo, hi = ptr[c], ptr[c + 1]
    best_v, best_pos, best_cost = v0, i, saving
    gap = i if i < k - 1 else 0
    for j in range(k - 1):
        if j == gap:
            a = tour[i - 1] if i > 0 else tour[k - 1]
            b = tour[i + 1] if i < k - 1 else tour[0]
            dab = costs[a, b]
        else:
            e = j if j < i else j + 1  # the original edge at position j of the short tour
            a = tour[e - 1] if e > 0 else tour[k - 1]
            b = tour[e]
            dab = edges[e]
        if not to_c[a] + from_c[b] - dab > best_cost:
            for jj in range(lo, hi):
                v = verts[jj]
                d = costs[a, v] + costs[v, b] - dab
                if d < best_cost:
                    best_cost = d
                    best_v = v
                    best_pos = j
    return best_v, best_pos


@allocation_free(inline=True)
def move_vertex(
    tour: np.ndarray,
    edges: np.ndarray,
    k: int,
    i: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
) -> int:
    """Take ``tour[i]`` out and put the best vertex of its cluster at its best position, if
    that is strictly cheaper (:func:`best_reinsertion`); returns the position it went to, or
    -1 when the tour is unchanged."""
    v = tour[i]
    saving = removal_delta(tour, k, i, costs)
    bv, bpos = best_reinsertion(tour, edges, k, i, saving, costs, cluster_of, ptr, verts, from_set, to_set)
    if bv == v and bpos == i:
        return -1
    k1 = remove_vertex(tour, edges, k, i, costs)
    insert_vertex(tour, edges, k1, bpos, bv, costs)
    return bpos


@allocation_free
def moveopt_random(
    rng: np.random.Generator,
    tour: np.ndarray,
    k: int,
    iters: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
    iwork: np.ndarray,
    fwork: np.ndarray,
) -> None:
    """:func:`move_vertex` at ``iters`` distinct random positions, once each."""
    positions, edges = iwork[POS], fwork[EDGES]
    for i in range(k):
        positions[i] = i
    fill_edges(tour, k, costs, edges)
    for it in range(min(iters, k)):
        j = it + below(rng, k - it)
        positions[it], positions[j] = positions[j], positions[it]
        move_vertex(tour, edges, k, positions[it], costs, cluster_of, ptr, verts, from_set, to_set)


@allocation_free
def moveopt(
    tour: np.ndarray,
    k: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
    fwork: np.ndarray,
) -> None:
    """GLNS's moveopt: scan the positions from the start; at the first one whose vertex moves
    (:func:`move_vertex`), rescan from where the tour changed; stop after ``MAX_MOVES`` moves
    or a scan without one."""
    edges = fwork[EDGES]
    fill_edges(tour, k, costs, edges)
    start, moves, moved = 0, 0, True
    while moved and moves < MAX_MOVES:
        moved = False
        for i in range(start, k):
            pos = move_vertex(tour, edges, k, i, costs, cluster_of, ptr, verts, from_set, to_set)
            if pos >= 0:
                moves += 1
                start = min(pos, i)
                moved = True
                break


@allocation_free
def opt_cycle(
    rng: np.random.Generator,
    tour: np.ndarray,
    m: int,
    partial: bool,
    fast: bool,
    moveopt_iters: int,
    costs: np.ndarray,
    cluster_of: np.ndarray,
    ptr: np.ndarray,
    verts: np.ndarray,
    from_set: np.ndarray,
    to_set: np.ndarray,
    iwork: np.ndarray,
    fwork: np.ndarray,
) -> float:
    """Up to 5 rounds re-opt / moveopt / re-opt ... while they improve (partial: one re-opt
    and one random moveopt); returns the tour's cost."""
    prev = tour_length(tour, m, costs)
    cost = prev
    for i in range(1, 6):
        if i % 2 == 1:
            reopt(tour, m, costs, cluster_of, ptr, verts, iwork, fwork)
        elif partial or fast:
            moveopt_random(rng, tour, m, moveopt_iters, costs, cluster_of, ptr, verts, from_set, to_set, iwork, fwork)
        else:
            moveopt(tour, m, costs, cluster_of, ptr, verts, from_set, to_set, fwork)
        cost = tour_length(tour, m, costs)
        if i > 1 and (partial or not improves(cost, prev)):
            return cost
        prev = cost
    return cost
