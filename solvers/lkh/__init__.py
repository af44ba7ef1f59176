"""The ``lkh`` solver: LKH-3 on the Noon-Bean GTSP-to-ATSP transformation (GLKH's method)."""

from solvers.lkh.solver import LKHSolver

__all__ = ["LKHSolver"]
