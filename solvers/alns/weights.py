"""The adaptive operator weights of GLNS: one roulette per operator family and phase.

Operators are rows of one table (kind, value) in three consecutive blocks: removals,
insertions, noises (``offsets`` = block bounds).  Weights, scores and counts are
(3 phases, operators) arrays.  A trial scores ``100 max(gain, 0) / cost`` for each of the three
operators it used; after each cold trial a weight moves half-way (epsilon) to its mean score.
"""

from __future__ import annotations

import numpy as np

from solvers.alns.insertion import CHEAPEST, RANDPDF
from solvers.alns.removal import DISTANCE, SEGMENT, WORST
from solvers.kernels.jit import allocation_free

EARLY, MID, LATE = 0, 1, 2
REMOVAL_POWERS = (-0.5, 0.0, 0.5, 1.0, 10.0)
INSERTION_POWERS = (-10.0, -1.0, -0.5, 0.0, 0.5, 1.0, 10.0)
NOISES = (0.0, 0.25, 0.75)


def operator_table(use_cheapest: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kinds, values, offsets) of GLNS's operators.  Distance removal uses the removal
    powers negated and without 0 (uniform would duplicate worst removal with power 0)."""
    rows = [(DISTANCE, -p) for p in REMOVAL_POWERS if p != 0.0]
    rows += [(WORST, p) for p in REMOVAL_POWERS] + [(SEGMENT, 0.0)]
    n_removals = len(rows)
    rows += [(RANDPDF, p) for p in INSERTION_POWERS] + ([(CHEAPEST, 0.0)] if use_cheapest else [])
    n_insertions = len(rows) - n_removals
    rows += [(0, v) for v in NOISES]
    kinds = np.array([r[0] for r in rows], dtype=np.int64)
    values = np.array([r[1] for r in rows], dtype=np.float64)
    offsets = np.array([0, n_removals, n_removals + n_insertions, len(rows)], dtype=np.int64)
    return kinds, values, offsets


@allocation_free(inline=True)
def record(scores: np.ndarray, counts: np.ndarray, phase: int, op: int, score: float) -> None:
    scores[phase, op] += score
    counts[phase, op] += 1


@allocation_free
def update_weights(weights: np.ndarray, scores: np.ndarray, counts: np.ndarray, epsilon: float) -> None:
    """Move each used operator's weight towards its mean score; reset scores and counts."""
    for ph in range(weights.shape[0]):
        for op in range(weights.shape[1]):
            if counts[ph, op] > 0:
                weights[ph, op] = epsilon * scores[ph, op] / counts[ph, op] + (1.0 - epsilon) * weights[ph, op]
            scores[ph, op] = 0.0
            counts[ph, op] = 0
