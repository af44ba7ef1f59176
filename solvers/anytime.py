"""The best tour so far of an anytime solver under a wall-clock limit, and its trajectory.

Every anytime solver keeps one :class:`Incumbent`: it is offered each tour the search finds
(with its cost), keeps the best, and records ``(seconds since the start, cost)`` of every
new best, the improvement trajectory from which a primal integral is computed.  A tour
offered after the limit does not count: the answer is the best tour *at* the limit, so a
solver with none by then returns ``timeout`` without a tour, however close it came.

:meth:`Incumbent.stop_before` says whether a step the solver expects to take ``seconds``
would end past the limit (the step's length estimated from the ones before it), so that a
search stops *before* a step that would overrun rather than after it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from gtspbench.solver_api import Budget, SolverOutput, Status

MAX_TRAJECTORY = 256  # points kept; beyond it every other inner point is dropped
_EPS = 1e-9


class Incumbent:
    """Best tour so far, its trajectory and the deadline of one timed (or untimed) solve."""

    def __init__(self, budget: Budget, start: float | None = None):
        self.start = time.perf_counter() if start is None else start
        self.time_limit = budget.time_limit
        self.deadline = None if budget.time_limit is None else self.start + budget.time_limit
        self.tour: list[int] | None = None
        self.cost = float("inf")
        self.trajectory: list[tuple[float, float]] = []
        self.late = 0  # improvements found after the limit (not counted)

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def left(self) -> float | None:
        """Seconds to the deadline (negative past it), or None without a time limit."""
        return None if self.deadline is None else self.deadline - time.perf_counter()

    def expired(self) -> bool:
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def stop_before(self, seconds: float) -> bool:
        """True if a step of ``seconds`` started now would end past the deadline."""
        return self.deadline is not None and time.perf_counter() + seconds >= self.deadline

    def offer(self, tour: Sequence[int] | np.ndarray, cost: float, at: float | None = None) -> bool:
        """Keep ``tour`` if it is the best so far and was found by the deadline.

        ``at``: when it was found (``time.perf_counter()``; default now)."""
        now = time.perf_counter() if at is None else at
        if self.tour is not None and not cost < self.cost - _EPS * max(1.0, abs(self.cost)):
            return False
        if self.deadline is not None and now > self.deadline:
            self.late += 1
            return False
        self.tour, self.cost = [int(v) for v in tour], float(cost)
        self.trajectory.append((round(now - self.start, 6), float(cost)))
        if len(self.trajectory) > MAX_TRAJECTORY:
            inner = self.trajectory[1:-1:2]
            self.trajectory = [self.trajectory[0], *inner, self.trajectory[-1]]
        return True

    def metadata(self) -> dict[str, Any]:
        meta: dict[str, Any] = {"trajectory": [list(p) for p in self.trajectory]}
        if self.late:
            meta["late_improvements"] = self.late
        return meta

    def output(self, metadata: dict[str, Any] | None = None, message: str = "") -> SolverOutput:
        """The answer: the best tour by the deadline (``ok``), or ``timeout`` without one."""
        meta = {**(metadata or {}), **self.metadata()}
        if self.tour is None:
            return SolverOutput(None, Status.TIMEOUT, metadata=meta, message=message or "no tour by the time limit")
        return SolverOutput(self.tour, Status.OK, metadata=meta, message=message)
