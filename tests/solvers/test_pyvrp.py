"""The ``pyvrp`` solver against brute force, and its determinism under a work limit."""

import itertools

import numpy as np
import pytest
from helpers import random_instance
from hypothesis import given, settings
from hypothesis import strategies as st

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.instances.families import generate
from gtspbench.registry import get
from gtspbench.solver_api import Budget, Status
from solvers.kernels import cluster_optimise
from solvers.pyvrp_groups import PyVRPSolver, pyvrp_costs


def brute_force_optimum(inst: Instance) -> float:
    """Every cyclic cluster order (cluster 0 first, both directions), best vertices each."""
    ptr, verts = inst.cluster_csr
    best = np.inf
    for rest in itertools.permutations(range(1, inst.m)):
        order = np.array((0,) + rest, dtype=np.int64)
        best = min(best, cluster_optimise(order, inst.costs, ptr, verts)[1])
    return best


def no_depot_instance(seed: int, symmetric: bool) -> Instance:
    """No depot and no cluster smaller than 2: the per-vertex runs really run."""
    rng = np.random.default_rng(seed)
    labels = rng.permutation(np.repeat(np.arange(5), [2, 3, 2, 3, 3]))
    costs = rng.random((13, 13))
    if symmetric:
        costs = np.triu(costs, 1) + np.triu(costs, 1).T
    return Instance("nodepot", labels, costs)


def solve_ok(inst: Instance, work: int = 300, seed: int = 0):
    sol = PyVRPSolver().solve(inst, Budget(work_limit=work), seed)
    assert sol.status is Status.OK, sol.message
    return sol


def test_registry_finds_it():
    assert isinstance(get("pyvrp"), PyVRPSolver)


@pytest.mark.parametrize("index", range(6))
def test_family_instances_reach_the_brute_force_optimum(index):
    inst = generate("n20-m4", index)  # the only family small enough to enumerate (5 clusters)
    sol = solve_ok(inst)
    assert sol.tour[0] == inst.depot
    assert sol.cost == pytest.approx(brute_force_optimum(inst), rel=1e-9)


@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("seed", range(3))
def test_no_depot_reaches_the_brute_force_optimum(seed, symmetric):
    inst = no_depot_instance(seed, symmetric)
    sol = solve_ok(inst)
    assert sol.cost == pytest.approx(brute_force_optimum(inst), rel=1e-9)
    runs = sol.metadata["runs"]
    smallest = inst.clusters[int(np.argmin(inst.cluster_sizes))]
    assert [r["depot"] for r in runs] == list(smallest)  # one run per vertex of that cluster
    assert sum(r["iterations"] for r in runs) == 300  # the work limit is split, not multiplied


def test_asymmetric_costs_are_used_in_their_direction():
    """One cheap directed cycle; every other arc, its reverse included, is expensive."""
    rng = np.random.default_rng(7)
    n = 10
    labels = np.concatenate([[0], 1 + rng.permutation(np.concatenate([np.arange(4), rng.integers(0, 4, 5)]))])
    costs = 50.0 + rng.random((n, n))
    cycle = [0] + [int(np.flatnonzero(labels == c)[0]) for c in (3, 1, 4, 2)]
    for a, b in zip(cycle, cycle[1:] + cycle[:1]):
        costs[a, b] = 1.0
    inst = Instance("asym", labels, costs, depot=0)
    assert not inst.is_symmetric
    sol = solve_ok(inst)
    assert sol.cost == pytest.approx(5.0)
    assert sol.tour == cycle
    assert inst.tour_cost(sol.tour[::-1]) > 200  # the reverse tour is the expensive one


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 11),
    m=st.integers(2, 6),
    symmetric=st.booleans(),
    depot=st.booleans(),
    integral=st.booleans(),
)
def test_small_random_instances_reach_the_brute_force_optimum(seed, n, m, symmetric, depot, integral):
    inst = random_instance(seed, n, min(m, n), symmetric, depot=depot, integral=integral)
    sol = solve_ok(inst, work=200, seed=seed)
    assert sol.cost == pytest.approx(brute_force_optimum(inst), rel=1e-9)


@pytest.mark.parametrize("inst", [generate("n50-m10", 1), no_depot_instance(3, False)], ids=["depot", "no-depot"])
def test_same_seed_and_work_limit_give_the_same_tour(inst):
    first, second = solve_ok(inst, work=150, seed=5), solve_ok(inst, work=150, seed=5)
    assert first.tour == second.tour
    assert [r["iterations"] for r in first.metadata["runs"]] == [r["iterations"] for r in second.metadata["runs"]]
    # a time limit that is never reached leaves the iteration-limited tour unchanged
    both = PyVRPSolver().solve(inst, Budget(time_limit=1e6, work_limit=150), 5)
    assert both.tour == first.tour


def test_a_work_limit_is_iterations():
    sol = solve_ok(generate("n50-m10", 0), work=37)
    assert [r["iterations"] for r in sol.metadata["runs"]] == [37]


def test_the_neighbourhood_grows_with_the_cluster_size_and_can_be_set():
    inst = generate("n200-m40", 0)  # 201 vertices, 41 clusters: 30 * 201 / 41 = 147.07
    assert solve_ok(inst, work=5).metadata["num_neighbours"] == 148
    near_tsp = random_instance(0, 10, 8, symmetric=True, depot=False, integral=False)  # 30 * 10 / 8 < 50
    assert solve_ok(near_tsp, work=5).metadata["num_neighbours"] == 50  # PyVRP's default
    sol = PyVRPSolver(num_neighbours=20).solve(inst, Budget(work_limit=5), 0)
    assert sol.metadata["num_neighbours"] == 20


def test_one_cluster_is_a_one_vertex_tour():
    inst = Instance("one", np.zeros(3, dtype=np.int64), np.ones((3, 3)))
    sol = solve_ok(inst)
    assert sol.tour == [0] and sol.cost == 0.0


def test_integer_costs_exact_when_integral_and_scaled_otherwise():
    ints = np.array([[0.0, 3.0], [7.0, 0.0]])
    scaled, scale = pyvrp_costs(ints)
    assert scale == 1.0 and scaled.tolist() == [[0, 3], [7, 0]]
    floats = np.array([[0.0, 1.41421356237], [0.5, 0.0]])
    scaled, scale = pyvrp_costs(floats)
    assert scale == 1e8  # the largest power of ten keeping the longest arc under 1e9 units
    assert np.abs(scaled / scale - floats).max() <= 0.5 / scale


def test_unknown_option_is_refused_not_a_silent_default():
    with pytest.raises(ConfigError, match="unknown option 'iterations'"):
        PyVRPSolver(iterations=5)


def test_the_first_iteration_is_predicted_and_later_ones_from_the_last_few():
    from solvers.anytime import Incumbent
    from solvers.pyvrp_groups import _Deadline

    clock = Incumbent(Budget(time_limit=1000.0))
    assert not _Deadline(clock, first_iteration=1.0)(0.0)  # 1 s fits in 1000 s
    assert _Deadline(clock, first_iteration=2000.0)(0.0)  # predicted past the deadline
    stop = _Deadline(clock, first_iteration=0.0)
    assert not stop(0.0)
    stop.last -= 1500.0  # as if the first iteration took 1500 s: the next would not fit
    assert stop(0.0) and stop.first_step >= 1500.0
