"""Generators of the non-Euclidean families: robot sites whose costs are travel along aisles,
around walls, or with a heading (Dubins).  Each module builds a :class:`Site` from a seeded
``numpy.random.Generator``; :mod:`gtspbench.instances.families` turns it into an Instance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

MM_PER_M = 1000.0  # costs and display coordinates of the robot families are integer millimetres


@dataclass
class Site:
    """A generated robot site.  ``coords`` (metres) and ``cluster_of`` hold the depot first
    (vertex 0, cluster 0); ``costs`` are metres (rounded to millimetres by the caller);
    ``racks`` / ``walls`` are axis-aligned rectangles (x0, y0, x1, y1) for figures;
    ``headings`` (radians) is set for Dubins sites; ``meta`` holds the drawn parameters."""

    coords: np.ndarray
    cluster_of: np.ndarray
    costs: np.ndarray
    racks: list[tuple[float, float, float, float]] = field(default_factory=list)
    walls: list[tuple[float, float, float, float]] = field(default_factory=list)
    headings: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)


def millimetres(costs_m: np.ndarray) -> np.ndarray:
    """Costs in metres -> integer millimetres (as float64), the GTSPLIB files' unit."""
    return np.rint(np.asarray(costs_m) * MM_PER_M)
