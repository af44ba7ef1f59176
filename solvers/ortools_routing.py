"""``ortools``: the OR-Tools routing library on the GTSP (one disjunction per cluster).

The model (see /work/shared/notes/solver-facts.md):

- one mandatory ``AddDisjunction`` per cluster (no penalty, max_cardinality 1), so exactly one
  vertex of every cluster is visited;
- the route is closed on a real vertex, never on a zero-cost dummy depot (that would optimise a
  Hamiltonian path).  With a depot the depot is the routing depot.  Without one, every vertex of
  the smallest cluster is the start and end of a vehicle of its own and at most one vehicle may
  be active: the active vehicle's start is that cluster's vertex, so the cluster gets no
  disjunction (start/end nodes cannot be in one) and is covered by the vehicle choice.  Empty
  routes cost 0 (a start->end arc on the same vertex);
- arc costs are the float matrix scaled by ``cost_scale`` and rounded to int64
  (:func:`solvers.costs.integer_costs`); the tour's float cost is recomputed by the core.

Work limit: OR-Tools' ``solution_limit``, the number of solutions the search accepts (the first
one included).  The routing solver has no seed, so with a work limit the tour is the same on
every run and the seed is ignored; with a time limit it depends on the machine.

Under a time limit the model build counts: OR-Tools gets what is left, less a margin for
reading its tour back (``FINISH_MARGIN``), and a search that would not fit is not started.
The first tour of a timed run is the shared cheapest insertion kernel's (a tour within a
millisecond, and OR-Tools' starting assignment instead of its first-solution strategy);
every new best OR-Tools accepts is recorded with its time (metadata ``trajectory``).  A timed
run whose model build (predicted from the recent builds' time per n^2) would not fit returns
its first tour.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.solver_api import Budget, Capabilities, Range, Solver, SolverOutput, Status
from solvers.anytime import Incumbent
from solvers.costs import integer_costs, rounding_error_bound
from solvers.kernels import cheapest_insertion_tour
from solvers.rates import RecentRate

# GUIDED_LOCAL_SEARCH never stops on its own: the time limit used when the budget gives none.
DEFAULT_TIME_LIMIT_S = 10.0
# Auto scale (solvers.costs): the longest arc becomes at most this many integer units.
MAX_SCALED_ARC = 1e7
# Seconds kept back from OR-Tools' own limit, for reading the tour and returning: a fraction
# of what is left, at least FINISH_FLOOR_S.
FINISH_MARGIN = 0.05
FINISH_FLOOR_S = 0.0005
# Seconds per n^2 that building the routing model takes (the median of the last few builds;
# the warm-up sets it): a timed run that could not build its model in time returns its first tour.
_BUILD_RATE = RecentRate(5e-7)


def _enum_value(enum: Any, name: str, option: str) -> int:
    try:
        return getattr(enum, str(name).upper())
    except AttributeError:
        known = ", ".join(k for k in enum.__dict__ if k.isupper())
        raise ConfigError(f"ortools: unknown {option} {name!r}; known: {known}") from None


def _as_bool(value: Any, option: str) -> bool:
    """Options may come as strings from a CLI spec (``ortools:use_extended_swap_active=false``)."""
    if isinstance(value, str):
        if value.lower() in ("1", "true", "yes", "on"):
            return True
        if value.lower() in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"ortools: {option} must be a boolean, got {value!r}")
    return bool(value)


class ORToolsSolver(Solver):
    """OR-Tools routing (pywrapcp) with one mandatory disjunction per cluster.

    Options: ``first_solution_strategy`` (default ``PATH_CHEAPEST_ARC``), ``metaheuristic``
    (default ``GUIDED_LOCAL_SEARCH``), ``use_extended_swap_active`` (default True: the operator
    that swaps the visited vertex of a cluster, which OR-Tools leaves off by default),
    ``cost_scale`` (default auto, see :func:`solvers.costs.integer_costs`), ``default_time_limit``
    (seconds, used when the budget has no limit at all; default 10).
    """

    name = "ortools"
    version = "1"
    capabilities = Capabilities(asymmetric=True, deterministic=True)
    option_types = {
        "first_solution_strategy": str,
        "metaheuristic": str,
        "use_extended_swap_active": (bool, str),
        "cost_scale": float,
        "default_time_limit": float,
    }
    # a scale above 0 (0 made every arc free; the per-instance int64 bound is checked at solve)
    option_ranges = {"cost_scale": Range(1e-6, 1e9), "default_time_limit": Range(0.001, 1e6)}

    def __init__(self, **options: Any):
        super().__init__(**options)
        self._search_parameters(self._settings(), None, None)  # bad names fail at build time

    def warm_up(self) -> None:
        from gtspbench.instances.families import generate

        self._solve(generate("n20-m4", 0), Budget(time_limit=0.05), 0)  # compiles the kernel
        self._solve(generate("n100-m20", 0), Budget(time_limit=0.05), 0)  # sets _BUILD_RATE

    def _settings(self) -> dict[str, Any]:
        opts = dict(self.options)
        scale = opts.get("cost_scale")
        return {
            "first_solution_strategy": str(opts.get("first_solution_strategy", "PATH_CHEAPEST_ARC")).upper(),
            "metaheuristic": str(opts.get("metaheuristic", "GUIDED_LOCAL_SEARCH")).upper(),
            "use_extended_swap_active": _as_bool(
                opts.get("use_extended_swap_active", True), "use_extended_swap_active"
            ),
            "cost_scale": None if scale is None else float(scale),
            "default_time_limit": float(opts.get("default_time_limit", DEFAULT_TIME_LIMIT_S)),
        }

    def _search_parameters(self, settings: dict[str, Any], time_limit: float | None, solution_limit: int | None) -> Any:
        params = pywrapcp.DefaultRoutingSearchParameters()
        params.first_solution_strategy = _enum_value(
            routing_enums_pb2.FirstSolutionStrategy, settings["first_solution_strategy"], "first_solution_strategy"
        )
        params.local_search_metaheuristic = _enum_value(
            routing_enums_pb2.LocalSearchMetaheuristic, settings["metaheuristic"], "metaheuristic"
        )
        if settings["use_extended_swap_active"]:
            params.local_search_operators.use_extended_swap_active = pywrapcp.BOOL_TRUE
        if time_limit is not None:
            params.time_limit.FromMilliseconds(max(1, int(time_limit * 1000)))
        if solution_limit is not None:
            params.solution_limit = max(1, int(solution_limit))
        return params

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        started = time.perf_counter()
        settings = self._settings()
        if instance.depot is not None:
            starts = [int(instance.depot)]
        else:
            starts = [int(v) for v in instance.clusters[int(np.argmin(instance.cluster_sizes))]]
        start_cluster = int(instance.cluster_of[starts[0]])
        meta: dict[str, Any] = {
            "first_solution_strategy": settings["first_solution_strategy"],
            "metaheuristic": settings["metaheuristic"],
            "use_extended_swap_active": settings["use_extended_swap_active"],
            "route_starts": "depot" if instance.depot is not None else "smallest_cluster",
            "vehicles": len(starts),
            "seed_ignored": True,
        }
        if instance.m == 1:  # one cluster: a single vertex is the tour; nothing to route
            return SolverOutput([starts[0]], Status.OK, metadata=meta)

        first = None
        if budget.time_limit is not None:  # a first tour before the model is built
            ptr, verts = instance.cluster_csr
            first = cheapest_insertion_tour(starts[0], instance.costs, instance.cluster_of, ptr, verts)
            first_cost, first_at = instance.tour_cost(first), time.perf_counter()
            predicted = _BUILD_RATE.predict(instance.n**2)
            if budget.time_limit - (first_at - started) < predicted:
                best = Incumbent(budget, started)
                best.offer(first, first_cost, at=first_at)
                meta["routing_status"] = f"not started: the model build ({predicted:.4f} s predicted) would not fit"
                return best.output(meta)
        build_start = time.perf_counter()
        int_costs, scale = integer_costs(instance.costs, MAX_SCALED_ARC, settings["cost_scale"])
        meta.update(
            cost_scale=scale, max_rounding_error=rounding_error_bound(instance.costs, int_costs, scale, instance.m)
        )

        manager = pywrapcp.RoutingIndexManager(instance.n, len(starts), starts, starts)
        routing = pywrapcp.RoutingModel(manager)
        transit = routing.RegisterTransitMatrix(int_costs.tolist())
        routing.SetArcCostEvaluatorOfAllVehicles(transit)
        if len(starts) > 1:
            routing.SetMaximumNumberOfActiveVehicles(1)
        for c, members in enumerate(instance.clusters):
            if c != start_cluster:
                routing.AddDisjunction([manager.NodeToIndex(int(v)) for v in members])

        time_limit, solution_limit = budget.time_limit, budget.work_limit
        if time_limit is None and solution_limit is None:
            time_limit = settings["default_time_limit"]
        best = Incumbent(Budget(time_limit), started)
        initial = None
        if first is not None:  # OR-Tools starts from the insertion tour
            best.offer(first, first_cost, at=first_at)
            routes: list[list[int]] = [[] for _ in starts]
            routes[0] = [manager.NodeToIndex(int(v)) for v in first[1:]]
            routing.CloseModelWithParameters(self._search_parameters(settings, None, None))
            initial = routing.ReadAssignmentFromRoutes(routes, True)
        if time_limit is not None:  # the model build counts against the budget
            left = best.left()
            assert left is not None  # a time limit
            time_limit = left - max(FINISH_FLOOR_S, FINISH_MARGIN * left)
        meta.update(time_limit_s=time_limit, solution_limit=solution_limit)
        _BUILD_RATE.observe(time.perf_counter() - build_start, instance.n**2)
        if time_limit is not None and time_limit < 1e-3:  # OR-Tools counts whole milliseconds
            meta["routing_status"] = "not started: under 1 ms left"
            return best.output(meta)

        lowest = [None]  # OR-Tools' best objective so far (scaled)

        def on_solution() -> None:
            cost = routing.CostVar().Value()
            if lowest[0] is None or cost < lowest[0]:
                lowest[0] = cost
                tour = self._read_tour(routing, manager, routing, len(starts), live=True)
                best.offer(tour, instance.tour_cost(tour))

        routing.AddAtSolutionCallback(on_solution)
        params = self._search_parameters(settings, time_limit, solution_limit)
        if initial is not None:
            assignment = routing.SolveFromAssignmentWithParameters(initial, params)
        else:
            assignment = routing.SolveWithParameters(params)
        status_name = routing_enums_pb2.RoutingSearchStatus.Value.Name(routing.status())
        meta["routing_status"] = status_name
        if assignment is None:
            if budget.time_limit is not None:
                return best.output(meta, "" if best.tour else f"OR-Tools found no solution ({status_name})")
            return SolverOutput(
                None, Status.FAILED, metadata=meta, message=f"OR-Tools found no solution ({status_name})"
            )
        tour = self._read_tour(routing, manager, assignment, len(starts))
        best.offer(tour, instance.tour_cost(tour))
        meta["objective_scaled"] = int(assignment.ObjectiveValue())
        return best.output(meta)

    @staticmethod
    def _read_tour(routing: Any, manager: Any, assignment: Any, vehicles: int, live: bool = False) -> list[int]:
        """The vertices of the one non-empty route, its start (the depot) first; ``live``:
        read the search's current values (inside a solution callback)."""
        routes = []
        for vehicle in range(vehicles):
            index, route = routing.Start(vehicle), []
            while not routing.IsEnd(index):
                route.append(manager.IndexToNode(index))
                index = routing.NextVar(index).Value() if live else assignment.Value(routing.NextVar(index))
            if len(route) > 1:
                routes.append(route)
        if len(routes) != 1:
            raise RuntimeError(f"expected one active route, found {len(routes)}")
        return [int(v) for v in routes[0]]
