"""The cost matrix as the numba searches (alns, memetic) read it: int32 when exact.

Integral costs that fit in 32 bits (the GTSPLIB matrices) are stored as int32: half the cache
footprint of the hot loops' reads, as the C++ GLNS stores its matrix.  Sums are taken in int64
(numba widens) or float64, both exact for such values, so every comparison, and hence every
tour, is the same as with the float64 matrix.  Other costs stay float64.
"""

from __future__ import annotations

import numpy as np

INT32_MAX = 2**31 - 1


def compact_costs(costs: np.ndarray) -> np.ndarray:
    """``costs`` as int32 when every cost is an integer that fits, else as float64."""
    costs = np.ascontiguousarray(costs, dtype=np.float64)
    if costs.size and costs.max() <= INT32_MAX and np.array_equal(costs, np.rint(costs)):
        return costs.astype(np.int32)
    return costs
