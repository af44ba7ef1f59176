"""The alns solver (GLNS): operators keep tours valid, re-opt and the whole search meet brute
force on small instances, and a seed plus a work limit fix the run."""

import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import TESTS_DIR, random_instance
from hypothesis import given, settings
from hypothesis import strategies as st

from gtspbench.instance import Instance
from gtspbench.registry import get
from gtspbench.solver_api import Budget, Status
from solvers.alns import ALNSSolver
from solvers.alns.insertion import (
    best_insertion,
    cheapest_insertion,
    fill_edges,
    random_insertion_tour,
    randpdf_insertion,
    remove_vertex,
)
from solvers.alns.localopt import (
    MAX_MOVES,
    best_reinsertion,
    moveopt,
    moveopt_random,
    opt_cycle,
    reopt,
    work_arrays,
)
from solvers.alns.modes import parameters
from solvers.alns.removal import DISTANCE, SEGMENT, WORST, apply_removal
from solvers.alns.search import SearchState
from solvers.alns.selection import below, kth_smallest, make_rng, pdf_select
from solvers.alns.weights import INSERTION_POWERS, NOISES, REMOVAL_POWERS
from solvers.kernels import best_cluster_insertion, cluster_optimise, insert_at, removal_delta


def random_tour(inst: Instance, rng: np.random.Generator, k: int | None = None) -> np.ndarray:
    """A random order of k (default all) random clusters, a random vertex of each."""
    clusters = rng.permutation(inst.m)[: inst.m if k is None else k]
    return np.array([rng.choice(inst.clusters[c]) for c in clusters], dtype=np.int64)


def problem(inst: Instance) -> SimpleNamespace:
    """The arrays the kernels take, as the search builds them (its problem and work arrays)."""
    state = SearchState(inst, parameters("default", inst.m), 0)
    return SimpleNamespace(**state.problem._asdict(), **state.work._asdict())


def is_cyclic_subsequence(part: np.ndarray, whole: np.ndarray) -> bool:
    """``part`` appears in ``whole`` in the same cyclic order."""
    if len(part) == 0:
        return True
    start = int(np.flatnonzero(whole == part[0])[0])
    rolled = list(np.roll(whole, -start))
    positions = [rolled.index(v) for v in part]
    return positions == sorted(positions)


def brute_force_optimum(inst: Instance) -> float:
    ptr, verts = inst.cluster_csr
    return min(
        cluster_optimise(np.array((0,) + rest), inst.costs, ptr, verts)[1]
        for rest in itertools.permutations(range(1, inst.m))
    )


sizes = dict(seed=st.integers(0, 10_000), n=st.integers(4, 14), m=st.integers(2, 7), symmetric=st.booleans())


@settings(max_examples=60, deadline=None)
@given(
    kind=st.sampled_from([WORST, DISTANCE, SEGMENT]),
    power=st.sampled_from(REMOVAL_POWERS + (-1.0, -10.0)),
    data=st.data(),
    **sizes,
)
def test_removal_keeps_a_valid_partial_tour(kind, power, data, seed, n, m, symmetric):
    inst = random_instance(seed, n, min(m, n), symmetric)
    p = problem(inst)
    rng = np.random.default_rng(seed)
    tour = random_tour(inst, rng)
    original = tour.copy()
    num = data.draw(st.integers(1, inst.m - 1))
    removed = np.zeros(inst.m, dtype=np.int64)
    k = apply_removal(
        make_rng(seed),
        kind,
        power,
        tour,
        inst.m,
        num,
        p.costs,
        p.cluster_of,
        removed,
        np.zeros(inst.m),
        np.zeros(inst.m, dtype=np.int64),
        np.zeros(inst.m),
    )
    assert k == inst.m - num
    kept = inst.cluster_of[tour[:k]]
    assert len(set(kept)) == k
    assert sorted(set(kept) | set(removed[:num])) == list(range(inst.m))
    assert len(set(removed[:num])) == num
    assert set(tour[:k]) <= set(original)
    assert is_cyclic_subsequence(tour[:k], original)


@settings(max_examples=60, deadline=None)
@given(
    power=st.sampled_from(INSERTION_POWERS),
    noise=st.sampled_from(NOISES),
    cheapest=st.booleans(),
    data=st.data(),
    **sizes,
)
def test_insertion_completes_a_valid_tour(power, noise, cheapest, data, seed, n, m, symmetric):
    inst = random_instance(seed, n, min(m, n), symmetric)
    p = problem(inst)
    rng = np.random.default_rng(seed)
    k = data.draw(st.integers(1, inst.m - 1))
    tour = np.zeros(inst.m, dtype=np.int64)
    tour[:k] = random_tour(inst, rng, k)
    kept = tour[:k].copy()
    missing = np.array(sorted(set(range(inst.m)) - set(inst.cluster_of[kept])), dtype=np.int64)
    r = len(missing)
    if cheapest:
        k = cheapest_insertion(
            make_rng(seed),
            tour,
            k,
            missing,
            r,
            p.costs,
            p.ptr,
            p.verts,
            p.from_set,
            p.to_set,
            np.zeros(r),
            np.zeros(r, dtype=np.int64),
            np.zeros(r, dtype=np.int64),
            np.zeros(inst.m),
        )
    else:
        k = randpdf_insertion(
            make_rng(seed),
            tour,
            k,
            missing,
            r,
            power,
            noise,
            p.costs,
            p.ptr,
            p.verts,
            p.from_set,
            p.to_set,
            p.near_set,
            np.zeros(r),
            np.zeros(inst.m),
            np.zeros(r),
        )
    assert k == inst.m
    inst.validate(tour)
    assert is_cyclic_subsequence(kept, tour)


@settings(max_examples=40, deadline=None)
@given(**sizes)
def test_cheapest_insertion_equals_the_naive_global_cheapest(seed, n, m, symmetric):
    """The cached bookkeeping gives the same tour as recomputing every cluster each step."""
    inst = random_instance(seed, n, min(m, n), symmetric, integral=False)
    p = problem(inst)
    rng = np.random.default_rng(seed)
    start = random_tour(inst, rng, 1)
    missing = np.array([c for c in range(inst.m) if c != inst.cluster_of[start[0]]])
    fast = np.zeros(inst.m, dtype=np.int64)
    fast[0] = start[0]
    r = len(missing)
    cheapest_insertion(
        make_rng(seed),
        fast,
        1,
        missing.copy(),
        r,
        p.costs,
        p.ptr,
        p.verts,
        p.from_set,
        p.to_set,
        np.zeros(r),
        np.zeros(r, dtype=np.int64),
        np.zeros(r, dtype=np.int64),
        np.zeros(inst.m),
    )
    naive = np.zeros(inst.m, dtype=np.int64)
    naive[0] = start[0]
    ptr, verts = inst.cluster_csr
    left = list(missing)
    for k in range(1, inst.m):
        (v, pos, _), c = min(
            ((best_cluster_insertion(naive, k, c, ptr, verts, inst.costs), c) for c in left), key=lambda x: x[0][2]
        )
        insert_at(naive, k, pos, v)
        left.remove(c)
    assert np.isclose(inst.tour_cost(fast), inst.tour_cost(naive))
    if not symmetric:  # a symmetric tour and its reverse tie
        assert list(inst.canonical(fast)) == list(inst.canonical(naive))


@settings(max_examples=40, deadline=None)
@given(partial=st.booleans(), fast=st.booleans(), **sizes)
def test_local_optimisation_keeps_tours_valid_and_never_worsens(partial, fast, seed, n, m, symmetric):
    inst = random_instance(seed, n, min(m, n), symmetric)
    p = problem(inst)
    tour = random_tour(inst, np.random.default_rng(seed))
    before = inst.tour_cost(tour)
    cost = opt_cycle(
        make_rng(seed),
        tour,
        inst.m,
        partial,
        fast,
        3,
        p.costs,
        p.cluster_of,
        p.ptr,
        p.verts,
        p.from_set,
        p.to_set,
        p.opt_iwork,
        p.opt_fwork,
    )
    inst.validate(tour)
    assert np.isclose(cost, inst.tour_cost(tour))
    assert cost <= before + 1e-9
    moved = tour.copy()
    moveopt_random(
        make_rng(seed),
        moved,
        inst.m,
        inst.m,
        p.costs,
        p.cluster_of,
        p.ptr,
        p.verts,
        p.from_set,
        p.to_set,
        p.opt_iwork,
        p.opt_fwork,
    )
    inst.validate(moved)
    assert inst.tour_cost(moved) <= cost + 1e-9


@settings(max_examples=60, deadline=None)
@given(data=st.data(), **sizes)
def test_reinsertion_scan_equals_removing_and_scanning(data, seed, n, m, symmetric):
    """moveopt's scan of the tour without position i finds what best_insertion finds on the
    tour with i removed: same vertex, same position, every i (the last one included)."""
    inst = random_instance(seed, n, min(m, n), symmetric, integral=data.draw(st.booleans()))
    p = problem(inst)
    tour = random_tour(inst, np.random.default_rng(seed))
    k = inst.m
    edges = np.zeros(k)
    fill_edges(tour, k, p.costs, edges)
    for i in range(k):
        saving = removal_delta(tour, k, i, p.costs)
        got = best_reinsertion(tour, edges, k, i, saving, p.costs, p.cluster_of, p.ptr, p.verts, p.from_set, p.to_set)
        short, short_edges = tour.copy(), edges.copy()
        k1 = remove_vertex(short, short_edges, k, i, p.costs)
        want = best_insertion(
            make_rng(0),
            short,
            short_edges,
            k1,
            inst.cluster_of[tour[i]],
            0.0,
            tour[i],
            i,
            saving,
            p.costs,
            p.ptr,
            p.verts,
            p.from_set,
            p.to_set,
        )
        assert got == want[:2]


def glns_moveopt(
    tour: list[int], costs: np.ndarray, members: list[list[int]], cluster_of: np.ndarray
) -> tuple[list[int], int]:
    """GLNS's moveopt as GLNS.jl writes it (remove, scan every position, insert), on lists and
    without bounds; returns the tour and its number of moves."""
    moves, start, improved = 0, 0, True
    while improved and moves < MAX_MOVES:
        improved = False
        for i in range(start, len(tour)):
            v0 = tour[i]
            a, b = tour[i - 1], tour[(i + 1) % len(tour)]
            delete = costs[a, v0] + costs[v0, b] - costs[a, b]
            short = tour[:i] + tour[i + 1 :]
            best_v, best_pos, best = v0, i, delete
            for pos in range(len(short)):
                x, y = short[pos - 1], short[pos]
                for v in members[cluster_of[v0]]:
                    d = costs[x, v] + costs[v, y] - costs[x, y]
                    if d < best:
                        best_v, best_pos, best = v, pos, d
            short.insert(best_pos, best_v)
            tour = short
            if best < delete:
                moves, start, improved = moves + 1, min(best_pos, i), True
                break
    return tour, moves


@settings(max_examples=60, deadline=None)
@given(**sizes)
def test_moveopt_is_glns_moveopt(seed, n, m, symmetric):
    """The bounded, in-place moveopt makes GLNS's moves, in GLNS's order, and no more than
    ``MAX_MOVES`` of them: the same tour as the plain transcription above."""
    inst = random_instance(seed, n, min(m, n), symmetric)
    p = problem(inst)
    members = [list(p.verts[p.ptr[c] : p.ptr[c + 1]]) for c in range(inst.m)]
    for trial in range(3):
        tour = random_tour(inst, np.random.default_rng([seed, trial]))
        want, _ = glns_moveopt(list(tour), inst.costs, members, inst.cluster_of)
        moveopt(tour, inst.m, p.costs, p.cluster_of, p.ptr, p.verts, p.from_set, p.to_set, p.opt_fwork)
        assert list(tour) == want


def test_moveopt_stops_after_its_tenth_move():
    """A tour far from a local optimum: moveopt stops at ``MAX_MOVES`` moves, where the shared
    move_opt (memetic's) goes on to a local optimum."""
    inst = random_instance(3, 60, 30, symmetric=True)
    p = problem(inst)
    members = [list(p.verts[p.ptr[c] : p.ptr[c + 1]]) for c in range(inst.m)]
    tour = random_tour(inst, np.random.default_rng(3))
    want, moves = glns_moveopt(list(tour), inst.costs, members, inst.cluster_of)
    assert moves == MAX_MOVES
    moveopt(tour, inst.m, p.costs, p.cluster_of, p.ptr, p.verts, p.from_set, p.to_set, p.opt_fwork)
    assert list(tour) == want
    _, more = glns_moveopt(want, inst.costs, members, inst.cluster_of)
    assert more > 0  # not a local optimum yet


@settings(max_examples=40, deadline=None)
@given(**sizes)
def test_reopt_finds_the_brute_force_best_vertex_choice(seed, n, m, symmetric):
    inst = random_instance(seed, n, min(m, n), symmetric)
    tour = random_tour(inst, np.random.default_rng(seed))
    order = inst.cluster_of[tour]
    ptr, verts = inst.cluster_csr
    reopt(tour, inst.m, inst.costs, inst.cluster_of, ptr, verts, *work_arrays(inst.n))
    brute = min(inst.tour_cost(choice) for choice in itertools.product(*[inst.clusters[c] for c in order]))
    assert np.isclose(inst.tour_cost(tour), brute)
    start = int(np.flatnonzero(order == inst.cluster_of[tour[0]])[0])
    assert list(inst.cluster_of[tour]) == list(np.roll(order, -start))


@settings(max_examples=60, deadline=None)
@given(values=st.lists(st.integers(0, 5), min_size=1, max_size=30), data=st.data())
def test_kth_smallest_and_rank_selection(values, data):
    a = np.array(values, dtype=np.float64)
    k = data.draw(st.integers(0, len(a) - 1))
    assert kth_smallest(a.copy(), len(a), k) == np.sort(a)[k]
    rng = make_rng(k)
    scratch = np.zeros(len(a))
    assert a[pdf_select(rng, a, len(a), 10.0, scratch)] == a.max()
    assert a[pdf_select(rng, a, len(a), -10.0, scratch)] == a.min()
    for power in INSERTION_POWERS:
        assert 0 <= pdf_select(rng, a, len(a), power, scratch) < len(a)


def test_rank_selection_favours_the_end_its_power_points_to():
    a = np.arange(20, dtype=np.float64)
    rng = make_rng(1)
    scratch = np.zeros(20)
    high = [a[pdf_select(rng, a, 20, 1.0, scratch)] for _ in range(2000)]
    low = [a[pdf_select(rng, a, 20, -1.0, scratch)] for _ in range(2000)]
    # power 1: the largest about half the time, the next a quarter, ...
    assert 0.45 < np.mean(np.array(high) == 19) < 0.55
    assert 0.45 < np.mean(np.array(low) == 0) < 0.55
    assert 0.2 < np.mean(np.array(high) == 18) < 0.3


@pytest.mark.parametrize("n", [1, 2, 3, 7, 1000, 2**31 - 1])
def test_below_draws_every_integer_under_n_and_none_else(n):
    rng = make_rng(n)
    draws = np.array([below(rng, n) for _ in range(4000)])
    assert draws.min() >= 0 and draws.max() < n
    if n <= 7:
        assert set(draws) == set(range(n))
        assert np.allclose(np.bincount(draws) / len(draws), 1 / n, atol=0.04)


def test_initial_tour_is_valid():
    inst = random_instance(3, 30, 8, symmetric=False)
    p = problem(inst)
    tour = np.zeros(inst.m, dtype=np.int64)
    random_insertion_tour(make_rng(0), tour, inst.m, p.costs, p.ptr, p.verts, p.from_set, p.to_set)
    inst.validate(tour)


@pytest.mark.parametrize("seed", range(6))
def test_finds_the_brute_force_optimum_of_tiny_instances(seed):
    inst = random_instance(seed, 7 + seed, 4 + seed % 3, symmetric=seed % 2 == 0)
    sol = ALNSSolver().solve(inst, Budget(work_limit=20_000), seed)
    assert sol.status is Status.OK
    assert np.isclose(sol.cost, brute_force_optimum(inst))


def test_same_seed_and_work_limit_give_the_same_tour():
    inst = random_instance(7, 60, 15, symmetric=False)
    solver = get("alns")
    a = solver.solve(inst, Budget(work_limit=1500), seed=5)
    b = solver.solve(inst, Budget(work_limit=1500), seed=5)
    assert a.status is Status.OK and a.tour == b.tour and a.cost == b.cost
    assert a.metadata["iterations"] == 1500 and a.metadata["stopped_by"] == "work_limit"


def test_batching_does_not_change_the_run():
    inst = random_instance(11, 50, 12, symmetric=True)
    params = parameters("default", inst.m)
    one_by_one = SearchState(inst, params, 3)
    for _ in range(700):
        one_by_one.advance(1)
    a = one_by_one.result("work_limit")
    at_once = SearchState(inst, params, 3)
    at_once.advance(700)
    b = at_once.result("work_limit")
    assert a.iterations == b.iterations == 700
    assert list(a.tour) == list(b.tour) and a.cost == b.cost


@pytest.mark.parametrize("mode", ["fast", "default", "slow"])
def test_every_mode_runs_to_its_own_stopping_rule(mode):
    inst = random_instance(5, 40, 8, symmetric=False)
    sol = ALNSSolver(mode=mode).solve(inst, Budget(), 0)
    assert sol.status is Status.OK
    assert sol.metadata["stopped_by"] == "converged"
    assert sol.metadata["cold_trials_started"] == parameters(mode, inst.m).cold_trials
    assert sol.cost >= brute_force_optimum(inst) - 1e-9


def test_a_zero_time_limit_is_a_timeout_without_a_tour():
    """A tour built after the limit does not count (the first tour counts inside it)."""
    inst = random_instance(2, 80, 16, symmetric=True)
    sol = ALNSSolver().solve(inst, Budget(time_limit=0.0), 0)
    assert sol.status is Status.TIMEOUT and sol.tour is None
    assert sol.metadata["stopped_by"] == "time_limit"
    sol = ALNSSolver().solve(inst, Budget(time_limit=1.0), 0)
    assert sol.status is Status.OK
    inst.validate(sol.tour)


@pytest.mark.parametrize("m", [1, 2])
def test_one_and_two_clusters(m):
    inst = random_instance(4, 6, m, symmetric=False)
    sol = ALNSSolver().solve(inst, Budget(work_limit=200), 0)
    best = 0.0 if m == 1 else brute_force_optimum(inst)
    assert sol.status is Status.OK and np.isclose(sol.cost, best)


def test_modes_are_glns_settings():
    d = parameters("default", 100)
    assert (
        d.num_iterations,
        d.cold_trials,
        d.warm_trials,
        d.prob_reopt,
        d.max_removals,
        d.latest_improvement,
        d.first_improvement,
        d.use_cheapest,
    ) == (6000, 5, 3, 1.0, 30, 3000, 1500, True)
    f = parameters("fast", 100)
    assert (
        f.num_iterations,
        f.cold_trials,
        f.warm_trials,
        f.prob_reopt,
        f.max_removals,
        f.use_cheapest,
        f.random_initial_tour,
    ) == (6000, 3, 2, 0.2, 10, False, False)
    s = parameters("slow", 100)
    assert (s.num_iterations, s.cold_trials, s.warm_trials, s.max_removals) == (15000, 10, 5, 40)
    assert parameters("default", 1000).max_removals == 100
    assert parameters("fast", 1000).max_removals == 20
    assert parameters("default", 100, cold_trials=2, num_iterations=10).num_iterations == 1000
    assert d.prob_accept == pytest.approx(10 / 6000) and d.min_removals == 2
    with pytest.raises(ValueError):
        parameters("turbo", 10)


ALLOCATIONS = """
import sys
from numba.core.runtime import rtsys
from gtspbench.instances.gtsplib import read_gtsplib
from solvers.alns.modes import parameters
from solvers.alns.search import COLD, SearchState

inst = read_gtsplib(sys.argv[1])
state = SearchState(inst, parameters("default", inst.m), 1)
state.advance(1)  # the initial tour (allocates once per cold trial)
counts = []
for n in (10, 400):
    before = rtsys.get_allocation_stats().alloc
    state.advance(n)
    counts.append(rtsys.get_allocation_stats().alloc - before)
print(counts[0], counts[1], int(state.progress.ist[COLD]))
"""


def test_the_iteration_loop_allocates_nothing():
    """NRT's allocation counter (each array argument from Python counts once per call): 10 and
    400 iterations of one cold trial allocate the same, so an iteration allocates nothing."""
    import os
    import subprocess
    import sys

    path = TESTS_DIR / "data" / "gtsplib" / "20kroA100.gtsp"
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    out = subprocess.run(
        [sys.executable, "-c", ALLOCATIONS, str(path)], env=env, check=True, capture_output=True, text=True
    ).stdout.split()
    few, many, cold = map(int, out)
    assert cold == 1  # still the first cold trial: no new initial tour was built
    assert few == many


# the only njit functions of the search that may allocate: they run once per trial or run
NEEDS_THE_RUNTIME = {"advance", "random_insertion_tour", "random_tour", "set_vertex_distances"}


def test_every_kernel_of_the_iteration_loop_is_allocation_free():
    """Every other compiled function of alns is :func:`allocation_free`, so the compiler, not
    only the counter above, rules out an allocation in the loop."""
    import importlib

    from numba.core.registry import CPUDispatcher

    kernels = {}
    for module in ("acceptance", "insertion", "localopt", "removal", "search", "selection", "weights"):
        for name, obj in vars(importlib.import_module(f"solvers.alns.{module}")).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__.startswith("solvers."):
                kernels[name] = obj
    assert set(kernels) > NEEDS_THE_RUNTIME and len(kernels) > 25
    free = {name for name, k in kernels.items() if k.targetoptions.get("_nrt") is False}
    assert free == set(kernels) - NEEDS_THE_RUNTIME


@pytest.mark.parametrize("symmetric", [True, False])
def test_integral_costs_are_searched_as_int32_on_the_float64_path(symmetric, monkeypatch):
    """Integral costs are stored as int32 (half the cache footprint, as the C++ GLNS does);
    every sum stays exact, so the search takes the same path as with the float64 matrix."""
    import solvers.alns.search as search

    inst = random_instance(5, 60, 15, symmetric)
    params = parameters("default", inst.m)
    runs = []
    for _ in range(2):
        state = SearchState(inst, params, 2)
        state.advance(1500)
        runs.append((state.problem.costs.dtype, state.problem.near_set.dtype, state.result("work_limit")))
        monkeypatch.setattr(search, "compact_costs", lambda c: np.ascontiguousarray(c, dtype=np.float64))
    (dtype, near_dtype, a), (ref_dtype, _, b) = runs
    assert dtype == near_dtype == np.int32 and ref_dtype == np.float64
    assert list(a.tour) == list(b.tour) and a.cost == b.cost
    assert problem(random_instance(5, 30, 8, symmetric, integral=False)).costs.dtype == np.float64
