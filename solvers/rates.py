"""A solver's learned time per unit of work, to predict whether a step fits a time limit.

A step's wall time on a shared machine is sometimes many times its usual (the process waited
for a core), so the prediction is the median of the last few observations, never the latest
alone: one preempted model build must not make every later solve skip its search.
"""

from __future__ import annotations

import statistics
from collections import deque


class RecentRate:
    """Seconds per unit (e.g. per n^2), the median of the last ``keep`` observations."""

    def __init__(self, initial: float, keep: int = 5):
        self.initial = initial
        self.seen: deque[float] = deque(maxlen=keep)

    def observe(self, seconds: float, units: float) -> None:
        if units > 0 and seconds >= 0:
            self.seen.append(seconds / units)

    def predict(self, units: float) -> float:
        rate = statistics.median(self.seen) if self.seen else self.initial
        return rate * units
