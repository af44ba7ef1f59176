"""LKH's main run under a wall-clock deadline.

LKH checks its TIME_LIMIT between trials in CPU seconds of its process, and only after its
ascent; on a machine shared with other work a run of "1 s" took 5 s of wall time.  So a
time-limited run is one LKH call, exactly as without a limit (RUNS, MAX_TRIALS,
POPULATION_SIZE and all), made through the backend's isolated form (elkai in a child
process), which kills the call at the deadline.  Nothing found is lost to the kill: with
OUTPUT_TOUR_FILE = ``best.$.tour`` LKH writes every tour that improves on its best so far to
a file of its own, named after the tour's cost, and the best such file that was written in
full is the answer.  A run whose ascent and first trial do not fit before the deadline has
no tour.  An ``initial_tour`` is written beside LKH's files as its INITIAL_TOUR_FILE (the
backend's isolated form keeps it from any later call).  ``child_cpu_s`` is the CPU its child
used (a backend's ``cpu_s``, counted once the child is killed): the worker's clocks do not see
a child that the zygote forked.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gtspbench.run.scratch import scratch_dir
from solvers.lkh.backends import LKHBackend, LKHRunner
from solvers.lkh.lkh_text import read_tour_section, tour_text

OUTPUT_TOUR_PATTERN = "best.$.tour"  # LKH replaces $ with the tour's cost
INITIAL_TOUR_NAME = "initial.tour"  # not one of OUTPUT_TOUR_PATTERN's
_WRITTEN = OUTPUT_TOUR_PATTERN.replace("$", "*")


def written_tours(directory: Path, dimension: int) -> list[tuple[float, list[int]]]:
    """Every complete tour LKH wrote, with the ``time.time()`` it was written, oldest first."""
    out = []
    for path in directory.glob(_WRITTEN):
        try:
            out.append((path.stat().st_mtime, read_tour_section(path.read_text(), dimension)))
        except (ValueError, OSError):
            continue
    return sorted(out, key=lambda item: item[0])


def best_written_tour(directory: Path, dimension: int) -> list[int] | None:
    """The cheapest complete tour among LKH's ``best.<cost>.tour`` files, or None.

    The newest file may have been cut short by the kill; such a file is skipped."""
    files = sorted(directory.glob(_WRITTEN), key=lambda p: int(p.name.split(".")[1]))
    for path in files:
        try:
            return read_tour_section(path.read_text(), dimension)
        except ValueError:
            continue
    return None


@dataclass
class IsolatedCalls:
    """Calls through a backend's isolated form (elkai in a child, killed at each call's wall
    limit), with ``child_cpu_s``: the CPU its children used, which the worker's clocks do not
    see (added when a child closes, also when a call raised)."""

    backend: LKHBackend
    child_cpu_s: float = field(default=0.0, kw_only=True)

    @contextmanager
    def isolated(self) -> Iterator[LKHRunner]:
        """The backend's isolated form; the child is killed on the way out."""
        lkh, before = None, 0.0
        try:
            with self.backend.isolated() as lkh:
                before = getattr(lkh, "cpu_s", 0.0)
                yield lkh
        finally:
            self.child_cpu_s += getattr(lkh, "cpu_s", 0.0) - before


@dataclass
class DeadlineRun(IsolatedCalls):
    """One time-limited LKH solve of ``problem``; ``stats`` says how it ended."""

    params: Mapping[str, Any]
    problem: str
    dimension: int
    stats: dict[str, Any] = field(default_factory=dict)
    # with ``keep_history``: (time.perf_counter() when written, tour) of every tour LKH wrote
    keep_history: bool = False
    history: list[tuple[float, list[int]]] = field(default_factory=list)
    initial_tour: list[int] | None = None  # 0-based nodes LKH's first trial starts from

    def solve(self, seconds: float) -> list[int] | None:
        """The best tour LKH found within ``seconds`` of wall-clock time, or None."""
        deadline = time.monotonic() + seconds  # taking a child and a scratch folder count too
        with scratch_dir("lkh") as d, self.isolated() as lkh:
            params = {**self.params, "OUTPUT_TOUR_FILE": d / OUTPUT_TOUR_PATTERN}
            if self.initial_tour is not None:
                (d / INITIAL_TOUR_NAME).write_text(tour_text(self.initial_tour))
                params["INITIAL_TOUR_FILE"] = d / INITIAL_TOUR_NAME
            tour = lkh.run(params, self.problem, self.dimension, max(deadline - time.monotonic(), 0.0))
            self.stats["stopped_at_deadline"] = tour is None
            self.stats["improvements_written"] = len(list(d.glob(_WRITTEN)))
            if self.keep_history:
                offset = time.perf_counter() - time.time()
                self.history = [(at + offset, t) for at, t in written_tours(d, self.dimension)]
            return tour if tour is not None else best_written_tour(d, self.dimension)
