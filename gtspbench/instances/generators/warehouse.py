"""The ``warehouse`` family: picker routing in a rectangular mixed-shelves warehouse.

Ten vertical pick aisles (3 m wide, centres 5 m apart) run between racks 1 m deep per face;
two blocks of 10 bays (1 m each) are separated by front, middle and back cross aisles (2 m).
20 requested SKUs are each stored at 1-10 distinct bays (uniform count, scattered storage,
drawn without replacement from the 400 bay faces); a cluster per SKU.  The depot (pick-and-
drop point) lies on the front cross aisle at a uniform position.  The picker walks the aisle
centre lines: the cost is the exact shortest walking distance on that aisle graph (Dijkstra),
picking from either face at the same aisle position costs the same.  Symmetric, not Euclidean.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from gtspbench.instances.generators import Site

AISLES = 10
AISLE_WIDTH_M = 3.0
RACK_DEPTH_M = 1.0
CROSS_AISLE_M = 2.0
BAYS_PER_BLOCK = 10
BAY_M = 1.0
BLOCKS = 2
SKUS = 20
LOCATIONS_PER_SKU = (1, 10)

SPACING_M = AISLE_WIDTH_M + 2 * RACK_DEPTH_M
WIDTH_M = AISLES * SPACING_M
BLOCK_M = BAYS_PER_BLOCK * BAY_M
DEPTH_M = BLOCKS * BLOCK_M + (BLOCKS + 1) * CROSS_AISLE_M


def aisle_x() -> np.ndarray:
    """The x of each pick aisle's centre line."""
    return RACK_DEPTH_M + AISLE_WIDTH_M / 2 + SPACING_M * np.arange(AISLES)


def cross_aisle_y() -> np.ndarray:
    """The y of each cross aisle's centre line (front, middle(s), back)."""
    return CROSS_AISLE_M / 2 + (BLOCK_M + CROSS_AISLE_M) * np.arange(BLOCKS + 1)


def racks() -> list[tuple[float, float, float, float]]:
    """The rack rectangles (x0, y0, x1, y1): one per rack row and block."""
    out = []
    faces = [0.0] + list(aisle_x() + AISLE_WIDTH_M / 2)  # left edge of each rack row
    for i, x0 in enumerate(faces):
        depth = RACK_DEPTH_M if i in (0, AISLES) else 2 * RACK_DEPTH_M
        for b in range(BLOCKS):
            y0 = CROSS_AISLE_M + b * (BLOCK_M + CROSS_AISLE_M)
            out.append((float(x0), float(y0), float(x0 + depth), float(y0 + BLOCK_M)))
    return out


def walking_distances(points: np.ndarray, on_cross: np.ndarray) -> np.ndarray:
    """Shortest walking distance between ``points`` (k, 2) on the aisle centre lines: each
    point lies on a pick aisle (its x is an aisle's) or, where ``on_cross``, on a cross aisle.
    Nodes: the points and the aisle / cross-aisle intersections; edges join consecutive nodes
    along each line."""
    xs, ys = aisle_x(), cross_aisle_y()
    inter = np.array([(x, y) for x in xs for y in ys])
    nodes, node_of = np.unique(np.concatenate([inter, points]), axis=0, return_inverse=True)
    node_of = node_of.reshape(-1)[len(inter) :]
    rows: list[int] = []
    cols: list[int] = []
    w: list[float] = []

    def chain(members: np.ndarray, along: int) -> None:
        order = members[np.argsort(nodes[members, along], kind="stable")]
        rows.extend(order[:-1])
        cols.extend(order[1:])
        w.extend(np.diff(nodes[order, along]))

    for x in xs:
        chain(np.flatnonzero(np.isclose(nodes[:, 0], x)), along=1)
    cross_nodes = np.zeros(len(nodes), dtype=bool)
    cross_nodes[node_of[on_cross]] = True
    for y in ys:
        on_line = np.isclose(nodes[:, 1], y) & (np.isin(nodes[:, 0], xs) | cross_nodes)
        chain(np.flatnonzero(on_line), along=0)
    graph = coo_matrix((w, (rows, cols)), shape=(len(nodes), len(nodes))).tocsr()
    dist = dijkstra(graph, directed=False, indices=np.unique(node_of))
    col = {n: i for i, n in enumerate(np.unique(node_of))}
    d = dist[[col[n] for n in node_of]][:, node_of]
    return (d + d.T) / 2


def build(rng: np.random.Generator) -> Site:
    sizes = rng.integers(LOCATIONS_PER_SKU[0], LOCATIONS_PER_SKU[1] + 1, SKUS)
    slots = rng.choice(AISLES * 2 * BLOCKS * BAYS_PER_BLOCK, int(sizes.sum()), replace=False)
    aisle, rest = np.divmod(slots, 2 * BLOCKS * BAYS_PER_BLOCK)
    side, rest = np.divmod(rest, BLOCKS * BAYS_PER_BLOCK)
    block, bay = np.divmod(rest, BAYS_PER_BLOCK)
    y = CROSS_AISLE_M + block * (BLOCK_M + CROSS_AISLE_M) + (bay + 0.5) * BAY_M
    walk = np.column_stack([aisle_x()[aisle], y])
    depot = np.array([[rng.uniform(aisle_x()[0], aisle_x()[-1]), cross_aisle_y()[0]]])
    points = np.concatenate([depot, walk])
    on_cross = np.zeros(len(points), dtype=bool)
    on_cross[0] = True
    costs = walking_distances(points, on_cross)
    shown = points.copy()  # drawn at the rack face the item is picked from
    shown[1:, 0] += np.where(side == 0, -1, 1) * (AISLE_WIDTH_M / 2 - 0.3)
    cluster_of = np.concatenate([[0], np.repeat(np.arange(1, SKUS + 1), sizes)])
    return Site(
        coords=shown,
        cluster_of=cluster_of,
        costs=costs,
        racks=racks(),
        meta={"aisles": AISLES, "blocks": BLOCKS, "width_m": WIDTH_M, "depth_m": DEPTH_M},
    )
