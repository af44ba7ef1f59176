"""The seeded instance families: the 13 of the MMFL paper (``FAMILIES``), the robot
task-planning families and the scale-up families (``ALL_FAMILIES`` holds all 18).

Every instance has n non-depot vertices with coordinates in [0, 1]^2, plus the depot: vertex 0,
cluster 0, a uniform random point.  Clusters 1..m partition the other vertices; no cluster is
empty (the authors' code leaves about one instance in nine at n = 100 with an empty cluster:
gtspbench repairs that instead of copying it).  Distances are unrounded Euclidean (EXACT_2D).

The robot families (``warehouse``, ``indoor``, ``dubins``: :mod:`gtspbench.instances.generators`) have
non-Euclidean costs, integer millimetres, with the coordinates (millimetres) for display and
for the neural solvers.  The same (family, index) gives the same instance on any machine: the seed is
``crc32("family:index")`` and drives one ``numpy.random.default_rng``.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from types import ModuleType

import numpy as np

from gtspbench.instance import Instance
from gtspbench.instances.distances import cost_matrix
from gtspbench.instances.generators import MM_PER_M, Site, millimetres

SCALE = ("n20-m4", "n50-m10", "n100-m20", "n150-m30", "n200-m40")
GROUPING = ("random", "proximity", "density", "hybrid")
GROUP_SIZE = ("uniform", "small", "large", "mixed")
FAMILIES = SCALE + GROUPING + GROUP_SIZE  # the paper's 13
ROBOTICS = ("warehouse", "indoor", "dubins")
SCALE_UP = ("n500-m100", "n1000-m200")
ALL_FAMILIES = FAMILIES + ROBOTICS + SCALE_UP


def family_seed(family: str, index: int) -> int:
    """The seed of instance ``index`` of ``family``: stable across machines and versions."""
    return zlib.crc32(f"{family}:{index}".encode())


# --- membership rules: each returns labels in 0..m-1 for the n non-depot points ----------


def _random_labels(rng: np.random.Generator, n: int, m: int) -> np.ndarray:
    """Uniform random membership with every cluster non-empty: one distinct vertex per cluster,
    the others uniform over the m clusters, shuffled."""
    labels = np.concatenate([np.arange(m), rng.integers(0, m, n - m)])
    return rng.permutation(labels)


def _sizes_to_labels(rng: np.random.Generator, sizes: np.ndarray) -> np.ndarray:
    """Spatially random membership with the given cluster sizes."""
    return rng.permutation(np.repeat(np.arange(len(sizes)), sizes))


def _repair_empty(points: np.ndarray, labels: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Give every empty cluster the point nearest its centre among clusters of size >= 2."""
    labels = labels.copy()
    for c in range(len(centres)):
        if np.any(labels == c):
            continue
        sizes = np.bincount(labels, minlength=len(centres))
        donors = np.flatnonzero(sizes[labels] >= 2)
        d = np.linalg.norm(points[donors] - centres[c], axis=1)
        labels[donors[np.argmin(d)]] = c
    return labels


def _proximity_labels(rng: np.random.Generator, points: np.ndarray, m: int) -> np.ndarray:
    """m uniform random centres; each point joins its nearest centre; empty clusters repaired."""
    centres = rng.random((m, 2))
    d = np.linalg.norm(points[:, None, :] - centres[None, :, :], axis=2)
    return _repair_empty(points, np.argmin(d, axis=1), centres)


def _blob_points(rng: np.random.Generator, n: int) -> np.ndarray:
    """70% of the points in 4-8 Gaussian blobs (sigma 0.03-0.07), 30% uniform background."""
    n_dense = round(0.7 * n)
    k = int(rng.integers(4, 9))
    centres = rng.uniform(0.1, 0.9, (k, 2))
    sigma = rng.uniform(0.03, 0.07, k)
    which = rng.integers(0, k, n_dense)
    dense = centres[which] + rng.normal(size=(n_dense, 2)) * sigma[which, None]
    pts = np.concatenate([dense, rng.random((n - n_dense, 2))])
    return np.clip(pts, 0.0, 1.0)[rng.permutation(n)]


def _density_labels(points: np.ndarray, m: int) -> np.ndarray:
    """DBSCAN (eps 0.06, min_samples 4) clusters; noise points join the nearest cluster point;
    then clusters are merged (smallest into the nearest centroid) or split (largest along its
    principal axis at the median) until exactly m remain.  Deterministic: no randomness."""
    from sklearn.cluster import DBSCAN

    labels = DBSCAN(eps=0.06, min_samples=4).fit_predict(points)
    if np.all(labels < 0):
        labels = np.zeros(len(points), dtype=np.int64)
    core = labels >= 0
    if not np.all(core):
        d = np.linalg.norm(points[~core, None, :] - points[None, core, :], axis=2)
        labels[~core] = labels[core][np.argmin(d, axis=1)]
    labels = np.unique(labels, return_inverse=True)[1]
    while labels.max() + 1 > m:  # merge the smallest cluster into the nearest other centroid
        sizes = np.bincount(labels)
        small = int(np.argmin(sizes))
        cents = np.array([points[labels == c].mean(axis=0) for c in range(len(sizes))])
        d = np.linalg.norm(cents - cents[small], axis=1)
        d[small] = np.inf
        labels[labels == small] = int(np.argmin(d))
        labels = np.unique(labels, return_inverse=True)[1]
    while labels.max() + 1 < m:  # split the largest cluster at the median of its main axis
        big = int(np.argmax(np.bincount(labels)))
        idx = np.flatnonzero(labels == big)
        pts = points[idx] - points[idx].mean(axis=0)
        axis = np.linalg.svd(pts, full_matrices=False)[2][0]
        proj = pts @ axis
        upper = idx[proj > np.median(proj)]
        if upper.size == 0 or upper.size == idx.size:
            upper = idx[np.argsort(proj)[idx.size // 2 :]]
        labels[upper] = labels.max() + 1
    return labels


# --- the families -----------------------------------------------------------------------


def _scale(n: int, m: int) -> Callable[[np.random.Generator], tuple[np.ndarray, np.ndarray]]:
    def rule(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Scale family: n uniform points, uniform random membership over m non-empty clusters."""
        pts = rng.random((n, 2))
        return pts, _random_labels(rng, n, m)

    return rule


def _random(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """random: 100 uniform points, uniform random membership in 20 non-empty clusters."""
    pts = rng.random((100, 2))
    return pts, _random_labels(rng, 100, 20)


def _proximity(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """proximity: 100 uniform points, each in the cluster of the nearest of 20 random centres."""
    pts = rng.random((100, 2))
    return pts, _proximity_labels(rng, pts, 20)


def _density(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """density: 100 points in dense blobs plus a sparse background, clustered by density
    connectivity (DBSCAN) and merged or split to 20 clusters."""
    pts = _blob_points(rng, 100)
    return pts, _density_labels(pts, 20)


def _hybrid(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """hybrid: three strategies inside one instance.  40 uniform points in 8 proximity clusters,
    30 uniform points in 6 random-membership clusters, 30 blob points in 6 density clusters."""
    a = rng.random((40, 2))
    b = rng.random((30, 2))
    c = _blob_points(rng, 30)
    la = _proximity_labels(rng, a, 8)
    lb = _random_labels(rng, 30, 6) + 8
    lc = _density_labels(c, 6) + 14
    pts = np.concatenate([a, b, c])
    labels = np.concatenate([la, lb, lc])
    order = rng.permutation(100)
    return pts[order], labels[order]


def _bounded_sizes(
    rng: np.random.Generator, total: int, m: int, low: int, high: int, weights: np.ndarray | None = None
) -> np.ndarray:
    """m sizes in [low, high] summing to ``total``: start at ``low``, hand out the rest one unit
    at a time to a cluster below ``high`` drawn with the given weights."""
    sizes = np.full(m, low)
    w = np.ones(m) if weights is None else weights
    for _ in range(total - low * m):
        open_ = sizes < high
        p = w * open_
        sizes[rng.choice(m, p=p / p.sum())] += 1
    return sizes


def _uniform(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """uniform: 100 uniform points, 20 clusters of exactly 5, spatially random."""
    return rng.random((100, 2)), _sizes_to_labels(rng, np.full(20, 5))


def _small(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """small: 100 uniform points, 40 clusters (20 of 3 and 20 of 2), spatially random."""
    return rng.random((100, 2)), _sizes_to_labels(rng, np.array([3] * 20 + [2] * 20))


def _large(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """large: 100 uniform points, 10-12 clusters (uniform) of 8-10 each, spatially random."""
    m = int(rng.integers(10, 13))
    return rng.random((100, 2)), _sizes_to_labels(rng, _bounded_sizes(rng, 100, m, 8, 10))


def _mixed(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """mixed: 100 uniform points, 15-20 clusters (uniform) of 1-15 each, spatially random;
    sizes drawn with Dirichlet(0.7) weights so that they really are mixed."""
    m = int(rng.integers(15, 21))
    sizes = _bounded_sizes(rng, 100, m, 1, 15, weights=rng.dirichlet(np.full(m, 0.7)))
    return rng.random((100, 2)), _sizes_to_labels(rng, sizes)


_RULES: dict[str, Callable[[np.random.Generator], tuple[np.ndarray, np.ndarray]]] = {
    **{f: _scale(int(f[1:].split("-")[0]), int(f.split("-m")[1])) for f in SCALE + SCALE_UP},
    "random": _random,
    "proximity": _proximity,
    "density": _density,
    "hybrid": _hybrid,
    "uniform": _uniform,
    "small": _small,
    "large": _large,
    "mixed": _mixed,
}


def _robot_module(family: str) -> ModuleType:
    from gtspbench.instances.generators import dubins, indoor, warehouse

    return {"warehouse": warehouse, "indoor": indoor, "dubins": dubins}[family]


def _check_family(family: str) -> None:
    if family not in ALL_FAMILIES:
        from gtspbench.errors import ConfigError

        raise ConfigError(f"unknown family {family!r}; known: {', '.join(ALL_FAMILIES)}")


def site(family: str, index: int) -> Site:
    """The robot site (racks, walls, headings, costs in metres) behind instance ``index`` of
    the robot family ``family``."""
    _check_family(family)
    if family not in ROBOTICS:
        raise ValueError(f"{family} is not a robot family; it has no site")
    return _robot_module(family).build(np.random.default_rng(family_seed(family, index)))


def _robot_instance(family: str, index: int) -> Instance:
    s = site(family, index)
    return Instance(
        name=f"{family}-{index:03d}",
        cluster_of=s.cluster_of,
        costs=millimetres(s.costs),
        coords=np.rint(s.coords * MM_PER_M),
        depot=0,
        edge_weight_type="EXPLICIT",
        source={"family": family, "index": index, "seed": family_seed(family, index)},
    )


def generate(family: str, index: int) -> Instance:
    """Instance ``index`` of ``family``: the depot is vertex 0 (cluster 0), then n points."""
    _check_family(family)
    if family in ROBOTICS:
        return _robot_instance(family, index)
    seed = family_seed(family, index)
    rng = np.random.default_rng(seed)
    depot = rng.random((1, 2))
    points, labels = _RULES[family](rng)
    coords = np.concatenate([depot, points])
    cluster_of = np.concatenate([[0], np.asarray(labels, dtype=np.int64) + 1])
    return Instance(
        name=f"{family}-{index:03d}",
        cluster_of=cluster_of,
        costs=cost_matrix(coords, "EXACT_2D"),
        coords=coords,
        depot=0,
        edge_weight_type="EXACT_2D",
        source={"family": family, "index": index, "seed": seed},
    )


def rule_doc(family: str) -> str:
    """The docstring of ``family``'s generator rule (for docs and figures)."""
    if family in ROBOTICS:
        return (_robot_module(family).__doc__ or "").strip()
    return (_RULES[family].__doc__ or "").strip()
