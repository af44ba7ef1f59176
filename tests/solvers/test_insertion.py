import itertools

import numpy as np
import pytest

from gtspbench.instances.families import FAMILIES, generate
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.registry import get
from gtspbench.solver_api import Budget, Status
from solvers.kernels import cluster_optimise


@pytest.mark.parametrize("family", FAMILIES)
def test_valid_tours_on_every_family(family):
    solver = get("insertion")
    for i in range(3):
        inst = generate(family, i)
        sol = solver.solve(inst, Budget(), seed=0)
        assert sol.status is Status.OK
        assert sol.tour[0] == 0, "tours are stored starting at the depot"
        assert sol.cost == pytest.approx(inst.tour_cost(sol.tour))


def test_its_vertices_are_optimal_for_its_cluster_order():
    inst = generate("n50-m10", 4)
    sol = get("insertion").solve(inst, Budget(), 0)
    ptr, verts = inst.cluster_csr
    _, best = cluster_optimise(inst.cluster_of[np.array(sol.tour)], inst.costs, ptr, verts)
    assert sol.cost == pytest.approx(best)


def test_never_below_the_brute_force_optimum():
    inst = generate("n20-m4", 0)
    ptr, verts = inst.cluster_csr
    optimum = min(
        cluster_optimise(np.array((0,) + p), inst.costs, ptr, verts)[1]
        for p in itertools.permutations(range(1, inst.m))
    )
    assert get("insertion").solve(inst, Budget(), 0).cost >= optimum - 1e-12


def test_work_limit_counts_start_vertices(gtsplib_path):
    inst = read_gtsplib(gtsplib_path / "10ftv47.gtsp")  # asymmetric, no depot
    one = get("insertion").solve(inst, Budget(work_limit=1), 0)
    assert one.status is Status.OK and one.metadata["starts_tried"] == 1
    full = get("insertion").solve(inst, Budget(), 0)
    assert full.cost <= one.cost
