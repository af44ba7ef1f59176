"""The memetic solver: its moves and operators (property tests), determinism, and optimality
on instances small enough for an exact dynamic programme."""

import numpy as np
import pytest
from helpers import random_instance
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.registry import get
from gtspbench.solver_api import Budget, Status
from solvers.kernels import cheapest_insertion_tour, cluster_optimise, move_opt
from solvers.memetic import MemeticSolver
from solvers.memetic.crossover import ordered_crossover
from solvers.memetic.local_search import (
    NEAR_CLUSTERS,
    improve,
    insertion_move,
    near_clusters,
    neighbour_search,
    or_opt_move,
    swap_move,
    two_opt_move,
)
from solvers.memetic.mutation import reinsert_segment
from solvers.memetic.population import add_unique, random_tour
from solvers.memetic.search import seed_numba


@njit(cache=True)
def held_karp(costs, cluster_of, ptr, verts):
    """Exact GTSP optimum by dynamic programming over subsets of clusters (m <= ~12)."""
    m = ptr.shape[0] - 1
    n = costs.shape[0]
    full = (1 << m) - 1
    best = np.inf
    for si in range(ptr[0], ptr[1]):
        s = verts[si]
        dp = np.full((1 << m, n), np.inf)
        for v in range(n):
            c = cluster_of[v]
            if c != 0:
                dp[1 | (1 << c), v] = costs[s, v]
        for subset in range(1, full + 1):
            if not subset & 1:
                continue
            for v in range(n):
                d = dp[subset, v]
                if d == np.inf:
                    continue
                for w in range(n):
                    bit = 1 << cluster_of[w]
                    if subset & bit:
                        continue
                    nd = d + costs[v, w]
                    if nd < dp[subset | bit, w]:
                        dp[subset | bit, w] = nd
        for v in range(n):
            if cluster_of[v] != 0 and dp[full, v] + costs[v, s] < best:
                best = dp[full, v] + costs[v, s]
    return best if m > 1 else 0.0


def optimum(inst: Instance) -> float:
    ptr, verts = inst.cluster_csr
    return held_karp(inst.costs, inst.cluster_of, ptr, verts)


def start_tour(inst: Instance, seed: int) -> np.ndarray:
    ptr, verts = inst.cluster_csr
    seed_numba(seed)
    return random_tour(inst.cluster_of, ptr, verts)


instances = st.builds(
    lambda seed, m, extra, sym: random_instance(seed, m + extra, m, sym),
    seed=st.integers(0, 10_000),
    m=st.integers(3, 8),
    extra=st.integers(0, 8),
    sym=st.booleans(),
)


def positions(inst: Instance, tour: np.ndarray) -> np.ndarray:
    pos = np.empty(inst.m, dtype=np.int64)
    pos[inst.cluster_of[tour]] = np.arange(inst.m)
    return pos


@settings(max_examples=60, deadline=None)
@given(inst=instances, seed=st.integers(0, 1000), k=st.integers(1, NEAR_CLUSTERS))
def test_moves_never_worsen_and_keep_tours_valid(inst, seed, k):
    ptr, verts = inst.cluster_csr
    near = near_clusters(inst.costs, inst.cluster_of, inst.m, k)
    buf = np.empty(inst.m, dtype=np.int64)
    moves = {
        "or_opt": lambda c, t, pos, dirty: or_opt_move(
            c, t, pos, inst.costs, inst.cluster_of, near, inst.is_symmetric, dirty, buf
        ),
        "swap": lambda c, t, pos, dirty: swap_move(c, t, pos, inst.costs, inst.cluster_of, ptr, verts, near, dirty),
        "insertion": lambda c, t, pos, dirty: insertion_move(
            c, t, pos, inst.costs, inst.cluster_of, ptr, verts, near, dirty
        ),
    }
    if inst.is_symmetric:
        moves["two_opt"] = lambda c, t, pos, dirty: two_opt_move(c, t, pos, inst.costs, inst.cluster_of, near, dirty)
    for name, move in moves.items():
        tour = start_tour(inst, seed)
        pos = positions(inst, tour)
        for c in range(inst.m):
            dirty = np.zeros(inst.m, dtype=np.bool_)
            before = inst.tour_cost(tour)
            gain = move(c, tour, pos, dirty)
            inst.validate(tour)
            after = inst.tour_cost(tour)
            assert gain >= 0, name
            assert np.isclose(before - after, gain), name
            assert np.array_equal(pos, positions(inst, tour)), name
            assert dirty.any() == (gain > 0), name  # a change marks the clusters at it


@settings(max_examples=60, deadline=None)
@given(inst=instances, seed=st.integers(0, 1000))
def test_improve_reaches_a_local_optimum_of_every_move(inst, seed):
    ptr, verts = inst.cluster_csr
    near = near_clusters(inst.costs, inst.cluster_of, inst.m, NEAR_CLUSTERS)
    tour = start_tour(inst, seed)
    before = inst.tour_cost(tour)
    cost = improve(tour, inst.costs, inst.cluster_of, ptr, verts, near, inst.is_symmetric)
    inst.validate(tour)
    assert np.isclose(cost, inst.tour_cost(tour)) and cost <= before + 1e-9
    dirty = np.ones(inst.m, dtype=np.bool_)
    assert (
        neighbour_search(
            tour, positions(inst, tour), inst.costs, inst.cluster_of, ptr, verts, near, inst.is_symmetric, dirty
        )
        == 0.0
    )
    assert move_opt(tour, inst.m, inst.costs, inst.cluster_of, ptr, verts) == 0.0
    assert cluster_optimise(inst.cluster_of[tour], inst.costs, ptr, verts)[1] >= cost - 1e-9


def full_pass_gain(inst: Instance, tour: np.ndarray, near: np.ndarray) -> float:
    """What the neighbour-list moves still gain with every cluster examined afresh."""
    ptr, verts = inst.cluster_csr
    dirty = np.ones(inst.m, dtype=np.bool_)
    return neighbour_search(
        tour, positions(inst, tour), inst.costs, inst.cluster_of, ptr, verts, near, inst.is_symmetric, dirty
    )


def test_improve_re_examines_clusters_whose_near_cluster_changed():
    """Found by hypothesis: a vertex change at cluster 3 opened an or-opt move at clusters 0
    and 4 (inserting a stretch next to 3), which were clean and not at the changed arcs."""
    inst = random_instance(8, 14, 8, True)
    ptr, verts = inst.cluster_csr
    near = near_clusters(inst.costs, inst.cluster_of, inst.m, NEAR_CLUSTERS)
    tour = start_tour(inst, 8)
    improve(tour, inst.costs, inst.cluster_of, ptr, verts, near, inst.is_symmetric)
    assert full_pass_gain(inst, tour, near) == 0.0


def test_improve_reaches_a_local_optimum_on_many_seeded_instances():
    rng = np.random.default_rng(2026)
    for seed in range(300):
        m, extra = int(rng.integers(3, 11)), int(rng.integers(0, 9))
        inst = random_instance(seed, m + extra, m, symmetric=seed % 2 == 0)
        ptr, verts = inst.cluster_csr
        k = int(rng.integers(1, NEAR_CLUSTERS + 1))
        near = near_clusters(inst.costs, inst.cluster_of, inst.m, k)
        tour = start_tour(inst, seed)
        improve(tour, inst.costs, inst.cluster_of, ptr, verts, near, inst.is_symmetric)
        assert full_pass_gain(inst, tour, near) == 0.0, (seed, m, extra, k)


def test_two_opt_on_asymmetric_costs_would_be_wrong(gtsplib_path):
    """Why 2-opt is kept to symmetric costs: reversing a stretch changes its arcs' costs."""
    inst = read_gtsplib(gtsplib_path / "10ftv47.gtsp")
    assert not inst.is_symmetric
    ptr, verts = inst.cluster_csr
    tour = cheapest_insertion_tour(0, inst.costs, inst.cluster_of, ptr, verts)
    reversed_tour = tour[::-1].copy()
    assert inst.tour_cost(tour) != inst.tour_cost(reversed_tour)


@settings(max_examples=60, deadline=None)
@given(inst=instances, seed=st.integers(0, 1000))
def test_crossover_and_mutation_give_valid_tours(inst, seed):
    p1, p2 = start_tour(inst, seed), start_tour(inst, seed + 1)
    child = ordered_crossover(p1, p2, inst.cluster_of, np.empty(inst.m, dtype=np.int64))
    inst.validate(child)
    # every vertex comes from one of its parents
    assert all(v in p1 or v in p2 for v in child)
    mutant = reinsert_segment(p1)
    inst.validate(mutant)
    assert sorted(mutant) == sorted(p1)
    rotations = {tuple(np.roll(p1, k)) for k in range(inst.m)}
    assert tuple(mutant) not in rotations  # a mutant always differs from its parent


def test_population_keeps_no_two_equal_tours():
    inst = random_instance(3, 12, 6, symmetric=True)
    tour = start_tour(inst, 0)
    cost = inst.tour_cost(tour)
    tours, costs = np.empty((4, inst.m), dtype=np.int64), np.empty(4)
    size = add_unique(tours, costs, 0, tour, cost, inst.cluster_of, True)
    size = add_unique(tours, costs, size, np.roll(tour, 2), cost, inst.cluster_of, True)
    size = add_unique(tours, costs, size, tour[::-1].copy(), cost, inst.cluster_of, True)
    assert size == 1
    # on asymmetric costs a reversed tour is another solution
    size = add_unique(tours, costs, 0, tour, cost, inst.cluster_of, False)
    size = add_unique(tours, costs, size, tour[::-1].copy(), cost, inst.cluster_of, False)
    assert size == 2


@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("seed", range(4))
def test_finds_the_optimum_of_small_instances(symmetric, seed):
    inst = random_instance(100 + seed, 16, 7, symmetric)
    sol = MemeticSolver().solve(inst, Budget(work_limit=20), seed)
    assert sol.status is Status.OK
    assert sol.cost == pytest.approx(optimum(inst))


def test_finds_the_optimum_of_asymmetric_gtsplib_10ftv47(gtsplib_path):
    inst = read_gtsplib(gtsplib_path / "10ftv47.gtsp")
    sol = get("memetic").solve(inst, Budget(work_limit=30), 0)
    assert sol.status is Status.OK
    assert sol.cost == pytest.approx(optimum(inst))


def test_deterministic_with_a_seed_and_a_work_limit(gtsplib_path):
    inst = read_gtsplib(gtsplib_path / "20kroA100.gtsp")
    a = MemeticSolver().solve(inst, Budget(work_limit=3), 7)
    b = MemeticSolver().solve(inst, Budget(work_limit=3), 7)
    assert a.tour == b.tour and a.cost == b.cost
    timed = ("best_time_s", "trajectory")  # clock readings differ run to run
    assert {k: v for k, v in a.metadata.items() if k not in timed} == {
        k: v for k, v in b.metadata.items() if k not in timed
    }
    assert [c for _, c in a.metadata["trajectory"]] == [c for _, c in b.metadata["trajectory"]]
    assert a.metadata["generations"] <= 3


def test_limits_and_stopping_rule():
    inst = random_instance(5, 30, 10, symmetric=False)
    sol = MemeticSolver().solve(inst, Budget(work_limit=1), 0)
    assert sol.metadata["generations"] == 1 and sol.metadata["stopped_by"] == "work_limit"
    sol = MemeticSolver().solve(inst, Budget(), 0)
    assert sol.metadata["stopped_by"] == "idle" and sol.metadata["restarts"] == 0
    gk_generations = sol.metadata["generations"]
    # with a budget, a population stopped by GK's rule is followed by a fresh one
    budget = 3 * gk_generations
    again = MemeticSolver().solve(inst, Budget(work_limit=budget), 0)
    assert again.metadata["generations"] == budget and again.metadata["restarts"] >= 1
    assert again.metadata["stopped_by"] == "work_limit" and again.cost <= sol.cost
    sol = MemeticSolver().solve(inst, Budget(time_limit=1e-6), 0)  # no tour by then
    assert sol.status is Status.TIMEOUT and sol.tour is None
    assert sol.metadata["stopped_by"] == "time_limit"
    sol = MemeticSolver().solve(inst, Budget(time_limit=1.0), 0)
    assert sol.status is Status.OK and sol.metadata["stopped_by"] == "time_limit"
    inst.validate(sol.tour)


@pytest.mark.parametrize("m", [1, 2])
def test_one_or_two_clusters(m):
    inst = random_instance(9, 6, m, symmetric=False)
    sol = MemeticSolver().solve(inst, Budget(work_limit=2), 0)
    assert sol.status is Status.OK
    assert sol.cost == pytest.approx(optimum(inst))


def test_rejects_options():
    with pytest.raises(ConfigError):
        MemeticSolver(population=10)


def test_integral_costs_are_searched_as_int32_on_the_float64_path(monkeypatch):
    """As alns: int32 storage of integral costs changes no comparison, hence no tour."""
    import solvers.memetic.search as search

    rng = np.random.default_rng(4)
    costs = rng.integers(1, 100, (50, 50)).astype(float)
    inst = Instance("int", rng.permutation(np.arange(50) % 12), np.triu(costs, 1) + np.triu(costs, 1).T)
    assert search.clustered_labels(inst)[1].dtype == np.int32
    a = get("memetic").solve(inst, Budget(work_limit=5), seed=3)
    monkeypatch.setattr(search, "compact_costs", lambda c: np.ascontiguousarray(c, dtype=np.float64))
    assert search.clustered_labels(inst)[1].dtype == np.float64
    b = get("memetic").solve(inst, Budget(work_limit=5), seed=3)
    assert a.tour == b.tour and a.cost == b.cost


# --- the deadline (issue 31, part 8) ---------------------------------------------------------


def test_the_local_search_stops_at_its_deadline_and_only_there():
    import math
    import time

    inst = random_instance(3, 120, 30, True)
    ptr, verts = inst.cluster_csr
    near = near_clusters(inst.costs, inst.cluster_of, inst.m, NEAR_CLUSTERS)
    start = start_tour(inst, 5)
    tours = {}
    for name, deadline, slowest in (
        ("none", math.inf, None),
        ("far", time.perf_counter() + 1e6, np.zeros(1)),
        ("past", -math.inf, np.zeros(1)),
    ):
        tour = start.copy()
        cost = improve(tour, inst.costs, inst.cluster_of, ptr, verts, near, True, deadline, slowest)
        inst.validate(tour)
        assert np.isclose(cost, inst.tour_cost(tour))
        tours[name] = tour
    assert (tours["none"] == tours["far"]).all()  # a deadline not reached changes no move
    assert (tours["past"] == start).all()  # one passed: not a move, the tour as it came
    assert inst.tour_cost(tours["none"]) < inst.tour_cost(start)


def test_a_move_opt_that_would_end_past_the_deadline_is_not_started():
    import time

    inst = random_instance(1, 120, 30, True)  # one where move_opt improves on the moves
    ptr, verts = inst.cluster_csr
    near = near_clusters(inst.costs, inst.cluster_of, inst.m, NEAR_CLUSTERS)
    tour = start_tour(inst, 6)  # move_opt said to take 1e6 s: the neighbour-list moves only
    improve(tour, inst.costs, inst.cluster_of, ptr, verts, near, True, time.perf_counter() + 1e5, np.full(1, 1e6))
    inst.validate(tour)
    assert full_pass_gain(inst, tour, near) == 0.0  # a local optimum of those moves
    assert move_opt(tour.copy(), inst.m, inst.costs, inst.cluster_of, ptr, verts) > 0.0


def test_a_search_whose_clock_ran_out_in_set_up_returns_no_tour():
    import time

    from solvers.anytime import Incumbent
    from solvers.memetic.search import memetic_search

    inst = random_instance(5, 60, 12, False)
    clock = Incumbent(Budget(time_limit=0.5), start=time.perf_counter() - 1.0)
    assert memetic_search(inst, 0, clock) is None and clock.tour is None


@pytest.mark.parametrize("name", ["217vm1084", "200dsj1000"])
def test_keeps_the_bound_at_50_ms_on_1000_vertices(name, shared_gtsplib):
    """The issue's bound, t + max(1 ms, 5% t); the time spent waiting for a core on a loaded
    machine (/proc's run-queue wait) is not the solver's, and the median of five solves
    counts (as tests/test_time_limits.py)."""
    import statistics

    from gtspbench.analysis.time_to_quality import limit_bound
    from gtspbench.run.machine import run_queue_wait

    inst = read_gtsplib(shared_gtsplib / f"{name}.gtsp")
    solver = MemeticSolver()
    solver.warm_up()
    net = []
    for seed in range(5):
        waited = run_queue_wait()
        sol = solver.solve(inst, Budget(time_limit=0.05), seed)
        net.append(sol.wall_s - (run_queue_wait() - waited))
        assert sol.status in (Status.OK, Status.TIMEOUT), sol.message
    assert statistics.median(net) <= limit_bound(0.05), net
