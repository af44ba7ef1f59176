"""The deadline of one exact solve, and what its steps have cost so far.

HiGHS takes a time limit, but most of the solve is numpy and numba work that cannot be
interrupted once started (a pass over the n^2 / 2 edges of a 1,000-vertex instance, a max-flow
batch, a local-search round): measured on 200dsj1000 and 217vm1084, such steps overran a
0.05 s limit by 0.1-0.3 s.  So every such step runs only if the clock says it fits:
:meth:`Clock.check` raises :class:`OutOfTime` when a step of the expected length would end past
the deadline.  Expected lengths come from the same step measured earlier in the solve (work
units times the slowest rate seen in this solve, or in this process when this solve has not
run the step yet), with a margin; a step never measured gets the caller's fallback.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

MARGIN = 1.5  # expected time = MARGIN * work * rate


class OutOfTime(Exception):
    """The deadline passed, or the next step would end past it."""


class Clock:
    """A ``time.perf_counter()`` deadline (None: no limit) and the rates of the steps run."""

    def __init__(self, deadline: float | None):
        self.deadline = deadline
        self.rates: dict[str, float] = {}  # of each step: see record()
        self.basis: dict[str, float] = {}  # the work those rates were measured on
        self.last: dict[str, float] = {}  # the latest (of batches: the largest batch)
        self.spent: dict[str, float] = {}  # seconds measured in all

    @property
    def limited(self) -> bool:
        return self.deadline is not None

    def left(self) -> float:
        """Seconds to the deadline (negative past it; inf without one)."""
        return math.inf if self.deadline is None else self.deadline - time.perf_counter()

    def fits(self, seconds: float) -> bool:
        """True if a step of ``seconds`` started now ends before the deadline."""
        return self.deadline is None or time.perf_counter() + seconds < self.deadline

    def check(self, seconds: float = 0.0) -> None:
        """Raise :class:`OutOfTime` unless a step of ``seconds`` still fits."""
        if not self.fits(seconds):
            raise OutOfTime

    def rate(self, step: str) -> float | None:
        """Seconds per work unit of ``step`` (None if never measured): the slowest of the
        measurements on the most work (see :meth:`record`)."""
        return self.rates.get(step)

    def expect(self, step: str, work: float = 1.0, fallback: float = 0.0) -> float:
        """Expected seconds of ``step`` on ``work`` units (``fallback`` if never measured)."""
        rate = self.rate(step)
        return fallback if rate is None else MARGIN * work * rate

    def record(self, step: str, work: float, seconds: float) -> None:
        """A measurement of ``step``.  One on at least twice the work replaces the rate (a
        small batch's time is mostly call overhead: the first one-step batch of a cheapest
        insertion read 3-6 times the rate of the later ones); one on comparable work (within a
        factor 2) keeps the slower rate; one on far less work is ignored."""
        self.spent[step] = self.spent.get(step, 0.0) + seconds
        rate = seconds / max(work, 1e-12)
        basis = self.basis.get(step, 0.0)
        if work >= 2.0 * basis:
            self.rates[step], self.basis[step] = rate, work
        elif work >= 0.5 * basis:
            self.rates[step] = max(rate, self.rates[step])
            self.basis[step] = max(work, basis)
        self.last[step] = rate

    def run(self, step: str, work: float, fn: Callable[..., T], *args, fallback: float = 0.0, **kwargs) -> T:
        """``fn(*args, **kwargs)`` if it is expected to fit (else :class:`OutOfTime`), timed."""
        if self.deadline is None:
            return fn(*args, **kwargs)
        self.check(self.expect(step, work, fallback))
        began = time.perf_counter()
        out = fn(*args, **kwargs)
        self.record(step, work, time.perf_counter() - began)
        return out

    def batches(
        self,
        step: str,
        run: Callable[[int], float],
        done: Callable[[], bool],
        cost: Callable[[int], float] = float,
        largest: int = 1 << 30,
    ) -> None:
        """Call ``run(size)`` (it returns the work units it did) until ``done()``.  Without a
        deadline one call of size ``largest``; with one, sizes start at 1 and then double up
        to the largest batch expected to take a quarter of the time left at most (``cost``:
        the work units of a batch of a size), and :class:`OutOfTime` is raised before a
        batch that is not expected to fit."""
        size = largest if self.deadline is None else 1
        while not done():
            if self.deadline is None:
                run(size)
                continue
            self.check(self.expect(step, cost(size)))
            began = time.perf_counter()
            work = run(size)
            if work > 0:
                self.record(step, work, time.perf_counter() - began)
            target = 0.25 * self.left()
            size = 1
            while size < largest and self.expect(step, cost(2 * size)) <= target:
                size *= 2
