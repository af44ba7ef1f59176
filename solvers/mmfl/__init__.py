"""MMFL (multimodal fused learning) for the GTSP in torch, and its ablations ``mmfl-nofusion``
and ``pomo``: model, multi-start decoder, REINFORCE trainer, committed checkpoints, solvers."""

from solvers.mmfl.solver import MMFLNoFusionSolver, MMFLSolver, POMOSolver

__all__ = ["MMFLNoFusionSolver", "MMFLSolver", "POMOSolver"]
