"""``alns``: GLNS (Smith and Imeson 2017), the adaptive large neighbourhood search for the
GTSP, with every hot loop compiled by numba.

Options: ``mode`` ("fast", "default", "slow"; GLNS's settings) and any field of
:class:`solvers.alns.modes.Parameters` by name (``num_iterations`` per cluster, as in GLNS).
Work limit: the total number of iterations (removal + insertion trials) over all trials.
Time limit: ``Budget.time_limit``, else GLNS's ``max_time`` of the mode.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Range, Solver, SolverOutput, Status, warm_up_instance
from solvers.alns.modes import Parameters, parameters
from solvers.alns.search import run_search
from solvers.anytime import Incumbent


class ALNSSolver(Solver):
    """GLNS in numba; deterministic given the seed and a work limit."""

    name = "alns"
    version = "1"
    capabilities = Capabilities(asymmetric=True, deterministic=True)
    # ``mode`` and any field of Parameters by name, typed as the field
    option_types = {
        f.name: {"str": str, "int": int, "float": float, "bool": bool}[str(f.type)] for f in fields(Parameters)
    }
    # iteration counts and trials of at least one (0 divided by zero or left every tour
    # unbuilt), probabilities and fractions in [0, 1] (the acceptance share above 0: it divides)
    option_ranges = {
        "num_iterations": Range(0.01, 1e6),
        "cold_trials": Range(1, 10_000),
        "warm_trials": Range(0, 10_000),
        "max_time": Range(0.001, 1e6),
        "prob_reopt": Range(0.0, 1.0),
        "latest_improvement": Range(1.0, 1e12),
        "first_improvement": Range(1.0, 1e12),
        "max_removals": Range(1, 100_000),
        "min_removals": Range(1, 100_000),
        "accept_percentage": Range(1e-6, 1.0),
        "prob_accept": Range(0.0, 1.0),
        "epsilon": Range(0.0, 1.0),
    }

    def __init__(self, **options: Any):
        super().__init__(**options)
        rest = dict(options)
        try:
            parameters(rest.pop("mode", "default"), 20, **rest)
        except ValueError as exc:
            raise ConfigError(f"alns: {exc}") from None

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the kernels for float and for integral costs
        (int32: :func:`solvers.kernels.matrix.compact_costs`)."""
        for integral in (False, True):
            self._solve(warm_up_instance(integral=integral), Budget(work_limit=200), 0)

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        options = dict(self.options)
        mode = options.pop("mode", "default")
        params = parameters(mode, instance.m, **options)
        if instance.m == 1:  # every one-vertex tour costs 0
            return SolverOutput([int(instance.clusters[0][0])], Status.OK, metadata={"mode": mode, "iterations": 0})
        time_limit = params.max_time if budget.time_limit is None else budget.time_limit
        incumbent = Incumbent(budget)
        result = run_search(instance, params, seed, time_limit - incumbent.elapsed(), budget.work_limit, incumbent)
        return incumbent.output(
            {
                "mode": mode,
                "iterations": result.iterations,
                "cold_trials_started": result.cold_trials_started,
                "stopped_by": result.stopped_by,
            }
        )
