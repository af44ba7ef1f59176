"""Exact GTSP solver: branch-and-cut with HiGHS (see :mod:`solvers.exact.solver`)."""

from solvers.exact.solver import ExactSolver

__all__ = ["ExactSolver"]
