"""``pyvrp``: the GTSP as PyVRP's required mutually exclusive client groups, one vehicle.

PyVRP (0.14) visits exactly one client of each required mutually exclusive client group, so
with a single vehicle every cluster becomes a group (a one-vertex cluster a required client)
and a route is a GTSP tour.  PyVRP 0.14's search is an iterated local search with
late-acceptance hill climbing (it replaced the hybrid genetic search of earlier versions).

The route must close on a real vertex: a zero-cost dummy depot would optimise a Hamiltonian
path.  With a depot (the paper's families) it is PyVRP's depot, in one run.  Without one, the
vertices of the smallest cluster each become the depot of one run (that cluster's other
vertices left out) and the budget is split evenly over the runs (under a tight time limit,
over as many as can search: :data:`RUN_SHARE`); the best tour wins.  A single
run with one depot and one vehicle type per vertex of that cluster, and a fixed vehicle cost
above any tour so that one route wins, was tried: PyVRP 0.14 cannot bound the number of routes,
and that model ended worse (22pr107 27901 and 28101 against 27898, 39rat195 859 against 854 at
1 s per 20 clusters, PyVRP's default neighbourhood), since moving the tour to another depot
needs a two-route state.

PyVRP's granular neighbourhood is widened to 30 n/m vertices (:func:`num_neighbours`): its
default of 50 nearest clients sees too few tour vertices when only one in n/m is visited.

Costs are integers in PyVRP: :func:`pyvrp_costs` keeps integral matrices (GTSPLIB) exact and
scales float ones so that the longest arc gets about 1e8-1e9 units.  The arc matrix is used as
given (row = from), so asymmetric costs are supported.

Work limit: PyVRP iterations (:class:`pyvrp.stop.MaxIterations`) in total, split evenly over
the runs, with PyVRP's seed: the same seed and work limit give the same tour.

Under a time limit each run starts from the shared cheapest insertion kernel's tour through its
depot (``initial_solution``), not from PyVRP's own start (a random solution improved by an
exhaustive local search that ran outside PyVRP's MaxRuntime: 23 ms at a 2 ms limit on
n100-m20); a work-limited run keeps PyVRP's own start (at 200 iterations the insertion start
ended 9.9% worse on small-000 in the regression sweep).  That
tour, cluster-optimised, is also the first answer, so a tour exists within a millisecond.
A time limit is a deadline for the whole solve (model building included): the search stops
before an iteration that would end past it, less the time PyVRP takes to return (each
iteration's length estimated from the last few, the first one's and the return's from the
recent runs, :mod:`solvers.rates`), and a run whose set-up (model, neighbourhood), first
iteration and return would not fit is skipped (metadata ``skipped_runs``).  Every new best tour is recorded
with its time (:class:`solvers.anytime.Incumbent`).
"""

from __future__ import annotations

import math
import time
from importlib.metadata import version
from typing import Any

import numpy as np
from pyvrp import (
    IteratedLocalSearchParams,
    Model,
    ProblemData,
    Solution,
    SolveParams,
    solve,
)
from pyvrp.constants import MAX_VALUE
from pyvrp.IteratedLocalSearch import IteratedLocalSearchCallbacks
from pyvrp.search import NeighbourhoodParams
from pyvrp.stop import MaxIterations, MultipleCriteria, StoppingCriterion

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Range, Solver, SolverOutput, Status
from solvers.anytime import Incumbent
from solvers.costs import integer_costs
from solvers.kernels import cheapest_insertion_tour, cluster_optimise
from solvers.rates import RecentRate

# Float matrices: the largest power of ten that keeps the longest arc at most this many units.
MAX_SCALED_ARC = 1e9
# Iterations used when the budget gives neither a time nor a work limit.
DEFAULT_ITERATIONS = 10_000
# Granular neighbourhood: this many neighbours per vertex of a mean cluster (see num_neighbours).
NEIGHBOURS_PER_CLUSTER_VERTEX = 30
PYVRP_DEFAULT_NEIGHBOURS = 50
# Seconds per n^2 that the model and neighbourhood take (the median of the last few runs; the
# warm-up sets it): predicts whether a run's set-up fits what is left of a time limit.
_SETUP_RATE = RecentRate(1.5e-6)
# Seconds per n^2 of the first iteration from the insertion tour (it finds a new best, and
# PyVRP then searches it exhaustively: about 3 ms at n = 200, three times a later iteration).
_FIRST_ITERATION_RATE = RecentRate(8e-8)
# Seconds per n x neighbours from the stopping check to PyVRP's return (freeing its search:
# 1.2 ms at n = 100, 2.6 ms at n = 200, both with about 150 neighbours).
_RETURN_RATE = RecentRate(9e-8)


def num_neighbours(instance: Instance) -> int:
    """PyVRP's neighbourhood size for the GTSP: proportional to the mean cluster size.

    PyVRP's default (50 nearest clients) suits routing, where every client is visited; here
    only one vertex in n/m is, so 50 clients hold about 50 m/n tour vertices (10 at n/m = 5)
    and the moves that matter go unseen.  Measured at 1 s per 20 clusters, seed 0, on a loaded
    machine (a sweep over the option num_neighbours, in session 1): mean gap on n200-m40 0-4 11.8 % (50) -> 5.2 %
    (20 n/m) -> 2.1 % (30 n/m); on n150-m30 0-4 5.6 % -> 0.25 % (30 n/m).  All vertices did as
    well at n <= 200 but worse on 89pcb442 and 200dsj1000 (fewer iterations, and its first
    local search overran the time limit).
    """
    return max(PYVRP_DEFAULT_NEIGHBOURS, math.ceil(NEIGHBOURS_PER_CLUSTER_VERTEX * instance.n / instance.m))


def pyvrp_costs(costs: np.ndarray) -> tuple[np.ndarray, float]:
    """PyVRP's int64 arc matrix and scale (:func:`solvers.costs.integer_costs`), checked
    against PyVRP's largest value."""
    int_costs, scale = integer_costs(costs, MAX_SCALED_ARC)
    if int_costs.size and int_costs.max() > MAX_VALUE:
        raise ConfigError(f"pyvrp: arc {costs.max():g} exceeds PyVRP's largest value {MAX_VALUE}")
    return int_costs, scale


def group_model(instance: Instance, depot: int, int_costs: np.ndarray) -> tuple[ProblemData, np.ndarray]:
    """PyVRP data for the tours through ``depot``: one vehicle, one group per other cluster.

    Returns the data and the instance vertex of each PyVRP client (client index -> vertex).
    PyVRP's locations are the instance's vertices, so the arc matrix is passed whole.
    """
    model = Model()
    coords = instance.coords if instance.coords is not None else np.zeros((instance.n, 2))
    locations = [model.add_location(float(x), float(y)) for x, y in coords]
    start = model.add_depot(locations[depot], name=str(depot))
    model.add_vehicle_type(num_available=1, start_depot=start, end_depot=start)
    client_vertex: list[int] = []
    for c, members in enumerate(instance.clusters):
        if c == instance.cluster_of[depot]:
            continue
        if len(members) == 1:
            model.add_client(locations[int(members[0])], name=str(members[0]))
        else:
            group = model.add_client_group(required=True, name=str(c))
            assert group.mutually_exclusive  # the only kind PyVRP 0.14 has: exactly one visit
            for v in members:
                model.add_client(locations[int(v)], required=False, group=group, name=str(v))
        client_vertex.extend(int(v) for v in members)
    # pyvrp's stubs type a matrix as ndarray[int] (int as its shape)
    data = model.data().replace(distance_matrices=[int_costs], duration_matrices=[np.zeros_like(int_costs)])  # type: ignore[list-item]
    return data, np.asarray(client_vertex, dtype=np.int64)


def read_tour(solution: Solution, depot: int, client_vertex: np.ndarray) -> list[int]:
    """The depot, then the vertices of the solution's one route in visiting order."""
    if not (solution.is_feasible() and solution.is_complete()):
        raise RuntimeError(f"PyVRP returned an infeasible solution ({solution.num_missing_groups()} groups missing)")
    routes = solution.routes()
    if len(routes) != 1:
        raise RuntimeError(f"expected one route, PyVRP returned {len(routes)}")
    return [depot] + [int(client_vertex[a.idx]) for a in routes[0] if a.is_client()]


# Seconds kept free after PyVRP's return for reading its tour, validating and recording it.
AFTER_RETURN_S = 0.0007
# A run through one more depot is made only if every run then gets this many times its
# predicted set-up, first iteration and return (at 20 ms, 30ch150's two runs each got 9.5 ms,
# set up in 7 ms, and ended without a single iteration).
RUN_SHARE = 2.0


class _Deadline:
    """PyVRP stopping criterion: stop before an iteration that would end past ``deadline``
    (the next iteration is taken to last as long as the longest of the last few; the first,
    as ``first_iteration`` predicts)."""

    def __init__(self, incumbent: Incumbent, first_iteration: float):
        self.incumbent = incumbent
        self.first_iteration = first_iteration
        self.first: float | None = None  # when PyVRP first asked: its set-up ended
        self.last: float | None = None
        self.recent: list[float] = []
        self.first_step: float | None = None  # how long the first iteration took

    def __call__(self, best_cost: float) -> bool:
        now = time.perf_counter()
        if self.first is None:
            self.first = now
        if self.last is not None:
            self.recent = [*self.recent[-4:], now - self.last]
            if self.first_step is None:
                self.first_step = self.recent[-1]
        self.last = now
        return self.incumbent.stop_before(max(self.recent, default=self.first_iteration))


class _OnBest(IteratedLocalSearchCallbacks):
    """Offers each new best PyVRP solution to the incumbent, with the time it was found."""

    def __init__(self, incumbent: Incumbent, instance: Instance, depot: int, client_vertex: np.ndarray):
        self.incumbent, self.instance = incumbent, instance
        self.depot, self.client_vertex = depot, client_vertex

    def on_best(self, best: Solution) -> None:
        if best.is_feasible() and best.is_complete():
            tour = read_tour(best, self.depot, self.client_vertex)
            self.incumbent.offer(tour, self.instance.tour_cost(tour))


def initial_solution(instance: Instance, data: ProblemData, depot: int, client_vertex: np.ndarray) -> Solution:
    """The cheapest insertion kernel's tour from ``depot`` as a PyVRP solution."""
    ptr, verts = instance.cluster_csr
    tour = cheapest_insertion_tour(depot, instance.costs, instance.cluster_of, ptr, verts)
    client = {int(v): i for i, v in enumerate(client_vertex)}
    return Solution(data, [[client[int(v)] for v in tour if int(v) != depot]])


class PyVRPSolver(Solver):
    """PyVRP's iterated local search with one vehicle and one client group per cluster.

    Options: ``default_iterations`` (iterations when the budget has no limit; default 10000),
    ``num_neighbours`` (PyVRP's granular neighbourhood size; default :func:`num_neighbours`).
    """

    name = "pyvrp"
    version = "2"
    capabilities = Capabilities(asymmetric=True, deterministic=True)
    option_types = {"default_iterations": int, "num_neighbours": int}
    option_ranges = {"default_iterations": Range(1, 100_000_000), "num_neighbours": Range(1, 1000)}
    seed_range = Range(0, 2**32 - 1)  # PyVRP's RandomNumberGenerator takes a 32-bit seed

    def warm_up(self) -> None:
        from gtspbench.instances.families import generate

        super().warm_up()  # compiles the kernels
        self._solve(generate("n100-m20", 0), Budget(time_limit=0.05), 0)  # sets _SETUP_RATE

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        started = time.perf_counter()
        if instance.depot is not None:
            depots = [int(instance.depot)]
        else:
            depots = [int(v) for v in instance.clusters[int(np.argmin(instance.cluster_sizes))]]
        meta: dict[str, Any] = {
            "pyvrp_version": version("pyvrp"),
            "depots": depots,
            "route_starts": "depot" if instance.depot is not None else "smallest_cluster",
        }
        if instance.m == 1:  # one cluster: any of its vertices is the tour
            return SolverOutput([depots[0]], Status.OK, metadata=meta)

        int_costs, scale = pyvrp_costs(instance.costs)
        neighbours = int(self.options.get("num_neighbours") or num_neighbours(instance))
        params = SolveParams(neighbourhood=NeighbourhoodParams(num_neighbours=neighbours))
        meta.update(cost_scale=scale, max_rounding_error=instance.m * 0.5 / scale, num_neighbours=neighbours)
        iterations = budget.work_limit
        if iterations is None and budget.time_limit is None:
            iterations = int(self.options.get("default_iterations", DEFAULT_ITERATIONS))
        best = Incumbent(budget, started)
        ptr, verts = instance.cluster_csr
        first, first_cost = cluster_optimise(
            instance.cluster_of[cheapest_insertion_tour(depots[0], instance.costs, instance.cluster_of, ptr, verts)],
            instance.costs,
            ptr,
            verts,
        )
        best.offer(first, first_cost)

        runs, skipped = [], 0
        first_iteration = _FIRST_ITERATION_RATE.predict(instance.n**2)
        finish = _RETURN_RATE.predict(instance.n * neighbours) + AFTER_RETURN_S
        for i, depot in enumerate(depots):
            run_cost = _SETUP_RATE.predict(instance.n**2) + first_iteration + finish
            if best.stop_before(run_cost):
                skipped = len(depots) - i
                break
            criteria: list[StoppingCriterion] = []
            if iterations is not None:  # even split, the remainder to the first runs
                share = iterations // len(depots) + (i < iterations % len(depots))
                criteria.append(MaxIterations(max(1, share)))
            setup = time.perf_counter()
            data, client_vertex = group_model(instance, depot, int_costs)
            if best.deadline is not None:
                # what is left, over the runs left, but over no more runs than can each have
                # RUN_SHARE x their set-up, first iteration and return: fewer runs that
                # search rather than many that only set up (the later ones are skipped)
                left = best.left() or 0.0
                runs_left = min(len(depots) - i, max(1, int(left // (RUN_SHARE * run_cost))))
                run_clock = Incumbent(Budget(left / runs_left))
                # PyVRP's return, reading its tour and validation come after its last
                # iteration: kept free before the deadline
                assert run_clock.deadline is not None and best.deadline is not None  # both timed
                run_clock.deadline = min(run_clock.deadline, best.deadline - finish)
                criteria.append(_Deadline(run_clock, first_iteration))
            stop = criteria[0] if len(criteria) == 1 else MultipleCriteria(criteria)
            # a timed run starts from the insertion tour; an untimed one keeps PyVRP's own start
            init = initial_solution(instance, data, depot, client_vertex) if best.deadline is not None else None
            callbacks = _OnBest(best, instance, depot, client_vertex)
            run_params = SolveParams(
                ils=IteratedLocalSearchParams(callbacks=callbacks), neighbourhood=params.neighbourhood
            )
            result = solve(
                data, stop, seed=seed, collect_stats=False, display=False, params=run_params, initial_solution=init
            )
            returned = time.perf_counter()
            clock = criteria[-1]
            if isinstance(clock, _Deadline) and clock.first is not None and clock.last is not None:
                _SETUP_RATE.observe(clock.first - setup, instance.n**2)  # set-up ended there
                _RETURN_RATE.observe(returned - clock.last, instance.n * neighbours)
                if clock.first_step is not None:
                    _FIRST_ITERATION_RATE.observe(clock.first_step, instance.n**2)
            tour = read_tour(result.best, depot, client_vertex)
            best.offer(tour, instance.tour_cost(tour))
            runs.append(
                {
                    "depot": depot,
                    "iterations": result.num_iterations,
                    "runtime_s": result.runtime,
                    "cost_scaled": int(result.best.distance()),
                }
            )
        meta.update(runs=runs, skipped_runs=skipped)
        return best.output(meta)
