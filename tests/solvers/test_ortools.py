"""The ``ortools`` routing solver against brute force on small instances (work limits only)."""

import itertools

import numpy as np
import pytest
from helpers import random_costs, random_labels

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.instances.distances import cost_matrix
from gtspbench.instances.families import generate
from gtspbench.registry import get
from gtspbench.solver_api import Budget, Status
from solvers.costs import integer_costs
from solvers.kernels import cluster_optimise
from solvers.ortools_routing import MAX_SCALED_ARC, ORToolsSolver

WORK = Budget(work_limit=300)


def routing_instance(seed: int, n: int, m: int, *, symmetric: bool, depot: bool, euclidean: bool = False) -> Instance:
    """Integer costs (:func:`helpers.random_costs`) or Euclidean ones; with ``depot`` vertex 0 is
    cluster 0 alone.  Without one the clusters have at least two vertices, so the route starts
    are a real choice."""
    rng = np.random.default_rng(seed)
    if euclidean:
        costs = cost_matrix(rng.random((n, 2)), "EXACT_2D")
    else:
        costs = random_costs(rng, n, symmetric=symmetric, integral=True)
    labels = random_labels(rng, n, m, depot=depot, at_least=1 if depot else 2)
    return Instance(f"rand-{seed}", labels, costs, depot=0 if depot else None)


def brute_force_optimum(inst: Instance) -> float:
    """Every cyclic cluster order (cluster 0 first), the best vertices of each by cluster_optimise."""
    ptr, verts = inst.cluster_csr
    return min(
        cluster_optimise(np.array((0,) + rest), inst.costs, ptr, verts)[1]
        for rest in itertools.permutations(range(1, inst.m))
    )


def best_path_closed(inst: Instance) -> tuple[float, float]:
    """(cost of the best Hamiltonian path, cheapest closed tour among the best paths)."""
    best_path, best_closed = np.inf, np.inf
    for order in itertools.permutations(range(inst.m)):
        for choice in itertools.product(*[inst.clusters[c] for c in order]):
            path = float(sum(inst.costs[a, b] for a, b in itertools.pairwise(choice)))
            closed = path + inst.costs[choice[-1], choice[0]]
            if path < best_path - 1e-9:
                best_path, best_closed = path, closed
            elif path < best_path + 1e-9:
                best_closed = min(best_closed, closed)
    return best_path, best_closed


@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("depot", [True, False])
@pytest.mark.parametrize("seed", range(4))
def test_finds_the_brute_force_optimum(seed, depot, symmetric):
    inst = routing_instance(seed, 11, 5, symmetric=symmetric, depot=depot)
    sol = ORToolsSolver().solve(inst, WORK)
    assert sol.status is Status.OK, sol.message
    assert sol.cost == pytest.approx(brute_force_optimum(inst))
    assert sol.metadata["route_starts"] == ("depot" if depot else "smallest_cluster")
    assert sol.metadata["vehicles"] == (1 if depot else int(inst.cluster_sizes.min()))


@pytest.mark.parametrize("index", range(3))
def test_family_instances_with_float_costs(index):
    inst = generate("n20-m4", index)
    sol = get("ortools").solve(inst, WORK)
    assert sol.status is Status.OK, sol.message
    assert sol.tour[0] == inst.depot
    assert sol.cost == pytest.approx(brute_force_optimum(inst), abs=sol.metadata["max_rounding_error"])
    assert sol.metadata["cost_scale"] == 1e6


def test_no_depot_optimises_the_closed_tour_not_a_path():
    """On instances where closing the best Hamiltonian path is worse than the best tour (what a
    zero-cost dummy depot would return), the solver still finds the best tour."""
    checked = 0
    for seed in range(40):
        inst = routing_instance(seed, 8, 4, symmetric=True, depot=False, euclidean=True)
        optimum = brute_force_optimum(inst)
        if best_path_closed(inst)[1] <= optimum + 1e-6:
            continue
        sol = ORToolsSolver().solve(inst, WORK)
        assert sol.cost == pytest.approx(optimum, abs=sol.metadata["max_rounding_error"] + 1e-9)
        checked += 1
    assert checked >= 5


def test_optimal_tour_may_need_any_start_vertex():
    """The best tour's vertex of the smallest cluster is not always the first vehicle's start:
    the search must choose among the vehicles, not keep the first one."""
    starts_used = set()
    for seed in range(12):
        inst = routing_instance(seed, 9, 4, symmetric=False, depot=False)
        sol = ORToolsSolver().solve(inst, WORK)
        assert sol.cost == pytest.approx(brute_force_optimum(inst))
        small = inst.clusters[int(np.argmin(inst.cluster_sizes))]
        starts_used.add(int(np.flatnonzero(np.isin(small, sol.tour))[0]))
    assert len(starts_used) > 1


def test_singleton_cluster_without_depot_is_the_route_start():
    inst = routing_instance(3, 10, 4, symmetric=True, depot=True)
    inst = Instance("no-depot-singleton", inst.cluster_of, inst.costs)
    sol = ORToolsSolver().solve(inst, WORK)
    assert sol.metadata["vehicles"] == 1
    assert sol.cost == pytest.approx(brute_force_optimum(inst))


def test_same_work_limit_gives_the_same_tour():
    inst = routing_instance(7, 40, 8, symmetric=True, depot=False, euclidean=True)
    solver = ORToolsSolver()
    first = solver.solve(inst, Budget(work_limit=200), seed=0)
    second = solver.solve(inst, Budget(work_limit=200), seed=1)
    assert first.tour == second.tour
    assert first.metadata["solution_limit"] == 200


def test_options_are_recorded_and_checked():
    inst = routing_instance(1, 10, 4, symmetric=True, depot=True)
    sol = ORToolsSolver(
        use_extended_swap_active="false", metaheuristic="tabu_search", first_solution_strategy="savings"
    ).solve(inst, Budget(work_limit=50))
    assert sol.status is Status.OK, sol.message
    assert sol.metadata["use_extended_swap_active"] is False
    assert sol.metadata["metaheuristic"] == "TABU_SEARCH"
    assert sol.metadata["first_solution_strategy"] == "SAVINGS"
    with pytest.raises(ConfigError, match="metaheuristic"):
        ORToolsSolver(metaheuristic="NO_SUCH_THING")
    with pytest.raises(ConfigError, match="unknown option 'colour'"):
        ORToolsSolver(colour="red")


def test_default_time_limit_applies_when_the_budget_has_none():
    inst = routing_instance(2, 10, 4, symmetric=True, depot=True)
    sol = ORToolsSolver(default_time_limit=0.05).solve(inst, Budget())
    assert sol.status is Status.OK
    assert 0 < sol.metadata["time_limit_s"] <= 0.05
    assert sol.metadata["solution_limit"] is None


def test_integer_costs_scale_and_precision():
    exact, scale = integer_costs(np.array([[0.0, 3.0], [7.0, 0.0]]), MAX_SCALED_ARC)
    assert scale == 1.0 and exact.tolist() == [[0, 3], [7, 0]]
    floats = np.array([[0.0, 1.23456789], [0.5, 0.0]])
    scaled, scale = integer_costs(floats, MAX_SCALED_ARC)
    assert scale == 1e6
    assert np.max(np.abs(scaled / scale - floats)) <= 0.5 / scale
