"""Solvers that mark the phase a sweep is in, for the tests that stop sweeps by signal
(``stop_solvers:Phased`` with this folder on the path).

Each writes an empty file named after the phase (``warm-up``, ``solve-<instance>``) into the
folder ``$GTSPBENCH_STOP_DIR`` when it enters it, so a test knows where the sweep is without
watching a clock.  Option ``slow_warm_up=1`` makes warm-up last 300 s; option ``slow_from=k``
makes the solves of instances with index k and later last 300 s (earlier ones are quick)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from gtspbench.solver_api import Range, Solver, SolverOutput

LONG_S = 300.0  # far beyond any test's patience: only a stop ends it


def _mark(phase: str) -> None:
    folder = os.environ.get("GTSPBENCH_STOP_DIR")
    if folder:
        (Path(folder) / phase).touch()


class Phased(Solver):
    name = "phased"
    option_types = {"slow_warm_up": int, "slow_from": int}
    option_ranges = {"slow_warm_up": Range(0, 1), "slow_from": Range(0, 10_000)}

    def warm_up(self) -> None:
        _mark("warm-up")
        if self.options.get("slow_warm_up"):
            time.sleep(LONG_S)

    def _solve(self, instance, budget, seed):
        _mark(f"solve-{instance.name}")
        if int(instance.name.rsplit("-", 1)[-1]) >= int(self.options.get("slow_from", 10**9)):
            time.sleep(LONG_S)
        return SolverOutput([int(c[0]) for c in instance.clusters])
