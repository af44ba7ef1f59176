"""GLKH's post-optimisation: alternate LKH on the chosen vertices (a TSP/ATSP of m nodes) and
cluster optimisation (best vertex per cluster for the fixed order) while either improves.

Costs are compared in float64 on the instance; LKH sees the m x m sub-matrix scaled to
integers (:mod:`solvers.lkh.scaling`), listed in the current tour's order, with
``OPTIMUM`` set to the current tour's integer cost so that LKH stops once it finds it again.
Under a time limit each step starts only if it is predicted to end in time: LKH's calls are
killed at the deadline by the backend, and cluster optimisation, which cannot be stopped, is
predicted from its work (``min |C| * sum |C_i| |C_i+1|`` steps: 40 ms on 10C1k.0, whose
clusters hold 100 vertices, at 4e-9 s a step on a loaded 2-core machine).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gtspbench.instance import Instance
from solvers.kernels import cluster_optimise
from solvers.lkh.backends import LKHRunner
from solvers.lkh.lkh_text import problem_text
from solvers.lkh.scaling import choose_scaling

# Seconds per step of cluster optimisation: 2.5 times the rate measured above.
COPT_SECONDS_PER_STEP = 1e-8


def cluster_optimisation_seconds(order: np.ndarray, sizes: np.ndarray) -> float:
    """Predicted seconds of :func:`cluster_optimise` for the cyclic cluster ``order``."""
    s = sizes[order].astype(np.float64)
    return COPT_SECONDS_PER_STEP * float(s.min() * (s @ np.roll(s, -1)))


def _improves(cost: float, best: float) -> bool:
    """Strictly better beyond float noise (sums of the same arcs in another order)."""
    return cost < best - 1e-12 * max(1.0, abs(best))


@dataclass
class PostOptimiser:
    """Runs the alternation for one instance with one backend and LKH settings."""

    instance: Instance
    backend: LKHRunner
    max_trials: int
    precision: int
    seed: int
    time_left: Callable[[], float | None]
    stats: dict[str, int] = field(
        default_factory=lambda: {"kopt_improvements": 0, "copt_improvements": 0, "kopt_calls": 0}
    )

    def kopt(self, tour: np.ndarray) -> np.ndarray | None:
        """LKH on the tour's vertices; the new order, or None if LKH found no tour in time."""
        sub = self.instance.costs[np.ix_(tour, tour)]
        scaling = choose_scaling(sub, 1, self.precision)
        w = scaling.weights(sub)
        current = int(w[np.arange(len(tour)), np.roll(np.arange(len(tour)), -1)].sum())
        params: dict[str, object] = {
            "RUNS": 1,
            "MAX_TRIALS": self.max_trials,
            "PRECISION": scaling.precision,
            "SEED": self.seed,
            "OPTIMUM": current,
        }
        left = self.time_left()
        if left is not None:
            params["TIME_LIMIT"] = f"{max(left, 1e-3):.3f}"
        self.stats["kopt_calls"] += 1
        order = self.backend.run(params, problem_text(w, self.instance.is_symmetric), len(tour), left)
        return None if order is None else tour[np.asarray(order)]

    def run(self, tour: np.ndarray) -> np.ndarray:
        inst = self.instance
        ptr, verts = inst.cluster_csr
        best, best_cost = tour, inst.tour_cost(tour)
        first = True
        while True:
            improved = False
            left = self.time_left()
            if inst.m >= 3 and (left is None or left > 0):
                cand = self.kopt(best)
                if cand is not None and _improves(inst.tour_cost(cand), best_cost):
                    best, best_cost = cand, inst.tour_cost(cand)
                    self.stats["kopt_improvements"] += 1
                    improved = True
            if not improved and not first:
                break
            first = False
            left = self.time_left()
            order = inst.cluster_of[best]
            if left is not None and left < cluster_optimisation_seconds(order, inst.cluster_sizes):
                break
            cand, _ = cluster_optimise(order, inst.costs, ptr, verts)
            cost = inst.tour_cost(cand)
            if not _improves(cost, best_cost):
                break
            best, best_cost = cand, cost
            self.stats["copt_improvements"] += 1
        return best
