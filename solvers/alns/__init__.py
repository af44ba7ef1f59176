"""GLNS-style adaptive large neighbourhood search (the ``alns`` solver)."""

from solvers.alns.solver import ALNSSolver

__all__ = ["ALNSSolver"]
