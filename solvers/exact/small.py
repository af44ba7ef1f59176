"""Instances with at most three clusters, solved by enumeration.

The integer program assumes a tour uses every edge at most once, which fails for two clusters
(the tour u -> v -> u uses {u, v} twice), and its subtour cuts say nothing below three.  With
m <= 3 every tour is a choice of one vertex per cluster (and, for m = 3, one of the two
orientations), so enumeration is exact and cheap.  Every cost is read along the tour's
direction (c[u, v] for the arc u -> v), so it is exact for asymmetric costs too.
"""

from __future__ import annotations

import numpy as np

from gtspbench.instance import Instance


def enumerate_small(instance: Instance) -> tuple[np.ndarray | None, float]:
    """Optimal tour and cost of an instance with m <= 3 clusters."""
    c, groups = instance.costs, instance.clusters
    if instance.m == 1:
        return groups[0][:1].copy(), 0.0
    if instance.m == 2:
        a, b = groups
        total = c[np.ix_(a, b)] + c[np.ix_(b, a)].T
        i, j = np.unravel_index(np.argmin(total), total.shape)
        return np.array([a[i], b[j]]), float(total[i, j])
    if instance.m != 3:
        raise ValueError("enumeration is for instances with at most three clusters")
    best_tour, best_cost = None, np.inf
    a, b, d = groups
    for u in a:
        for first, second in ((b, d), (d, b)):
            total = c[u, first][:, None] + c[np.ix_(first, second)] + c[second, u][None, :]
            i, j = np.unravel_index(np.argmin(total), total.shape)
            if total[i, j] < best_cost:
                best_tour, best_cost = np.array([u, first[i], second[j]]), float(total[i, j])
    return best_tour, best_cost
