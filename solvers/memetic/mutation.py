"""The memetic algorithm's mutation: reinsertion of a random stretch (as in GK 2010).

A stretch of 5-30% of the clusters, cut at a random point of the cycle, is put back at a
random other position (never its own: the child always differs), keeping its direction: the
move is safe on asymmetric costs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MIN_FRACTION = 0.05
MAX_FRACTION = 0.3


@njit(cache=True)
def reinsert_segment(parent: np.ndarray) -> np.ndarray:
    """A mutated copy of ``parent``."""
    m = parent.shape[0]
    child = np.empty(m, dtype=np.int64)
    if m < 3:
        child[:] = parent
        return child
    rot = np.random.randint(0, m)
    frac = MIN_FRACTION + (MAX_FRACTION - MIN_FRACTION) * np.random.random()
    length = min(max(1, int(m * frac)), m - 2)
    new_pos = np.random.randint(1, m - length)  # after 1 .. m-length-1 entries of the rest
    # the rotated parent is r[i] = parent[(rot + i) % m]; the stretch is r[:length]
    w = 0
    for i in range(new_pos):
        child[w] = parent[(rot + length + i) % m]
        w += 1
    for i in range(length):
        child[w] = parent[(rot + i) % m]
        w += 1
    for i in range(length + new_pos, m):
        child[w] = parent[(rot + i) % m]
        w += 1
    return child
