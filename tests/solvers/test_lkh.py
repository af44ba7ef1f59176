"""The ``lkh`` solver: the Noon-Bean transformation and its inverse, integer scaling, brute-force
optima, an asymmetric GTSPLIB instance, determinism, parameters, and both backends."""

import itertools
import os
import stat
import sys
import time

import numpy as np
import pytest
from helpers import random_instance
from hypothesis import given, settings
from hypothesis import strategies as st

from gtspbench.errors import ConfigError
from gtspbench.instance import Instance
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.registry import get
from gtspbench.solver_api import Budget, Status
from solvers.anytime import Incumbent
from solvers.kernels import cluster_optimise
from solvers.lkh import LKHSolver
from solvers.lkh.backends import ElkaiBackend, find_executable
from solvers.lkh.lkh_text import problem_text
from solvers.lkh.parameters import apply_work_limit, preset_parameters, sized_parameters
from solvers.lkh.scaling import INT_MAX, big_m, choose_scaling
from solvers.lkh.transform import BrokenTransformedTour, NoonBean


def brute_force_optimum(inst: Instance) -> float:
    """Every cyclic cluster order (cluster 0 first, both directions), best vertices each."""
    ptr, verts = inst.cluster_csr
    return min(
        cluster_optimise(np.array((0,) + rest, dtype=np.int64), inst.costs, ptr, verts)[1]
        for rest in itertools.permutations(range(1, inst.m))
    )


def atsp_tour_of(nb: NoonBean, gtsp_tour) -> np.ndarray:
    """The structured ATSP tour (what LKH's initial tour is), checked against its definition:
    each cluster one block, entered at the tour's vertex and walked along ``succ``."""
    atsp = nb.structured(gtsp_tour)
    clusters = nb.cluster_of[atsp]
    starts = np.flatnonzero(np.r_[True, clusters[1:] != clusters[:-1]])
    assert list(atsp[starts]) == [int(v) for v in gtsp_tour]  # one block per cluster, in order
    inside = np.ones(len(atsp), dtype=bool)
    inside[starts - 1] = False  # each block's last vertex leaves its cluster
    assert np.array_equal(atsp[1:][inside[:-1]], nb.succ[atsp[:-1][inside[:-1]]])
    return atsp


def rotations_equal(a, b) -> bool:
    a, b = list(a), list(b)
    return len(a) == len(b) and any(a[i:] + a[:i] == b for i in range(len(a)))


# --- transformation --------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 12),
    m=st.integers(2, 6),
    symmetric=st.booleans(),
    integral=st.booleans(),
)
def test_structured_atsp_tour_maps_back_to_its_gtsp_tour_and_cost(seed, n, m, symmetric, integral):
    inst = random_instance(seed, n, min(m, n), symmetric, integral=integral)
    nb = NoonBean.build(inst, precision=10)
    rng = np.random.default_rng(seed)
    tour = np.array([rng.choice(inst.clusters[c]) for c in rng.permutation(inst.m)])
    atsp = atsp_tour_of(nb, tour)
    assert sorted(atsp) == list(range(inst.n))
    for shift in (0, 1, len(atsp) - 1):  # wherever LKH starts the tour
        assert rotations_equal(nb.decode(np.roll(atsp, shift)), tour)
    w = nb.scaling.weights(inst.costs)
    gtsp_int = int(w[tour, np.roll(tour, -1)].sum())
    assert nb.atsp_cost(atsp) == nb.offset + gtsp_int
    assert gtsp_int / nb.scaling.scale == pytest.approx(inst.tour_cost(tour), abs=inst.m * nb.scaling.arc_error + 1e-9)
    if integral:
        assert nb.scaling.exact and gtsp_int == inst.tour_cost(tour)


def test_a_hand_built_atsp_tour_maps_back():
    # clusters {0, 3}, {1, 4, 5}, {2}; cycles 0->3->0, 1->4->5->1, 2->2
    costs = np.arange(36, dtype=float).reshape(6, 6) % 7 + 1
    inst = Instance("hand", np.array([0, 1, 2, 0, 1, 1]), costs)
    nb = NoonBean.build(inst, precision=10)
    assert list(nb.succ) == [3, 4, 2, 0, 5, 1]
    atsp = np.array([3, 0, 4, 5, 1, 2])  # enter {0,3} at 3, {1,4,5} at 4, then 2
    assert list(nb.decode(atsp)) == [3, 4, 2]
    # leaving cluster {0,3} from 0 (= pred of 3) costs d(3, 4) + M, and so on
    big = nb.scaling.bound
    assert nb.atsp_cost(atsp) == 3 * big + costs[3, 4] + costs[4, 2] + costs[2, 3]
    with pytest.raises(BrokenTransformedTour, match="cluster 0"):
        nb.decode(np.array([0, 1, 4, 3, 5, 2]))  # enters {0,3} twice
    assert list(nb.first_entries(np.array([0, 1, 4, 3, 5, 2]))) == [0, 1, 2]


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 9), m=st.integers(2, 5))
def test_every_unstructured_atsp_tour_costs_more_than_every_structured_one(seed, n, m):
    inst = random_instance(seed, n, min(m, n), symmetric=False, integral=False)
    nb = NoonBean.build(inst, precision=10)
    bound = (inst.m + 1) * nb.scaling.bound
    rng = np.random.default_rng(seed)
    for _ in range(50):
        atsp = rng.permutation(inst.n)
        try:
            g = nb.decode(atsp)
            structured = rotations_equal(atsp_tour_of(nb, g), atsp)
        except BrokenTransformedTour:
            structured = False
        assert (nb.atsp_cost(atsp) < bound) == structured


def test_scaling_keeps_lkh_integers_in_range():
    rng = np.random.default_rng(0)
    floats = rng.random((30, 30)) * 1e3
    s = choose_scaling(floats, arcs=10, precision=10)
    w = s.weights(floats)
    assert not s.exact and 10 * w.max() < s.bound
    assert 2 * s.bound * s.precision <= INT_MAX // 2
    assert np.abs(w / s.scale - floats).max() <= s.arc_error + 1e-12
    assert s.relative_arc_error == pytest.approx(0.5 / (s.scale * floats.max()))
    exact = choose_scaling(np.rint(floats), arcs=10, precision=10)
    assert exact.exact and exact.scale == 1.0 and exact.arc_error == 0.0
    # weights stay below 2^24, where elkai's LKH stops reading integers exactly
    assert 2 * big_m(10) < 2**24 and 2 * big_m(1000) * 1000 <= INT_MAX // 2
    huge = np.rint(floats * 1e4)  # integral, but 10 arcs exceed M: scaled, not exact
    rounded = choose_scaling(huge, arcs=10, precision=10)
    assert not rounded.exact and 10 * rounded.weights(huge).max() < rounded.bound


def test_problem_text_is_a_full_matrix():
    text = problem_text(np.array([[0, 1, 2], [3, 0, 4], [5, 6, 0]]), symmetric=False)
    assert "TYPE : ATSP" in text and "DIMENSION : 3" in text
    assert "EDGE_WEIGHT_SECTION\n0 1 2\n3 0 4\n5 6 0\nEOF" in text
    wide = np.array([[0, 10, 2], [300, 0, 4], [5, 60, 0]])
    assert "EDGE_WEIGHT_SECTION\n  0  10   2\n300   0   4\n  5  60   0\nEOF" in problem_text(wide, True)
    with pytest.raises(ValueError, match="negative"):
        problem_text(-wide, True)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 30), top=st.sampled_from([1, 9, 10, 2**24]))
def test_problem_text_reads_back_as_the_matrix(seed, n, top):
    w = np.random.default_rng(seed).integers(0, top + 1, (n, n))
    rows = problem_text(w, symmetric=False).split("EDGE_WEIGHT_SECTION\n")[1].split("EOF")[0]
    assert rows.count("\n") == n
    assert [list(map(int, line.split())) for line in rows.splitlines()] == w.tolist()


# --- the solver ------------------------------------------------------------------------------


def test_registry_finds_it():
    assert isinstance(get("lkh"), LKHSolver)


@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("seed", range(4))
def test_small_instances_reach_the_brute_force_optimum(seed, symmetric):
    inst = random_instance(seed, n=14, m=6, symmetric=symmetric, integral=False)
    sol = LKHSolver().solve(inst, Budget(work_limit=50), seed)
    assert sol.status is Status.OK, sol.message
    assert sol.cost == pytest.approx(brute_force_optimum(inst), rel=1e-9)
    assert not sol.metadata["exact_costs"] and sol.metadata["relative_arc_error"] < 1e-6


@pytest.mark.parametrize("m", [1, 2])
def test_one_or_two_clusters_are_solved_exactly(m):
    inst = random_instance(3, n=5, m=m, symmetric=False, integral=False)
    sol = LKHSolver().solve(inst, Budget(work_limit=5), 0)
    assert sol.status is Status.OK
    assert sol.cost == pytest.approx(brute_force_optimum(inst))


def test_asymmetric_gtsplib_instance_solves_to_the_brute_force_optimum(gtsplib_path):
    inst = read_gtsplib(gtsplib_path / "4br17.gtsp")
    assert not inst.is_symmetric
    sol = LKHSolver().solve(inst, Budget(work_limit=50), 0)
    assert sol.status is Status.OK, sol.message
    assert sol.metadata["exact_costs"]
    assert sol.cost == brute_force_optimum(inst)


def test_larger_asymmetric_gtsplib_instance_gives_a_valid_tour(gtsplib_path):
    inst = read_gtsplib(gtsplib_path / "10ftv47.gtsp")
    sol = LKHSolver(preset="fast").solve(inst, Budget(work_limit=30), 1)
    assert sol.status is Status.OK, sol.message
    inst.validate(sol.tour)
    assert sol.cost <= sol.metadata["lkh_cost"]  # post-optimisation never worsens


def test_same_seed_gives_the_same_tour_and_other_seeds_may_differ():
    inst = random_instance(11, n=40, m=12, symmetric=False, integral=False)
    solver = LKHSolver(preset="fast")
    a = solver.solve(inst, Budget(work_limit=20), 5)
    other = solver.solve(random_instance(12, n=30, m=9, symmetric=True, integral=False), Budget(work_limit=20), 5)
    b = solver.solve(inst, Budget(work_limit=20), 5)
    assert other.status is Status.OK
    assert a.tour == b.tour and a.cost == b.cost
    assert a.metadata["lkh_params"]["SEED"] == 6


def test_a_run_with_no_tour_by_its_deadline_is_a_timeout_without_one():
    inst = random_instance(2, n=30, m=8, symmetric=True, integral=False)
    sol = LKHSolver().solve(inst, Budget(time_limit=1e-9), 0)
    assert sol.status is Status.TIMEOUT and sol.tour is None
    assert "no tour" in sol.message


def test_a_timed_run_that_has_time_enough_does_all_its_trials():
    inst = random_instance(3, n=30, m=8, symmetric=True, integral=False)
    sol = LKHSolver(preset="fast").solve(inst, Budget(time_limit=600), 0)
    assert sol.status is Status.OK
    assert not sol.metadata["stopped_at_deadline"] and sol.metadata["improvements_written"] >= 1


def test_a_timed_run_uses_lkhs_own_ascent_unless_the_user_sets_one():
    inst = random_instance(3, n=12, m=4, symmetric=True, integral=False)
    timed = LKHSolver().solve(inst, Budget(time_limit=60), 0).metadata["lkh_params"]
    untimed = LKHSolver().solve(inst, Budget(work_limit=5), 0).metadata["lkh_params"]
    assert "INITIAL_PERIOD" not in timed and "ASCENT_CANDIDATES" not in timed
    assert untimed["INITIAL_PERIOD"] == 1000 and untimed["ASCENT_CANDIDATES"] == 500
    user = LKHSolver(initial_period=77).solve(inst, Budget(time_limit=60), 0)
    assert user.metadata["lkh_params"]["INITIAL_PERIOD"] == 77


def test_timed_runs_on_large_instances_take_more_candidates_unless_the_user_sets_them():
    from solvers.lkh.parameters import PRESETS, TIMED_LARGE_CANDIDATES, TIMED_LARGE_N, timed_parameters

    preset = PRESETS["default"]
    assert timed_parameters(preset, {}, TIMED_LARGE_N - 1)["MAX_CANDIDATES"] == preset["MAX_CANDIDATES"] == 10
    assert timed_parameters(preset, {}, TIMED_LARGE_N)["MAX_CANDIDATES"] == TIMED_LARGE_CANDIDATES
    mine = {**preset, "MAX_CANDIDATES": 7}
    assert timed_parameters(mine, {"MAX_CANDIDATES": 7}, 1000)["MAX_CANDIDATES"] == 7
    assert PRESETS["default"]["MAX_CANDIDATES"] == 10  # untimed runs keep GLKH's set-up with 10


def test_the_best_complete_tour_file_is_the_answer(tmp_path):
    from solvers.lkh.deadline import best_written_tour
    from solvers.lkh.lkh_text import tour_text

    assert best_written_tour(tmp_path, 4) is None
    (tmp_path / "best.90.tour").write_text(tour_text([0, 1, 2, 3]))
    (tmp_path / "best.80.tour").write_text(tour_text([3, 2, 1, 0]))
    (tmp_path / "best.70.tour").write_text(tour_text([0, 2, 1, 3])[:40])  # cut by the kill
    assert best_written_tour(tmp_path, 4) == [3, 2, 1, 0]


def test_elkai_in_process_refuses_initial_tour_files_and_its_child_isolates_them(tmp_path):
    from solvers.lkh.backends import ElkaiProcess
    from solvers.lkh.lkh_text import tour_text

    w = np.random.default_rng(1).integers(1, 100, (12, 12))
    w = w + w.T
    np.fill_diagonal(w, 0)
    text = problem_text(w, symmetric=True)
    (tmp_path / "t.tour").write_text(tour_text(list(range(12))))
    with pytest.raises(ValueError, match="INITIAL_TOUR_FILE"):
        ElkaiBackend().run({"INITIAL_TOUR_FILE": tmp_path / "t.tour"}, text, 12, None)
    big = np.random.default_rng(2).integers(1, 1000, (300, 300))
    big_text = problem_text(big + big.T, symmetric=True)
    child = ElkaiProcess(ElkaiBackend().zygote())
    try:
        child.start()
        killed = child.pid
        # far more work than 0.3 s: killed at its deadline, and the child with it
        assert child.run({"RUNS": 10, "MAX_TRIALS": 10**6}, big_text, 300, 0.3) is None
        assert child.conn is None and child.pid is None
        assert _eventually(lambda: not _process_exists(killed))  # reaped: not even a zombie
        tour = child.run({"RUNS": 1, "MAX_TRIALS": 5, "INITIAL_TOUR_FILE": tmp_path / "t.tour"}, text, 12, None)
        assert sorted(tour) == list(range(12))
        with pytest.raises(RuntimeError, match="DIMENSION"):  # the child keeps the tour file
            child.run({"RUNS": 1, "MAX_TRIALS": 5}, big_text, 300, None)
        child.close()  # as after every solve: the next child starts clean
        tour = child.run({"RUNS": 1, "MAX_TRIALS": 5}, big_text, 300, None)
        assert sorted(tour) == list(range(300))
    finally:
        child.close()
    # the parent's LKH never saw the tour file: a 10-node problem solves cleanly
    small = problem_text(w[:10, :10], symmetric=True)
    assert sorted(ElkaiBackend().run({"RUNS": 1, "MAX_TRIALS": 5}, small, 10, None)) == list(range(10))


# --- the timed set-up ------------------------------------------------------------------------

# a loaded 2-core machine's first-tour rate (seconds per n^2, alpha without ascent)
LOADED_RATE = 1.5e-6


def test_the_set_up_fits_the_time_per_vertex():
    from solvers.lkh.timed_setup import choose_setup

    # 1,000 vertices at 1 s: only nearest neighbours; at 1 s per 20 clusters (10 s): alpha
    assert choose_setup(1000, 0.8, LOADED_RATE).name == "nearest neighbours"
    assert choose_setup(1000, 9.5, LOADED_RATE).name == "alpha without ascent"
    # LKH's ascent only where it costs little of the time
    assert choose_setup(100, 1.0, LOADED_RATE).name == "alpha without ascent"
    assert choose_setup(100, 10.0, LOADED_RATE).name == "ascent"
    assert choose_setup(12, 60, LOADED_RATE).name == "ascent"
    # nothing's first tour would come: insertion only
    assert choose_setup(1000, 0.1, LOADED_RATE) is None
    assert choose_setup(100, 0.0, LOADED_RATE) is None
    # on a machine ten times faster the ascent fits 1,000 vertices at 100 s
    assert choose_setup(1000, 100, LOADED_RATE).name == "alpha without ascent"
    assert choose_setup(1000, 100, LOADED_RATE / 10).name == "ascent"
    # the cheaper sets start from the insertion tour, and ask LKH for no ascent
    for n, seconds in ((1000, 0.8), (1000, 9.5)):
        setup = choose_setup(n, seconds, LOADED_RATE)
        assert setup.initial_tour and setup.params["SUBGRADIENT"] == "NO"


def test_a_users_candidate_set_is_kept_if_it_fits():
    from solvers.lkh.timed_setup import choose_setup

    for user in ({"SUBGRADIENT": "NO"}, {"INITIAL_PERIOD": 50}, {"CANDIDATE_SET_TYPE": "ALPHA"}):
        # priced as the ascent, whatever it is: 15 s at 1,000 vertices here
        chosen = choose_setup(1000, 30, LOADED_RATE, user)
        assert chosen is not None and chosen.params == {} and not chosen.initial_tour
        assert choose_setup(1000, 9.5, LOADED_RATE, user) is None
    assert choose_setup(1000, 9.5, LOADED_RATE, {"MAX_CANDIDATES": 5}).name != "the user's"


def test_lkh_from_the_structured_insertion_tour_keeps_the_clusters_together():
    """One trial on nearest-neighbour candidates from the expanded insertion tour: LKH's tour
    decodes (every cluster one block) and is no worse than the insertion tour."""
    from gtspbench.instances.families import generate
    from solvers.lkh.deadline import DeadlineRun
    from solvers.lkh.timed_setup import LADDER

    inst = generate("n200-m40", 3)
    best = Incumbent(Budget(time_limit=600))
    insertion = LKHSolver()._first_tour(inst, best)
    nb = NoonBean.build(inst, precision=10)
    assert rotations_equal(nb.decode(atsp_tour_of(nb, insertion)), insertion)
    cheapest = LADDER[-1]
    params = {"RUNS": 1, "MAX_TRIALS": 1, "SEED": 1, "PRECISION": 10, **cheapest.params}
    run = DeadlineRun(
        ElkaiBackend(),
        params,
        problem_text(nb.matrix, symmetric=False),
        inst.n,
        initial_tour=nb.structured(insertion).tolist(),
    )
    tour = nb.decode(np.asarray(run.solve(600)))
    assert inst.tour_cost(tour) <= inst.tour_cost(insertion)


def test_a_timed_run_records_its_set_up():
    inst = random_instance(5, n=40, m=10, symmetric=False, integral=False)
    sol = LKHSolver().solve(inst, Budget(time_limit=60), 0)
    assert sol.status is Status.OK and sol.metadata["lkh_setup"] == "ascent"
    assert "SUBGRADIENT" not in sol.metadata["lkh_params"]
    assert "lkh_setup" not in LKHSolver().solve(inst, Budget(work_limit=5), 0).metadata


def test_with_no_set_up_in_time_the_insertion_tour_is_post_optimised(monkeypatch):
    import solvers.lkh.solver as lkh_solver

    monkeypatch.setattr(lkh_solver, "choose_setup", lambda *args: None)
    inst = random_instance(6, n=60, m=15, symmetric=True, integral=False)
    insertion = LKHSolver()._first_tour(inst, Incumbent(Budget(time_limit=60)))
    sol = LKHSolver().solve(inst, Budget(time_limit=60), 0)
    assert sol.status is Status.OK and sol.metadata["kopt_calls"] >= 1
    improved = sol.metadata["kopt_improvements"] + sol.metadata["copt_improvements"] > 0
    assert sol.metadata["method"].startswith("post-optimisation only" if improved else "insertion only")
    assert sol.cost <= inst.tour_cost(insertion) and "lkh_setup" not in sol.metadata
    assert "lkh_child_cpu_s" in sol.metadata  # its LKH ran in a child (under a clock tick here)


def test_post_optimisation_starts_no_step_that_would_end_late():
    from solvers.lkh.post_optimise import COPT_SECONDS_PER_STEP, PostOptimiser, cluster_optimisation_seconds

    # from the smallest cluster's one vertex, 1*100 + 100*100 + 100*1 steps
    sizes = np.array([1, 100, 100])
    assert cluster_optimisation_seconds(np.array([0, 1, 2]), sizes) == pytest.approx(10_200 * COPT_SECONDS_PER_STEP)
    inst = random_instance(7, n=30, m=8, symmetric=False, integral=False)
    tour = np.array([inst.clusters[c][-1] for c in range(inst.m)])
    post = PostOptimiser(inst, ElkaiBackend(), 10, 10, 1, lambda: 0.0)
    assert list(post.run(tour)) == list(tour) and post.stats["kopt_calls"] == 0
    untimed = PostOptimiser(inst, ElkaiBackend(), 10, 10, 1, lambda: None)
    assert inst.tour_cost(untimed.run(tour)) < inst.tour_cost(tour)


# --- parameters ------------------------------------------------------------------------------


def test_work_limit_is_runs_times_max_trials():
    assert apply_work_limit({"RUNS": 5, "MAX_TRIALS": 2000}, 100) == {"RUNS": 5, "MAX_TRIALS": 20}
    assert apply_work_limit({"RUNS": 5, "MAX_TRIALS": 2000}, 3) == {"RUNS": 3, "MAX_TRIALS": 1}
    assert apply_work_limit({"RUNS": 1}, None) == {"RUNS": 1}


def test_trials_scale_with_the_instance_unless_given():
    default = sized_parameters(preset_parameters("default", {}), 300)
    assert default["MAX_TRIALS"] == 600 and "trials_per_vertex" not in default
    assert sized_parameters(preset_parameters("default", {}), 100)["MAX_TRIALS"] == 500
    assert sized_parameters(preset_parameters("fast", {}), 1000)["MAX_TRIALS"] == 250
    assert sized_parameters(preset_parameters("best", {"MAX_TRIALS": 7}), 100)["MAX_TRIALS"] == 7


def test_presets_and_raw_parameters():
    s = LKHSolver(preset="best", params={"max_candidates": 7}, kicks=2)
    assert s.params["MAX_CANDIDATES"] == 7 and s.params["KICKS"] == 2 and s.params["RUNS"] == 5
    inst = random_instance(4, n=12, m=4, symmetric=True, integral=False)
    sol = LKHSolver(params={"MOVE_TYPE": 3}).solve(inst, Budget(work_limit=8), 0)
    assert sol.status is Status.OK and sol.metadata["lkh_params"]["MOVE_TYPE"] == 3
    assert sol.metadata["lkh_params"]["MAX_TRIALS"] == 8


@pytest.mark.parametrize(
    "options, match",
    [
        ({"preset": "slow"}, "preset"),
        ({"params": {"SEED": 3}}, "harness"),
        ({"params": {"TIME_LIMIT": 3}}, "harness"),
        ({"params": {"NOT_A_KEY": 1}}, "unknown LKH parameter"),
        ({"colour": "red"}, "unknown option"),
        ({"backend": "gpu"}, "unknown backend"),
        ({"executable": "/bin/true"}, "backend='executable'"),
    ],
)
def test_bad_options_are_refused(options, match):
    with pytest.raises(ConfigError, match=match):
        LKHSolver(**options)


# --- backends --------------------------------------------------------------------------------


def test_elkai_backend_reports_no_tour_instead_of_the_previous_one():
    backend = ElkaiBackend()
    w = np.random.default_rng(0).integers(1, 100, (20, 20))
    np.fill_diagonal(w, 0)
    text = problem_text(w, symmetric=False)
    tour = backend.run({"RUNS": 1, "MAX_TRIALS": 5}, text, 20, None)
    assert sorted(tour) == list(range(20))
    # TOTAL_TIME_LIMIT = 0 stops LKH before its first run: elkai alone would hand back the
    # tour it recorded for the previous problem
    assert backend.run({"RUNS": 1, "TOTAL_TIME_LIMIT": 0}, text, 20, None) is None


FAKE_LKH = """\
#!{python}
# An "LKH executable" for tests: reads LKH's parameter file, solves with elkai, writes TOUR_FILE.
import sys
from elkai import _elkai
params, files = [], {{}}
for line in open(sys.argv[1]):
    key, _, value = line.partition("=")
    key, value = key.strip(), value.strip()
    if key in ("PROBLEM_FILE", "TOUR_FILE"):
        files[key] = value
    elif key:
        params.append(f"{{key}} = {{value}}")
tour = _elkai.solve_problem("PROBLEM_FILE = :stdin:\\n" + "\\n".join(params) + "\\n",
                            open(files["PROBLEM_FILE"]).read())
with open(files["TOUR_FILE"], "w") as f:
    f.write("TYPE : TOUR\\nTOUR_SECTION\\n" + "\\n".join(map(str, tour)) + "\\n-1\\nEOF\\n")
"""


@pytest.fixture
def fake_lkh(tmp_path):
    path = tmp_path / "LKH"
    path.write_text(FAKE_LKH.format(python=sys.executable))
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return str(path)


def test_executable_backend_speaks_lkh_files_and_matches_elkai(fake_lkh):
    inst = random_instance(8, n=25, m=7, symmetric=False, integral=False)
    via_files = LKHSolver(backend="executable", executable=fake_lkh).solve(inst, Budget(work_limit=20), 3)
    in_process = LKHSolver().solve(inst, Budget(work_limit=20), 3)
    assert via_files.status is Status.OK, via_files.message
    assert via_files.metadata["backend"] == "executable"
    assert via_files.tour == in_process.tour


def test_a_timed_run_through_the_executable_writes_its_improvements(fake_lkh):
    inst = random_instance(9, n=25, m=7, symmetric=True, integral=False)
    sol = LKHSolver(backend="executable", executable=fake_lkh, preset="fast").solve(inst, Budget(time_limit=600), 1)
    assert sol.status is Status.OK, sol.message
    assert not sol.metadata["stopped_at_deadline"] and sol.metadata["improvements_written"] >= 1


HANGING_LKH = """\
#!{python}
# An "LKH executable" that writes two improving tours (the second cut short) and hangs
# (the post-optimisation's calls, which ask for no OUTPUT_TOUR_FILE, it only hangs).
import sys, time
params = dict(map(str.strip, l.split("=", 1)) for l in open(sys.argv[1]) if "=" in l)
out = params.get("OUTPUT_TOUR_FILE")
n = int(open(params["PROBLEM_FILE"]).read().split("DIMENSION :")[1].split()[0])
tour = "TYPE : TOUR\\nDIMENSION : %d\\nTOUR_SECTION\\n%s\\n-1\\nEOF\\n"
if out:
    open(out.replace("$", "900"), "w").write(tour % (n, "\\n".join(map(str, range(1, n + 1)))))
    open(out.replace("$", "800"), "w").write((tour % (n, "\\n".join(map(str, range(n, 0, -1)))))[:30])
time.sleep(600)
"""


def test_a_run_killed_at_its_deadline_keeps_the_best_tour_it_wrote(tmp_path):
    path = tmp_path / "LKH"
    path.write_text(HANGING_LKH.format(python=sys.executable))
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    inst = random_instance(4, n=12, m=4, symmetric=True, integral=False)
    sol = LKHSolver(backend="executable", executable=str(path)).solve(inst, Budget(time_limit=3), 0)
    assert sol.status is Status.OK, sol.message
    assert sol.metadata["stopped_at_deadline"] and sol.metadata["improvements_written"] == 2
    inst.validate(sol.tour)


def test_a_failing_executable_is_a_failed_run(tmp_path):
    path = tmp_path / "LKH"
    path.write_text("#!/bin/sh\necho '*** Unknown keyword: X' >&2\nexit 3\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    inst = random_instance(1, n=10, m=4, symmetric=True, integral=False)
    sol = LKHSolver(backend="executable", executable=str(path)).solve(inst, Budget(work_limit=5), 0)
    assert sol.status is Status.FAILED and sol.tour is None
    assert "exited with 3" in sol.message and "Unknown keyword" in sol.message


def test_executable_backend_needs_an_executable(monkeypatch):
    monkeypatch.delenv("LKH_EXECUTABLE", raising=False)
    monkeypatch.setenv("PATH", "")
    with pytest.raises(ConfigError, match="no LKH executable"):
        LKHSolver(backend="executable")


@pytest.mark.skipif(find_executable() is None, reason="no LKH executable (set $LKH_EXECUTABLE)")
def test_a_real_lkh_executable_solves_to_the_brute_force_optimum():
    inst = random_instance(5, n=14, m=6, symmetric=False, integral=False)
    sol = LKHSolver(backend="executable").solve(inst, Budget(work_limit=50), 0)
    assert sol.status is Status.OK, sol.message
    assert sol.cost == pytest.approx(brute_force_optimum(inst), rel=1e-9)


def _process_exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _eventually(predicate, seconds: float = 10.0) -> bool:
    deadline = time.monotonic() + seconds
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_a_solve_whose_zygote_still_imports_elkai_sends_nothing():
    from solvers.lkh.backends import ElkaiProcess

    class Importing:
        def wait_ready(self, deadline):
            return False

        def fork(self):
            raise AssertionError("forked before elkai was imported")

    child = ElkaiProcess(Importing())
    assert child.run({"RUNS": 1}, "not sent", 12, 0.0) is None
    assert child.pid is None and not child.requested and not child.alive()


def test_spares_are_forked_ahead_used_once_and_die_with_their_zygote():
    from solvers.lkh.solver import PrestartedElkai

    w = np.random.default_rng(3).integers(1, 100, (12, 12))
    text = problem_text(w + w.T, symmetric=True)
    starter = PrestartedElkai(ElkaiBackend())
    starter.prestart()
    first, second = starter.spares
    assert first.alive() and second.alive() and first.pid != second.pid
    with starter.isolated() as child:
        assert child is first and starter.used_spare
        assert sorted(child.run({"RUNS": 1}, text, 12, None)) == list(range(12))
    assert first.conn is None and starter.spares == [second]  # used: killed after its solve
    starter.backend.zygote().close()
    assert _eventually(lambda: not second.alive())  # the children die with the zygote


def test_a_solve_counts_the_cpu_its_output_reports_for_processes_it_did_not_fork():
    from gtspbench.solver_api import Solver, SolverOutput

    class Reporting(Solver):
        name = "reporting"

        def _solve(self, instance, budget, seed):
            if seed:
                exc = RuntimeError("failed after its child ran")
                exc.child_cpu_s = 7.0
                raise exc
            return SolverOutput(list(range(instance.n)), child_cpu_s=5.0)

    inst = Instance("three", np.arange(3), np.ones((3, 3)) - np.eye(3))
    assert Reporting().solve(inst, Budget(), 0).cpu_s >= 5.0
    failed = Reporting().solve(inst, Budget(), 1)
    assert failed.status is Status.FAILED and failed.cpu_s >= 7.0


def test_an_elkai_childs_cpu_counts_once_over_its_calls_and_up_to_its_kill():
    from solvers.lkh.backends import ElkaiProcess, proc_cpu_seconds

    big = np.random.default_rng(2).integers(1, 1000, (300, 300))
    text = problem_text(big + big.T, symmetric=True)
    zygote = ElkaiBackend().zygote()
    child = ElkaiProcess(zygote)
    try:
        child.start()
        child.run({"RUNS": 1, "MAX_TRIALS": 20}, text, 300, None)
        first = child.cpu_s
        child.run({"RUNS": 1, "MAX_TRIALS": 20}, text, 300, None)
        total = proc_cpu_seconds(child.pid, zygote.proc.pid)  # cumulative since its fork
        assert 0 < first < child.cpu_s <= total + 0.02  # deltas: the first call is not twice
        child.close()
        assert child.cpu_s == pytest.approx(max(total, child.cpu_s), abs=0.02)
        # a call killed at its deadline never replies: its CPU is read before the kill
        before = child.cpu_s
        assert child.run({"RUNS": 10, "MAX_TRIALS": 10**6}, text, 300, 0.3) is None
        assert child.cpu_s > before
    finally:
        child.close()


def test_a_timed_solve_counts_the_cpu_of_lkhs_child():
    """The child is forked by the zygote, so neither os.times() nor RUSAGE_CHILDREN of the
    worker sees it: before it was passed on, a timed solve's cpu/wall was about 0.005.

    A spinning process beside the solve measures the share of a core that one process got
    meanwhile (others share this machine): half of it is the bound, 0.5 on an idle one."""
    import subprocess

    from gtspbench.instances.families import generate
    from solvers.lkh.backends import proc_cpu_seconds

    solver = LKHSolver()
    solver.warm_up()
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.2)  # past its start-up
        spun = proc_cpu_seconds(spinner.pid, os.getpid())
        sol = solver.solve(generate("n100-m20", 0), Budget(time_limit=1.0), 0)
        share = (proc_cpu_seconds(spinner.pid, os.getpid()) - spun) / sol.wall_s
    finally:
        spinner.kill()
        spinner.wait()
    assert sol.status.has_tour, sol.message
    assert sol.metadata["lkh_child_cpu_s"] > 0
    assert sol.cpu_s >= sol.metadata["lkh_child_cpu_s"]
    assert sol.cpu_s >= 0.5 * min(1.0, share) * sol.wall_s, (sol.cpu_s, sol.wall_s, share)
