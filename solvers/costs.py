"""Integer arc costs for the solvers that need them (OR-Tools, PyVRP): one rule, one place.

``round(costs * scale)``, with scale 1 when every cost is already an integer that fits (the
GTSPLIB matrices: exact), otherwise the largest power of ten that keeps the longest arc at
most ``max_arc`` units.  Each arc is then off by at most ``0.5 / scale``; the tour's cost is
recomputed in float by the core in any case.
"""

from __future__ import annotations

import math

import numpy as np

from gtspbench.errors import ConfigError

INT64_TOUR_LIMIT = 2.0**62  # a tour of n arcs must stay far below int64's range


def integer_costs(costs: np.ndarray, max_arc: float, scale: float | None = None) -> tuple[np.ndarray, float]:
    """The int64 matrix and the scale used (``scale`` given: that one, checked)."""
    longest = float(costs.max()) if costs.size else 0.0
    if scale is None:
        if longest == 0.0 or (np.array_equal(costs, np.round(costs)) and longest <= max_arc):
            scale = 1.0
        else:
            scale = 10.0 ** math.floor(math.log10(max_arc / longest))
    if scale <= 0 or longest * scale * costs.shape[0] >= INT64_TOUR_LIMIT:
        raise ConfigError(f"cost scale {scale:g} is not positive or overflows int64 tour costs")
    return np.rint(costs * scale).astype(np.int64), float(scale)


def rounding_error_bound(costs: np.ndarray, int_costs: np.ndarray, scale: float, arcs: int) -> float:
    """The most by which a tour of ``arcs`` arcs can differ in cost between the float and the
    scaled integer matrix: ``arcs`` times the largest per-arc rounding error (0 when exact)."""
    return arcs * float(np.max(np.abs(int_costs / scale - costs)))
