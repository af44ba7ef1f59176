"""LKH's main run under a wall-clock deadline.

LKH checks its TIME_LIMIT between trials in CPU seconds of its process, and only after its
ascent; on a machine shared with other work a run of "1 s" took 5 s of wall time.  So a
time-limited run is driven from here, in calls of a few trials each, between which the wall
clock is read:

- the first call does LKH's ascent and one trial, and leaves the ascent's penalties
  (PI_FILE) and the candidate sets (CANDIDATE_FILE) on disk;
- every later call reads them (LKH then skips the ascent) and continues the run from its
  best tour (INITIAL_TOUR_FILE), with a fresh seed, for as many trials as half the remaining
  time allows at the last call's time per trial (its fixed costs included), and at most
  twice as many as the last call;
- a run ends after MAX_TRIALS trials, and a new one starts from LKH's own initial tour,
  until RUNS runs are done or the next trial would not fit before the deadline.

The calls go to the backend's isolated form (elkai in a child process), which kills a call
still running at the deadline (its trials are lost, the best tour so far is kept), so the
deadline holds except for the first call: the ascent cannot be cut short, and without it
there is no tour at all (the harness's hard limit still applies).  Runs do not recombine (POPULATION_SIZE needs all runs in one LKH process):
that is left to untimed runs, which are one LKH call, deterministic per seed.
"""
from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from solvers.lkh.backends import LKHBackend
from solvers.lkh.lkh_text import tour_text
from solvers.lkh.parameters import lkh_seed

MAX_CALL_S = 1.0  # longest call between two looks at the clock


@dataclass
class DeadlineRun:
    """One time-limited LKH solve of ``problem``; ``stats`` says how it was spent."""

    backend: LKHBackend
    params: Mapping[str, Any]       # RUNS and MAX_TRIALS as for one LKH call
    problem: str
    dimension: int
    cost: Callable[[list[int]], float]
    seed: int                       # the harness seed
    clock: Callable[[], float] = time.perf_counter
    stats: dict[str, Any] = field(default_factory=lambda: {"lkh_calls": 0, "lkh_trials": 0,
                                                            "lkh_runs": 0})

    def solve(self, deadline: float) -> list[int] | None:
        """The best tour found by ``deadline`` (on ``clock``), or None if none was."""
        runs, max_trials = int(self.params.get("RUNS", 1)), int(self.params["MAX_TRIALS"])
        best: list[int] | None = None
        with tempfile.TemporaryDirectory(prefix="gtspbench-lkh-") as tmp, \
                self.backend.isolated() as lkh:
            d = Path(tmp)
            fixed = {**self.params, "RUNS": 1, "PI_FILE": d / "pi", "CANDIDATE_FILE": d / "cand"}
            seconds_per_trial: float | None = None  # unknown until the ascent is behind us
            last_trials = 1
            for run in range(runs):
                run_best: list[int] | None = None
                done = 0
                while done < max_trials:
                    calls, left = self.stats["lkh_calls"], deadline - self.clock()
                    if calls > 0 and left <= (seconds_per_trial or 0.0):
                        return best
                    # the ascent and one trial first; then at most twice the last call's
                    # trials (a call's first trial, from its initial tour, is nearly free, so
                    # a short call underrates the time per trial), and half the time left
                    trials = 1 if calls == 0 else min(max_trials - done, 2 * last_trials)
                    if seconds_per_trial is not None:
                        want = min(0.5 * left, MAX_CALL_S) / max(seconds_per_trial, 1e-6)
                        trials = max(1, min(trials, int(want)))
                    params = {**fixed, "MAX_TRIALS": trials,
                              "SEED": lkh_seed(self.seed + calls)}
                    if run_best is not None:
                        (d / "initial.tour").write_text(tour_text(run_best))
                        params["INITIAL_TOUR_FILE"] = d / "initial.tour"
                    t0 = self.clock()
                    wall_limit = None if calls == 0 else max(left, 0.0)
                    tour = lkh.run(params, self.problem, self.dimension, wall_limit)
                    elapsed = self.clock() - t0
                    self.stats["lkh_calls"] += 1
                    if calls == 0:
                        self.stats["ascent_s"] = elapsed
                        self.stats["overran"] = self.clock() > deadline
                    else:
                        seconds_per_trial = elapsed / trials
                    if tour is None:   # killed at the deadline
                        return best
                    self.stats["lkh_trials"] += trials
                    done, last_trials = done + trials, trials
                    # A call's first trial follows only those edges of its initial tour that
                    # are candidate edges, so a call can end worse than it started.
                    if run_best is None or self.cost(tour) < self.cost(run_best):
                        run_best = tour
                    if best is None or self.cost(run_best) < self.cost(best):
                        best = run_best
                self.stats["lkh_runs"] = run + 1
        return best
