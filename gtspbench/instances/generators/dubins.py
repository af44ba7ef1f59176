"""The ``dubins`` family: a car-like robot visits 20-40 targets, each with one of 8 headings.

Targets are uniform on a 100 m x 100 m site; the depot is a pose (uniform point, one of the 8
headings) alone in cluster 0; target k's cluster holds its 8 poses (headings j * 45 degrees).
Cost: the shortest Dubins path (:mod:`gtspbench.instances.generators.dubins_paths`) for a turning radius
drawn per instance, uniform in [2, 10] m: asymmetric.
"""

from __future__ import annotations

import numpy as np

from gtspbench.instances.generators import Site
from gtspbench.instances.generators.dubins_paths import pairwise

SIDE_M = 100.0
HEADINGS = 8
TARGETS = (20, 40)
RADIUS_M = (2.0, 10.0)


def build(rng: np.random.Generator) -> Site:
    k = int(rng.integers(TARGETS[0], TARGETS[1] + 1))
    rho = float(rng.uniform(*RADIUS_M))
    depot = rng.uniform(0.0, SIDE_M, 2)
    depot_heading = int(rng.integers(HEADINGS))
    targets = rng.uniform(0.0, SIDE_M, (k, 2))
    angles = 2.0 * np.pi * np.arange(HEADINGS) / HEADINGS
    xy = np.concatenate([depot[None], np.repeat(targets, HEADINGS, axis=0)])
    headings = np.concatenate([[angles[depot_heading]], np.tile(angles, k)])
    cluster_of = np.concatenate([[0], np.repeat(np.arange(1, k + 1), HEADINGS)])
    costs = pairwise(np.column_stack([xy, headings]), rho)
    return Site(
        coords=xy, cluster_of=cluster_of, costs=costs, headings=headings, meta={"turning_radius_m": rho, "targets": k}
    )
