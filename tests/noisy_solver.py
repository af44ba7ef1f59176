"""A valid solver that prints to stdout everywhere it can (Python and file-descriptor level),
as libraries do (HiGHS' banner, torch warnings): ``solve --json`` must still print one JSON
document.  Used as ``noisy_solver:Noisy`` with this folder on the path."""

from __future__ import annotations

import os

import numpy as np

from gtspbench.solver_api import Solver, SolverOutput


class Noisy(Solver):
    name = "noisy"

    def __init__(self, **options):
        super().__init__(**options)
        print("noise from the constructor")
        os.write(1, b"fd-level noise from the constructor\n")

    def warm_up(self) -> None:
        print("noise from warm-up")

    def _solve(self, instance, budget, seed):
        print("noise from the solve")
        os.write(1, b"fd-level noise from the solve\n")
        return SolverOutput(np.array([int(c[0]) for c in instance.clusters]))
