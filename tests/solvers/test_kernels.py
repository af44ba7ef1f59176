"""The shared kernels against brute force on small random instances."""

import itertools

import numpy as np
from helpers import random_instance
from hypothesis import given, settings
from hypothesis import strategies as st

from gtspbench.instance import Instance
from solvers.kernels import (
    cheapest_insertion_tour,
    cluster_optimise,
    cluster_optimise_into,
    move_opt,
    tour_length,
)


def brute_best_vertices(inst: Instance, order: np.ndarray) -> float:
    return min(inst.tour_cost(choice) for choice in itertools.product(*[inst.clusters[c] for c in order]))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(4, 9), m=st.integers(1, 4), symmetric=st.booleans())
def test_cluster_optimise_is_the_best_vertex_choice(seed, n, m, symmetric):
    inst = random_instance(seed, n, min(m, n), symmetric)
    ptr, verts = inst.cluster_csr
    order = np.random.default_rng(seed).permutation(inst.m)
    tour, cost = cluster_optimise(order, inst.costs, ptr, verts)
    inst.validate(tour)
    assert np.isclose(cost, inst.tour_cost(tour))
    assert np.isclose(cost, brute_best_vertices(inst, order))
    # the tour keeps the cyclic cluster order
    start = int(np.flatnonzero(order == inst.cluster_of[tour[0]])[0])
    assert list(inst.cluster_of[tour]) == list(np.roll(order, -start))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(4, 12), m=st.integers(2, 6), symmetric=st.booleans())
def test_move_opt_never_worsens_and_keeps_tours_valid(seed, n, m, symmetric):
    inst = random_instance(seed, n, min(m, n), symmetric)
    ptr, verts = inst.cluster_csr
    tour = cheapest_insertion_tour(0, inst.costs, inst.cluster_of, ptr, verts)
    inst.validate(tour)
    before = tour_length(tour, inst.m, inst.costs)
    gain = move_opt(tour, inst.m, inst.costs, inst.cluster_of, ptr, verts)
    inst.validate(tour)
    after = inst.tour_cost(tour)
    assert gain >= 0
    assert after <= before + 1e-9
    assert np.isclose(before - after, gain)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(4, 9), m=st.integers(1, 4), symmetric=st.booleans())
def test_cluster_optimise_into_fills_given_arrays_with_the_same_tour(seed, n, m, symmetric):
    """The allocation-free form (work arrays longer than needed, stale contents) gives the
    allocating form's tour and cost exactly."""
    inst = random_instance(seed, n, min(m, n), symmetric)
    ptr, verts = inst.cluster_csr
    order = np.random.default_rng(seed).permutation(inst.m)
    tour, cost = cluster_optimise(order, inst.costs, ptr, verts)
    padded = np.concatenate([order, [-7, -7]])
    out = np.full(inst.m + 2, -1, dtype=np.int64)
    got = cluster_optimise_into(
        padded,
        inst.m,
        inst.costs,
        ptr,
        verts,
        np.full(inst.m + 2, 99, dtype=np.int64),
        np.full(n + 1, -5.0),
        np.full(n + 1, 3, dtype=np.int64),
        out,
    )
    assert got == cost
    assert list(out[: inst.m]) == list(tour)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(0, 9))
def test_tour_length_closes_the_cycle(seed, k):
    inst = random_instance(seed, 9, 9, symmetric=False)
    tour = np.random.default_rng(seed).permutation(9)[:k].astype(np.int64)
    want = sum(inst.costs[tour[i], tour[(i + 1) % k]] for i in range(k)) if k else 0.0
    assert tour_length(tour, k, inst.costs) == want


def test_compact_costs_are_int32_exactly_when_every_cost_is_an_integer_that_fits():
    from solvers.kernels.matrix import INT32_MAX, compact_costs

    integral = np.array([[0.0, 3.0], [7.0, 0.0]])
    assert compact_costs(integral).dtype == np.int32
    assert np.array_equal(compact_costs(integral), integral)
    assert compact_costs(integral + 0.5).dtype == np.float64
    assert compact_costs(np.array([[0.0, INT32_MAX + 1.0], [1.0, 0.0]])).dtype == np.float64


def test_an_allocation_free_kernel_is_compiled_without_the_runtime():
    """numba honours the switch: an allocation that plain ``njit`` compiles is refused, and a
    kernel that allocates nothing (a row view is not an allocation) runs."""
    import numba
    import pytest

    from solvers.kernels.jit import allocation_free

    @allocation_free
    def allocates(n):
        return np.zeros(n)[0]

    @allocation_free
    def row_sum(a, r):
        row = a[r]
        total = 0.0
        for x in row:
            total += x
        return total

    assert numba.njit(allocates.py_func)(3) == 0.0
    with pytest.raises(numba.core.errors.NumbaError):
        allocates(3)
    assert row_sum(np.arange(6.0).reshape(2, 3), 1) == 12.0
