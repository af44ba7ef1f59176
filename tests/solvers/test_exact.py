"""The exact solver: brute-force optima, honest status and bounds, the max-flow kernel."""

from __future__ import annotations

import itertools
import math
import subprocess
import sys

import numpy as np
import pytest
from helpers import REPO_ROOT, random_costs, random_labels
from hypothesis import given, settings
from hypothesis import strategies as st
from identities import current_hash

from gtspbench.analysis.references import references
from gtspbench.instance import Instance
from gtspbench.instances.families import generate
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.solver_api import Budget, Status
from gtspbench.store import RunRecord, Store
from solvers.exact import ExactSolver
from solvers.exact.branch_and_cut import BranchAndCut, Settings
from solvers.exact.maxflow import separate_cluster_pairs
from solvers.exact.upper_bound import initial_tour
from solvers.insertion import InsertionSolver
from solvers.kernels import cluster_optimise


def brute_force(inst: Instance) -> float:
    """Optimum by every cyclic cluster order (cluster 0 first) and exact vertex choice."""
    ptr, verts = inst.cluster_csr
    best = np.inf
    for rest in itertools.permutations(range(1, inst.m)):
        _, cost = cluster_optimise(np.array((0,) + rest, dtype=np.int64), inst.costs, ptr, verts)
        best = min(best, cost)
    return float(best)


def random_instance_of_kind(seed: int, n: int, m: int, kind: str = "euclidean") -> Instance:
    """Clusters by :func:`helpers.random_labels` (drawn first), then costs of ``kind``: Euclidean
    between points in [0, 100]^2, those rounded ("integral"), or a symmetric matrix that is not
    metric ("matrix")."""
    rng = np.random.default_rng(seed)
    labels = random_labels(rng, n, m)
    if kind == "matrix":
        costs = 10 * random_costs(rng, n, symmetric=True, integral=False)
    else:
        pts = rng.random((n, 2)) * 100
        costs = np.linalg.norm(pts[:, None] - pts[None], axis=2)
        if kind == "integral":
            costs = np.round(costs)
    return Instance(name=f"rand-{kind}-{seed}", cluster_of=labels, costs=costs)


def solve(inst: Instance, work_limit: int | None = None, **options):
    return ExactSolver(**options).solve(inst, Budget(work_limit=work_limit))


def _assert_least_cuts(lhs, k, m, threshold, pa, pb, val, sides):
    """Against every vertex set: each reported pair's cut is the least for that pair and below
    ``threshold``; a pair not reported has a violated cut only if another reported side cuts it."""
    masks = [np.array([(s >> i) & 1 for i in range(k)], dtype=bool) for s in range(2**k)]
    reported = {(a, b): (v, side) for a, b, v, side in zip(pa, pb, val, sides)}
    for a, b in itertools.combinations(range(m), 2):
        least = min(lhs(mask, a, b) for mask in masks)
        if (a, b) in reported:
            v, side = reported[(a, b)]
            assert v == least < threshold
            assert lhs(side, a, b) == v
        elif least < threshold:
            assert any(lhs(side, a, b) < threshold for _, side in reported.values())


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    n=st.integers(5, 11),
    m=st.integers(4, 6),
    kind=st.sampled_from(["euclidean", "integral", "matrix"]),
)
def test_finds_brute_force_optimum(seed, n, m, kind):
    inst = random_instance_of_kind(seed, n, min(m, n), kind)
    sol = solve(inst)
    opt = brute_force(inst)
    assert sol.status is Status.OPTIMAL
    assert sol.cost == pytest.approx(opt, rel=1e-9, abs=1e-9)
    assert sol.lower_bound <= sol.cost
    assert sol.cost - sol.lower_bound <= 1e-6 * max(1.0, sol.cost)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(6, 11), m=st.integers(4, 6), work=st.sampled_from([0, 1, 2]))
def test_bound_never_exceeds_optimum_and_status_is_honest(seed, n, m, work):
    inst = random_instance_of_kind(seed, n, min(m, n), "matrix")
    sol = solve(inst, work_limit=work)
    opt = brute_force(inst)
    assert sol.lower_bound <= opt + 1e-9
    assert sol.cost >= opt - 1e-9
    if sol.status is Status.OPTIMAL:
        assert sol.cost - sol.lower_bound <= 1e-6 * max(1.0, sol.cost)
    else:
        assert sol.status is Status.FEASIBLE
        assert sol.cost - sol.lower_bound > 1e-6 * max(1.0, sol.cost)
        assert sol.metadata["gap"] > 1e-6


def test_fixings_by_a_nodes_duals_hold_in_its_subtree_only_and_keep_the_optimum():
    """rand-matrix-35 (16 vertices, 7 clusters) branches over 4 nodes, and its nodes' duals fix
    columns for their subtrees: the optimum is still brute force's."""
    inst = random_instance_of_kind(35, 16, 7, "matrix")
    sol = solve(inst)
    assert sol.metadata["nodes"] >= 2 and sol.metadata["locally_fixed"] > 0
    assert sol.status is Status.OPTIMAL
    assert sol.cost == pytest.approx(brute_force(inst), rel=1e-9)


@pytest.fixture(scope="module")
def branched():
    """n50-m10-007: the root cut loop does not close it, two nodes do."""
    inst = generate("n50-m10", 7)
    full = solve(inst)
    assert full.status is Status.OPTIMAL and full.metadata["nodes"] > 0
    return inst, full


def test_root_only_leaves_a_gap_when_branching_is_needed(branched):
    inst, full = branched
    sol = solve(inst, work_limit=0)
    assert sol.status is Status.FEASIBLE
    assert 0 < sol.lower_bound < sol.cost
    assert sol.metadata["nodes"] == 0 and sol.metadata["gap"] > 1e-6
    assert full.lower_bound >= sol.lower_bound - 1e-9
    assert full.cost <= sol.cost + 1e-12


@pytest.mark.parametrize("fraction", [0.1, 0.5, 0.9])
def test_an_lp_cut_short_by_the_time_limit_is_never_a_proof(monkeypatch, branched, fraction):
    """Stop after a fraction of the LP solves a full run needs, as HiGHS does at its time
    limit (deterministic, no clock): the run must end ``timeout`` (the limit ended it), with
    its tour and a bound below the optimum, never ``optimal``."""
    from solvers.exact.model import GtspModel

    inst, full = branched
    optimum, stop_after = full.cost, int(fraction * full.metadata["lp_solves"])
    real = GtspModel.solve_lp
    calls = {"n": 0}

    def solve_lp(self, time_limit):
        calls["n"] += 1
        if calls["n"] > stop_after:
            self.infeasible, self.timed_out = False, True
            return None
        return real(self, time_limit)

    monkeypatch.setattr(GtspModel, "solve_lp", solve_lp)
    sol = solve(inst)
    assert sol.status is Status.TIMEOUT and sol.tour is not None
    assert sol.lower_bound is None or sol.lower_bound < optimum - 1e-9


@pytest.mark.parametrize("family,index", [("n100-m20", 5), ("small", 3)])
def test_pricing_formula_matches_highs_reduced_costs(family, index):
    """The reduced costs that price edges which are not columns (and give the Lagrangian
    bound) come from the rows' vertex sets; on the columns they must equal HiGHS's own."""
    from solvers.exact.branch_and_cut import BranchAndCut, Settings
    from solvers.exact.upper_bound import heuristic_tour

    inst = generate(family, index)
    bc = BranchAndCut(inst, heuristic_tour(inst, starts=1)[0], Settings(max_nodes=0))
    bc.run()
    point = bc.model.solve_lp(60.0)
    cols = np.flatnonzero(bc.model.active & ~bc.fixed[: bc.n_edges])
    assert len(bc.model.cuts) > 50 and cols.size > 100
    priced = bc.model.reduced_costs(point.row_duals)[cols]
    assert np.allclose(priced, point.reduced_costs[cols], atol=1e-9)


@pytest.mark.parametrize("family,index", [("n100-m20", 5), ("small", 3)])
def test_the_vertex_reduced_costs_match_highs_and_the_bound_meets_the_lp(family, index):
    """The y reduced costs computed from the rows equal HiGHS's; at the LP's duals the
    Lagrangian bound equals its objective plus the negative reduced costs of the edges that
    are not columns."""
    from solvers.exact.branch_and_cut import BranchAndCut, Settings
    from solvers.exact.upper_bound import heuristic_tour

    inst = generate(family, index)
    bc = BranchAndCut(inst, heuristic_tour(inst, starts=1)[0], Settings(max_nodes=0))
    bc.run()
    point = bc.model.solve_lp(60.0)
    pi = bc.model.feasible_duals(point.row_duals)
    assert np.allclose(bc.model.vertex_reduced_costs(pi), point.reduced_costs[bc.n_edges :], atol=1e-9)
    _, rc, lagrangian = bc._priced(point)
    expected = point.objective + float(np.minimum(rc, 0.0).sum())
    assert bc.bound_of(lagrangian) == pytest.approx(expected, rel=1e-9, abs=1e-9)


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(8, 11), m=st.integers(4, 5))
def test_the_lagrangian_bound_of_any_duals_is_below_the_optimum(seed, n, m):
    """The bound holds for every dual vector, not only HiGHS's optimal one: duals perturbed at
    random (signs clipped by the rows' senses) never bound above brute force."""
    from solvers.exact.branch_and_cut import BranchAndCut, Settings
    from solvers.exact.upper_bound import heuristic_tour

    inst = random_instance_of_kind(seed, n, m)
    optimum = brute_force(inst)
    bc = BranchAndCut(inst, heuristic_tour(inst, starts=1)[0], Settings(max_nodes=0))
    bc.run()
    point = bc.model.solve_lp(60.0)
    rng = np.random.default_rng(seed)
    for scale in (0.0, 0.01, 0.3, 3.0):
        duals = point.row_duals + scale * rng.standard_normal(point.row_duals.shape)
        point.row_duals[:] = duals
        _, _, lagrangian = bc._priced(point)
        bound = bc.bound_of(lagrangian)
        assert math.isfinite(bound) and bound <= optimum + 1e-9 * max(1.0, optimum)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_three_clusters_or_fewer_by_enumeration(m):
    for seed in range(5):
        inst = random_instance_of_kind(seed, 7, m, "matrix")
        sol = solve(inst)
        assert sol.status is Status.OPTIMAL
        assert sol.metadata["method"] == "enumeration"
        if m == 1:
            assert sol.cost == 0.0
        else:
            assert sol.cost == pytest.approx(brute_force(inst), rel=1e-12)


def test_two_clusters_use_the_edge_twice():
    costs = np.array([[0, 1, 5], [1, 0, 2], [5, 2, 0]], dtype=float)
    inst = Instance(name="two", cluster_of=np.array([0, 1, 1]), costs=costs)
    sol = solve(inst)
    assert sol.cost == 2.0 and sol.status is Status.OPTIMAL


def test_an_lp_highs_leaves_unknown_is_solved_again_from_a_cleared_solver():
    """After the warm-up's solves, one LP of warehouse-003's cut loop ended ``kUnknown`` and
    the run failed (bench, exact 3); from a cleared solver the same LP is optimal."""
    solver = ExactSolver()
    solver.warm_up()
    inst = generate("warehouse", 3)
    sol = solver.solve(inst, Budget())
    assert sol.status is Status.OPTIMAL, sol.message
    assert sol.cost == sol.lower_bound


def test_the_warm_up_compiles_the_separation_kernels():
    """In a fresh process: the warm-up instance's root LP is a tour at once, so its solves
    never separate; with a cold numba cache the first timed solve of each worker once paid
    the max-flow kernels' compilation (3 s on n20-m4)."""
    code = (
        "from solvers.exact import ExactSolver; from solvers.exact import maxflow as mf; "
        "ExactSolver().warm_up(); "
        "print(all(f.signatures for f in (mf._prepare_pairs, mf._scan_pairs)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO_ROOT, timeout=600)
    assert out.stdout.strip() == "True", out.stderr[-2000:]


def test_integral_costs_give_an_integral_bound():
    inst = random_instance_of_kind(3, 11, 5, "integral")
    sol = solve(inst, work_limit=0)
    assert sol.lower_bound == int(sol.lower_bound)


def test_a_rounded_bound_within_the_tolerance_closes_the_gap():
    """With integral costs above 10^6, 1e-6 UB is more than one unit: a proven (rounded)
    bound two units below the incumbent is within the tolerance, and must read as closed
    (it was rounded a second time and read as open: 10C1k.0 ended ``feasible``)."""
    base = random_instance_of_kind(3, 11, 5, "integral")
    inst = Instance(name="large-integral", cluster_of=base.cluster_of, costs=base.costs * 10**6)
    tour, _, _ = initial_tour(inst, None, 1, None)
    bc = BranchAndCut(inst, tour, Settings(max_nodes=0))
    tolerance = bc.settings.gap_tolerance * bc.ub
    assert tolerance > 2
    bc.lb = bc.ub - 2
    assert bc.closed()
    bc.lb = bc.ub - math.floor(tolerance) - 1
    assert not bc.closed()


def asymmetric_instance(seed: int, n: int, m: int, integral: bool = False) -> Instance:
    """Random arc costs: c_uv and c_vu drawn apart, so a tour and its reverse differ."""
    rng = np.random.default_rng(seed)
    labels = rng.permutation(np.concatenate([np.arange(m), rng.integers(0, m, n - m)]))
    costs = rng.random((n, n)) * 100
    if integral:
        costs = np.round(costs)
    return Instance(name=f"asym-{seed}", cluster_of=labels, costs=costs)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(6, 9), m=st.integers(3, 5), integral=st.booleans())
def test_asymmetric_finds_brute_force_optimum(seed, n, m, integral):
    inst = asymmetric_instance(seed, n, m, integral)
    assert not inst.is_symmetric
    sol = solve(inst)
    opt = brute_force(inst)
    assert sol.status is Status.OPTIMAL
    assert sol.cost == pytest.approx(opt, rel=1e-9, abs=1e-9)
    assert inst.tour_cost(sol.tour) == pytest.approx(sol.cost, rel=1e-12)
    assert sol.lower_bound <= sol.cost + 1e-9
    assert sol.cost - sol.lower_bound <= 1e-6 * max(1.0, sol.cost)


@pytest.mark.parametrize("m", [2, 3])
def test_asymmetric_enumeration_of_two_or_three_clusters(m):
    for seed in range(5):
        inst = asymmetric_instance(seed, 7, m)
        sol = solve(inst)
        assert sol.status is Status.OPTIMAL and sol.metadata["method"] == "enumeration"
        assert sol.cost == pytest.approx(brute_force(inst), rel=1e-12)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(7, 9), m=st.integers(4, 5), work=st.sampled_from([0, 1]))
def test_asymmetric_bound_never_exceeds_optimum_and_status_is_honest(seed, n, m, work):
    inst = asymmetric_instance(seed, n, m)
    sol = solve(inst, work_limit=work)
    opt = brute_force(inst)
    assert sol.lower_bound <= opt + 1e-9 and sol.cost >= opt - 1e-9
    if sol.status is Status.OPTIMAL:
        assert sol.cost - sol.lower_bound <= 1e-6 * max(1.0, sol.cost)
    else:
        assert sol.status is Status.FEASIBLE
        assert sol.metadata["gap"] > 1e-6


def one_way_instance() -> Instance:
    """Clusters 0..4 of two vertices; going up the cluster order costs 1 an arc, every other
    arc 50, so the optimum runs one way round and its reverse costs about 50 times more."""
    cluster_of = np.repeat(np.arange(5), 2)
    up = (cluster_of[None, :] - cluster_of[:, None]) % 5 == 1
    costs = np.where(up, 1.0, 50.0)
    costs[cluster_of == 3, :] += 7.0  # vertex choice matters too: leave cluster 3 from 7
    costs[7, cluster_of == 4] = 1.0
    return Instance(name="one-way", cluster_of=cluster_of, costs=costs)


def test_highly_asymmetric_instance_goes_the_cheap_way_round():
    inst = one_way_instance()
    sol = solve(inst)
    assert sol.status is Status.OPTIMAL
    assert sol.cost == brute_force(inst) == 5.0
    assert inst.tour_cost(sol.tour[::-1]) == 4 * 50.0 + 57.0
    assert 7 in sol.tour
    assert sol.metadata["method"] == "directed branch-and-cut"


def test_asymmetric_gtsplib_4br17_reaches_its_published_optimum(gtsplib_path):
    """4br17 (Fischetti, Salazar-Gonzalez and Toth 1997): optimum 31."""
    inst = read_gtsplib(gtsplib_path / "4br17.gtsp")
    assert not inst.is_symmetric
    sol = solve(inst)
    assert sol.status is Status.OPTIMAL
    assert sol.cost == brute_force(inst) == 31
    assert sol.lower_bound == 31


def test_asymmetric_gtsplib_10ftv47_needs_the_mip_and_meets_brute_force(gtsplib_path):
    inst = read_gtsplib(gtsplib_path / "10ftv47.gtsp")
    sol = solve(inst)
    assert sol.status is Status.OPTIMAL and sol.metadata["mip_solves"] >= 1
    assert sol.metadata["root_bound"] < sol.cost == brute_force(inst) == sol.lower_bound


def test_asymmetric_solves_are_deterministic_and_keep_the_work_limit():
    """asym-2 (40 vertices, 12 clusters) needs three MIP solves: three nodes leave a gap."""
    inst = asymmetric_instance(2, 40, 12, integral=True)
    a, b = solve(inst, work_limit=3), solve(inst, work_limit=3)
    assert a.tour == b.tour and a.lower_bound == b.lower_bound
    assert a.metadata["nodes"] == b.metadata["nodes"] <= 3
    assert a.status is Status.FEASIBLE and a.lower_bound == int(a.lower_bound) < a.cost
    full = solve(inst)
    assert full.status is Status.OPTIMAL and full.metadata["mip_solves"] > 1
    assert a.lower_bound <= full.cost <= a.cost


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(2, 8), m=st.integers(2, 4), threshold=st.integers(1, 150))
def test_directed_min_cut_matches_enumeration(seed, k, m, threshold):
    """With arcs, each reported cut is the least x(delta+(S)) + y(C_a \\ S) + y(C_b & S) over
    all S, and its S attains it; a skipped pair is violated by a reported cut or has none."""
    rng = np.random.default_rng(seed)
    m = min(m, k)
    clusters = rng.permutation(np.concatenate([np.arange(m), rng.integers(0, m, k - m)]))
    tail, head = np.nonzero((clusters[:, None] != clusters[None, :]) & (rng.random((k, k)) < 0.6))
    tail, head = tail.astype(np.int64), head.astype(np.int64)
    xcap = rng.integers(0, 50, tail.size).astype(np.int64)
    ycap = rng.integers(0, 50, k).astype(np.int64)
    cverts = np.argsort(clusters, kind="stable").astype(np.int64)
    cptr = np.zeros(m + 1, dtype=np.int64)
    cptr[1:] = np.cumsum(np.bincount(clusters, minlength=m))
    pa, pb, val, sides = separate_cluster_pairs(k, tail, head, xcap, ycap, cptr, cverts, threshold, directed=True)

    def lhs(mask, a, b):
        leaving = xcap[mask[tail] & ~mask[head]].sum()
        return leaving + ycap[(clusters == a) & ~mask].sum() + ycap[(clusters == b) & mask].sum()

    _assert_least_cuts(lhs, k, m, threshold, pa, pb, val, sides)


def test_family_instances_and_determinism():
    for family in ("n20-m4", "n50-m10"):
        inst = generate(family, 1)
        a, b = solve(inst, work_limit=50), solve(inst, work_limit=50)
        assert a.status is Status.OPTIMAL
        assert a.tour == b.tour and a.lower_bound == b.lower_bound
        assert a.metadata["nodes"] == b.metadata["nodes"]


def test_a_given_initial_tour_is_the_start():
    inst = generate("n50-m10", 2)
    opt = solve(inst)
    given = solve(inst, initial_tour=opt.tour, heuristic_starts=1)
    assert given.metadata["start_cost"] == pytest.approx(opt.cost)
    assert given.metadata["start_source"] in ("given", "heuristic")  # a tie may go either way
    assert solve(inst, heuristic_starts=1).metadata["start_source"] == "heuristic"


def test_no_store_is_read_on_the_solve_path():
    """A warm start from a store is the caller's: the store's code is not on exact's solve path
    (an edit of it retires no exact row), and the option is refused."""
    from gtspbench.errors import ConfigError
    from gtspbench.fingerprint import SourceTree, solve_path

    assert not any(m.startswith("gtspbench.store") for m in solve_path(SourceTree.current(), "solvers.exact"))
    with pytest.raises(ConfigError, match="store"):
        ExactSolver(store="results/gtspbench.sqlite")


def _record(inst: Instance, solver: str, sol) -> RunRecord:
    return RunRecord(
        family=inst.family,
        instance=inst.name,
        n=inst.n,
        m=inst.m,
        solver=solver,
        solver_name=solver,
        solver_version="1",
        options={},
        seed=0,
        budget="default",
        time_limit=None,
        work_limit=None,
        config_hash=current_hash(solver, solver),
        tour=sol.tour,
        cost=sol.cost,
        lower_bound=sol.lower_bound,
        status=sol.status.value,
        message="",
        wall_s=sol.wall_s,
        cpu_s=sol.cpu_s,
        metadata={},
        machine={},
    )


def test_no_stored_cost_below_a_certified_optimum(tmp_path):
    """Certified optima from exact, heuristic tours beside them: references() finds no
    conflict, marks them certified, and the heuristics' gaps are >= 0."""
    with Store(tmp_path / "s.sqlite") as store:
        for index in range(4):
            inst = generate("n50-m10", index)
            store.add(_record(inst, "exact", solve(inst)))
            store.add(_record(inst, "insertion", InsertionSolver().solve(inst, Budget())))
        runs = store.runs()
    refs = references(runs)
    assert refs["certified"].all()
    heur = runs[runs["solver"] == "insertion"].set_index(["family", "instance"])
    assert (heur["cost"] >= refs.loc[heur.index, "optimum"] * (1 - 1e-9)).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(2, 8), m=st.integers(2, 4), threshold=st.integers(1, 150))
def test_pairwise_min_cut_matches_enumeration(seed, k, m, threshold):
    """Each cut the kernel reports for a cluster pair is the least GSEC left-hand side
    x(delta(S)) + 2 y(C_a \\ S) + 2 y(C_b & S) over all vertex sets S, and its S attains it;
    a pair it skips is violated by a reported cut or has no cut below the threshold."""
    rng = np.random.default_rng(seed)
    m = min(m, k)
    clusters = rng.permutation(np.concatenate([np.arange(m), rng.integers(0, m, k - m)]))
    iu, iv = np.triu_indices(k, 1)
    keep = (clusters[iu] != clusters[iv]) & (rng.random(iu.size) < 0.7)
    eu, ev = iu[keep].astype(np.int64), iv[keep].astype(np.int64)
    ecap = rng.integers(0, 50, eu.size).astype(np.int64)
    ycap = rng.integers(0, 50, k).astype(np.int64)
    cverts = np.argsort(clusters, kind="stable").astype(np.int64)
    cptr = np.zeros(m + 1, dtype=np.int64)
    cptr[1:] = np.cumsum(np.bincount(clusters, minlength=m))
    pa, pb, val, sides = separate_cluster_pairs(k, eu, ev, ecap, ycap, cptr, cverts, threshold)

    def lhs(mask, a, b):
        cross = ecap[mask[eu] != mask[ev]].sum()
        return cross + ycap[(clusters == a) & ~mask].sum() + ycap[(clusters == b) & mask].sum()

    _assert_least_cuts(lhs, k, m, threshold, pa, pb, val, sides)


def _option(h, name: str):
    """A HiGHS option's value (highspy 1.16 returns (status, value), older ones the value)."""
    value = h.getOptionValue(name)
    return value[1] if isinstance(value, tuple) else value


def test_highs_runs_on_one_thread():
    """One worker slot is one core: the LP's HiGHS object asks for one thread and a serial
    LP, and a scheduler left with more threads by an earlier HiGHS run in the process (here
    threads=2) is replaced by a one-thread one at exact's first run."""
    import highspy

    from solvers.exact.branch_and_cut import BranchAndCut, Settings

    highspy.Highs.resetGlobalScheduler(True)  # earlier tests' solves made a 1-thread one
    other = highspy.Highs()
    other.setOptionValue("output_flag", False)
    other.setOptionValue("threads", 2)
    other.addCols(1, np.ones(1), np.zeros(1), np.ones(1), 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0))
    other.run()
    assert highspy.Highs.getThreadSchedulerNumThreads() == 2
    inst = generate("n20-m4", 1)
    bc = BranchAndCut(inst, solve(inst).tour, Settings(max_nodes=0))
    assert _option(bc.model.h, "threads") == 1
    assert _option(bc.model.h, "parallel") == "off"
    bc.run()
    assert bc.stats.lp_solves > 0
    assert highspy.Highs.getThreadSchedulerNumThreads() == 1


def test_a_timed_solve_holds_blas_at_one_thread(monkeypatch):
    """The pricing's matrix products run on one BLAS thread during a solve, whatever the
    process's default (2 threads made a solve use 1.7-1.8 cores)."""
    from threadpoolctl import threadpool_info

    from solvers.exact import model

    seen = []
    real = model.GtspModel.reduced_costs

    def reduced_costs(self, *args, **kwargs):
        seen.append({lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"})
        return real(self, *args, **kwargs)

    monkeypatch.setattr(model.GtspModel, "reduced_costs", reduced_costs)
    sol = ExactSolver().solve(generate("n50-m10", 7), Budget(time_limit=30.0))
    assert sol.status is Status.OPTIMAL
    assert seen and all(threads <= {1} for threads in seen), seen


def test_deadline_path_gives_the_same_optimum():
    """The timed path (its own start-tour steps and batched separation) certifies the same
    optima as the untimed one."""
    for family, index in (("n20-m4", 3), ("n50-m10", 7), ("n50-m10", 2)):
        inst = generate(family, index)
        untimed, timed = solve(inst), ExactSolver().solve(inst, Budget(time_limit=60.0))
        assert untimed.status is timed.status is Status.OPTIMAL
        assert timed.cost == pytest.approx(untimed.cost, rel=1e-12)


def test_asymmetric_solve_keeps_its_time_limit():
    """dubins-000 (217 vertices, 28 clusters) needs about a minute: at 3 s HiGHS's MIP is
    stopped by the deadline callback, with the tour and bound proven by then.  Generous
    margin for a loaded machine: the time spent waiting for a core is taken off."""
    from gtspbench.run.machine import run_queue_wait

    inst = read_gtsplib(REPO_ROOT / "datasets" / "dubins" / "dubins-000.gtsp")
    solver = ExactSolver()
    solver.warm_up()
    waited = run_queue_wait()
    sol = solver.solve(inst, Budget(time_limit=3.0))
    assert sol.status is Status.TIMEOUT
    assert sol.wall_s - (run_queue_wait() - waited) <= 4.5
    assert sol.lower_bound is not None and 0 < sol.lower_bound < sol.cost
    assert sol.cost == pytest.approx(inst.tour_cost(sol.tour), rel=1e-12)


def test_removed_columns_keep_points_and_cuts_in_the_full_space():
    """After :meth:`ArcModel.remove` the MIP still takes and returns full-space points, and a
    cut's terms on removed columns are dropped (those columns are 0): with every arc off one
    tour removed, that tour is the only point left."""
    from solvers.exact.directed_model import ArcCut, ArcModel

    rng = np.random.default_rng(5)
    cluster_of = np.repeat(np.arange(4), 2)
    inst = Instance(name="r", cluster_of=cluster_of, costs=random_costs(rng, 8, symmetric=False, integral=True))
    model = ArcModel(inst)
    tour = np.array([0, 3, 4, 7])
    point = model.point_of(tour)
    arcs_off = np.flatnonzero(point[: model.n_arcs] == 0)
    model.remove(arcs_off)
    assert model.h.getNumCol() == model.n_cols - arcs_off.size
    on_tour = int(model.arc_id[0, 3])
    nonzeros = model.h.getNumNz()
    model.add([ArcCut(np.array([arcs_off[0], on_tour]), np.ones(2), 1.0, np.inf, b"test")])
    assert model.h.getNumNz() == nonzeros + 1  # the removed arc's term dropped
    model.make_integral()
    result = model.solve_mip(None, None, point)
    assert result.values is not None
    np.testing.assert_array_equal(np.round(result.values), point)
    assert result.objective == pytest.approx(inst.tour_cost(tour))


# two triangles of clusters at z = 1/2 joined by three pairs at z = 1: every GSEC holds, the
# blossom of either triangle is violated by 1/2
HALF_INTEGRAL = [(0, 1, 0.5), (1, 2, 0.5), (0, 2, 0.5), (3, 4, 0.5), (4, 5, 0.5), (3, 5, 0.5)]
HALF_INTEGRAL += [(0, 3, 1.0), (1, 4, 1.0), (2, 5, 1.0)]


def _every_tour(m: int):
    """Every tour of 2-vertex clusters 0..m-1 (vertices 2c, 2c + 1), as its vertex sequence."""
    for rest in itertools.permutations(range(1, m)):
        for choice in itertools.product((0, 1), repeat=m):
            yield [2 * c + choice[c] for c in (0, *rest)]


@pytest.mark.parametrize("directed", [False, True])
def test_a_cluster_blossom_cuts_a_half_integral_point_and_holds_for_every_tour(directed):
    """The row found at the half-integral point must cut it and hold for every tour of the
    instance (all cluster orders, vertex choices and, for arcs, both directions)."""
    from solvers.exact.cuts import Separator
    from solvers.exact.directed_cuts import ArcSeparator
    from solvers.exact.directed_model import ArcModel
    from solvers.exact.model import inter_cluster_edges

    rng = np.random.default_rng(3)
    cluster_of = np.repeat(np.arange(6), 2)
    costs = random_costs(rng, 12, symmetric=not directed, integral=False)
    if directed:
        sep = ArcSeparator(ArcModel(Instance(name="h", cluster_of=cluster_of, costs=costs)), cluster_of, costs)
        u, index_of = sep.tail, sep.model.arc_id
    else:
        eu, ev = inter_cluster_edges(cluster_of)
        sep = Separator(cluster_of, costs, eu, ev)
        sep.alive = np.ones(eu.size, dtype=bool)
        u = eu
        index_of = np.full((12, 12), -1)
        index_of[eu, ev] = index_of[ev, eu] = np.arange(eu.size)
    x = np.zeros(u.size)
    for a, b, value in HALF_INTEGRAL:  # the first vertex of each cluster is the visited one
        x[index_of[2 * a, 2 * b]] = value
    cuts = sep.cluster_blossoms(x, 1e-3)
    assert cuts
    for cut in cuts:
        assert x[cut.index].sum() == pytest.approx(cut.upper + 0.5)
        for tour in _every_tour(6):
            for order in (tour, tour[::-1]) if directed else (tour,):
                on = np.zeros(u.size)
                on[index_of[order, order[1:] + order[:1]]] = 1.0
                assert on[cut.index].sum() <= cut.upper + 1e-12


def test_blossom_rows_take_the_edges_priced_in_later(gtsplib_path):
    """A blossom row holds a handle and teeth; an edge that becomes a column after the row was
    added must join it exactly where the row's sets say, in HiGHS's matrix as in the pricing."""
    from solvers.exact.blossoms import Blossom
    from solvers.exact.upper_bound import heuristic_tour

    inst = read_gtsplib(gtsplib_path / "11eil51.gtsp")
    bc = BranchAndCut(inst, heuristic_tour(inst, starts=1)[0], Settings(max_nodes=0))
    assert bc.model.active.sum() < bc.n_edges / 2  # the sparse core
    handle = np.isin(np.arange(inst.m), [0, 1, 2])
    row = bc.sep.blossom_row(Blossom(handle, [(0, 3), (1, 4), (2, 5)], 100.0))
    bc.model.add([row])
    bc._activate(np.arange(bc.n_edges))  # every edge a column now
    matrix = bc.model.h.getLp().a_matrix_
    starts, index, value = np.asarray(matrix.start_), np.asarray(matrix.index_), np.asarray(matrix.value_)
    in_row = np.zeros(bc.n_edges)
    for e in range(bc.n_edges):
        entries = slice(starts[bc.model.edge_col[e]], starts[bc.model.edge_col[e] + 1])
        in_row[e] = value[entries][index[entries] == bc.model.first_cut_row].sum()
    cu, cv = inst.cluster_of[bc.eu], inst.cluster_of[bc.ev]
    pair = np.minimum(cu, cv) * inst.m + np.maximum(cu, cv)
    expected = (handle[cu] & handle[cv]) | np.isin(pair, [3, inst.m + 4, 2 * inst.m + 5])
    assert expected.sum() > 0 and np.array_equal(in_row, expected.astype(float))
    # the pricing's view of the same row: a dual of 1 on it alone lowers exactly those edges
    duals = np.zeros(bc.model.n_rows)
    duals[bc.model.first_cut_row] = 1.0
    assert np.allclose(bc.model.edge_cost - bc.model.reduced_costs(duals), expected)


def test_the_tree_separates_blossoms_only_where_they_raised_the_root_bound():
    """Two triangles of one-vertex clusters joined by a perfect matching (cost 0; triangle
    edges 1, the rest 10): the GSEC bound is 3 (halves on the triangles, the matching at 1)
    and every tour costs 4, so the blossoms close the whole root gap; on warehouse-005 they
    close none and the tree goes without them."""
    costs = np.full((6, 6), 10.0)
    for a, b in [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5), (3, 5)]:
        costs[a, b] = costs[b, a] = 1.0
    for a, b in [(0, 3), (1, 4), (2, 5)]:
        costs[a, b] = costs[b, a] = 0.0
    np.fill_diagonal(costs, 0.0)
    inst = Instance(name="triangles", cluster_of=np.arange(6), costs=costs)
    with_blossoms = ExactSolver().solve(inst, Budget(work_limit=0))
    assert with_blossoms.status is Status.OPTIMAL and with_blossoms.cost == 4.0
    assert with_blossoms.metadata["blossom_root_gain"] == pytest.approx(1.0)
    without = ExactSolver(cluster_blossoms=0).solve(inst, Budget(work_limit=0))
    assert without.lower_bound == pytest.approx(3.0) and without.status is not Status.OPTIMAL

    warehouse = generate("warehouse", 5)
    sol = ExactSolver().solve(warehouse, Budget(work_limit=0))
    assert sol.metadata["blossom_root_gain"] == pytest.approx(0.0, abs=1e-9)
    assert sol.metadata["blossoms_in_tree"] is False
