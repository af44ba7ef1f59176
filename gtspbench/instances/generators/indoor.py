"""The ``indoor`` family: an inspection robot in a 40 m x 30 m building of 4 x 3 rooms.

The inner walls (0.2 m thick) lie on jittered grid lines (x near 10, 20, 30 m; y near 10,
20 m, each +-2 m); a 1 m door joins two adjacent rooms along a random spanning tree of the
rooms plus, for every other adjacent pair, with probability 0.3, at a uniform place on their
shared wall at least 1 m from a corner.  20 regions to inspect: a centre in a uniform room and
2-8 candidate observation points (uniform count) in a disc of radius 3 m around it, inside
that room (0.3 m clear of the walls); a cluster per region.  The depot (the robot's dock) is a
uniform point of a uniform room.  Cost: the shortest obstacle-avoiding path (visibility graph
plus Dijkstra, exact: :mod:`gtspbench.instances.generators.visibility`).  Symmetric, not Euclidean.
"""

from __future__ import annotations

import numpy as np

from gtspbench.instances.generators import Site
from gtspbench.instances.generators.visibility import shortest_paths

WIDTH_M, HEIGHT_M = 40.0, 30.0
COLS, ROWS = 4, 3
WALL_M = 0.2
DOOR_M = 1.0
JITTER_M = 2.0
EXTRA_DOOR_P = 0.3
REGIONS = 20
POINTS_PER_REGION = (2, 8)
REGION_RADIUS_M = 3.0
CLEARANCE_M = 0.3


def _lines(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The x of every vertical and the y of every horizontal wall line, outer walls included."""
    xs = WIDTH_M * np.arange(1, COLS) / COLS + rng.uniform(-JITTER_M, JITTER_M, COLS - 1)
    ys = HEIGHT_M * np.arange(1, ROWS) / ROWS + rng.uniform(-JITTER_M, JITTER_M, ROWS - 1)
    return np.concatenate([[0.0], xs, [WIDTH_M]]), np.concatenate([[0.0], ys, [HEIGHT_M]])


def _doors(rng: np.random.Generator) -> list[tuple[int, int]]:
    """Adjacent room pairs (room = row * COLS + col) that get a door: a random spanning tree
    (random-order Kruskal) plus each other pair with probability EXTRA_DOOR_P."""
    pairs = [(r * COLS + c, r * COLS + c + 1) for r in range(ROWS) for c in range(COLS - 1)]
    pairs += [(r * COLS + c, (r + 1) * COLS + c) for r in range(ROWS - 1) for c in range(COLS)]
    parent = list(range(ROWS * COLS))

    def root(a: int) -> int:
        while parent[a] != a:
            a = parent[a]
        return a

    chosen = []
    extra = rng.random(len(pairs)) < EXTRA_DOOR_P
    for k in rng.permutation(len(pairs)):
        a, b = pairs[k]
        if root(a) != root(b):
            parent[root(a)] = root(b)
            chosen.append(pairs[k])
        elif extra[k]:
            chosen.append(pairs[k])
    return chosen


def _walls(rng: np.random.Generator, xs: np.ndarray, ys: np.ndarray) -> list[tuple[float, float, float, float]]:
    """Wall rectangles: each wall line is one rectangle from end to end (crossing the others, so
    that junctions overlap) cut at its doors."""
    h = WALL_M / 2
    gaps: dict[tuple[str, int], list[float]] = {}
    for a, b in _doors(rng):
        ra, ca = divmod(a, COLS)
        rb, _cb = divmod(b, COLS)
        if ra == rb:  # a door in vertical line ca + 1, between ys[ra] and ys[ra + 1]
            lo, hi = ys[ra] + 1.0, ys[ra + 1] - 1.0 - DOOR_M
            gaps.setdefault(("v", ca + 1), []).append(float(rng.uniform(lo, hi)))
        else:  # a door in horizontal line ra + 1, between xs[ca] and xs[ca + 1]
            lo, hi = xs[ca] + 1.0, xs[ca + 1] - 1.0 - DOOR_M
            gaps.setdefault(("h", ra + 1), []).append(float(rng.uniform(lo, hi)))
    walls = []
    for kind, coords, span in (("v", xs, (-h, HEIGHT_M + h)), ("h", ys, (-h, WIDTH_M + h))):
        for i, c in enumerate(coords):
            cuts = sorted(gaps.get((kind, i), []))
            starts = [span[0]] + [g + DOOR_M for g in cuts]
            ends = cuts + [span[1]]
            for s, e in zip(starts, ends):
                walls.append((c - h, s, c + h, e) if kind == "v" else (s, c - h, e, c + h))
    return [(float(x0), float(y0), float(x1), float(y1)) for x0, y0, x1, y1 in walls]


def _room_box(room: int, xs: np.ndarray, ys: np.ndarray) -> tuple[float, float, float, float]:
    """The free interior of ``room`` kept CLEARANCE_M clear of its walls."""
    r, c = divmod(room, COLS)
    m = WALL_M / 2 + CLEARANCE_M
    return xs[c] + m, ys[r] + m, xs[c + 1] - m, ys[r + 1] - m


def _points_in_disc(
    rng: np.random.Generator, centre: np.ndarray, box: tuple[float, float, float, float], count: int
) -> np.ndarray:
    """``count`` uniform points of the disc around ``centre`` that lie in ``box`` (rejection)."""
    out: list[np.ndarray] = []
    while len(out) < count:
        r = REGION_RADIUS_M * np.sqrt(rng.random())
        a = rng.uniform(0.0, 2 * np.pi)
        p = centre + r * np.array([np.cos(a), np.sin(a)])
        if box[0] <= p[0] <= box[2] and box[1] <= p[1] <= box[3]:
            out.append(p)
    return np.array(out)


def build(rng: np.random.Generator) -> Site:
    xs, ys = _lines(rng)
    walls = _walls(rng, xs, ys)
    box = _room_box(int(rng.integers(ROWS * COLS)), xs, ys)
    depot = rng.uniform(box[:2], box[2:])
    points, labels = [depot[None]], [0]
    sizes = rng.integers(POINTS_PER_REGION[0], POINTS_PER_REGION[1] + 1, REGIONS)
    for k, size in enumerate(sizes):
        box = _room_box(int(rng.integers(ROWS * COLS)), xs, ys)
        centre = rng.uniform(box[:2], box[2:])
        points.append(_points_in_disc(rng, centre, box, int(size)))
        labels += [k + 1] * int(size)
    coords = np.concatenate(points)
    costs = shortest_paths(coords, np.array(walls))
    if not np.all(np.isfinite(costs)):
        raise ArithmeticError("indoor: a point is unreachable (the rooms are not connected)")
    return Site(
        coords=coords,
        cluster_of=np.array(labels),
        costs=costs,
        walls=walls,
        meta={"wall_x_m": xs.tolist(), "wall_y_m": ys.tolist()},
    )
