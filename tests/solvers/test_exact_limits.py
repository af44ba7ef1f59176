"""exact keeps its time limit like the anytime solvers: a timed solve ends by t + max(1 ms, 5% t)
(:func:`gtspbench.analysis.time_to_quality.limit_bound`), its set-up (start tour, edge tables, model)
included, with status ``timeout`` and its best tour so far when the limit ends it; HiGHS prints
nothing to stdout.

Before every phase checked the deadline (issue 21, defect 6 and the exact follow-up) it took
0.11-0.50 s at a 0.05 s limit on 200dsj1000 and 217vm1084 and up to 1.34 s at 1 s: the start
tour's cheapest insertion, the edge tables, pricing and separation each ran to the end past
the deadline.  On a loaded machine the scheduler alone overruns a tight limit, so the time this
thread spent runnable but waiting for a core is taken off each solve's wall time, and the
median of three solves must meet the bound.
"""

import statistics

import pytest

from gtspbench.analysis.time_to_quality import limit_bound
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.run.machine import run_queue_wait
from gtspbench.solver_api import Budget, Status
from solvers.exact.solver import ExactSolver

REPEATS = 3


@pytest.fixture(scope="module")
def solver():
    built = ExactSolver()
    built.warm_up()
    return built


@pytest.fixture(scope="module")
def large(shared_gtsplib):
    return {name: read_gtsplib(shared_gtsplib / f"{name}.gtsp") for name in ("200dsj1000", "217vm1084")}


@pytest.mark.parametrize("name", ["200dsj1000", "217vm1084"])
@pytest.mark.parametrize("limit", [0.05, 1.0])
def test_exact_keeps_its_limit_on_the_largest_instances(solver, large, name, limit, capfd):
    runs, net = [], []
    for _ in range(REPEATS):
        waited = run_queue_wait()
        runs.append(solver.solve(large[name], Budget(time_limit=limit), 0))
        net.append(runs[-1].wall_s - (run_queue_wait() - waited))
    for r in runs:
        # the limit ends these solves: never a proof, and a tour unless even the
        # nearest-neighbour start (about 1 ms) did not fit, which the message says
        assert r.status is Status.TIMEOUT, (r.status, r.message)
        assert r.tour is not None or r.message == "no tour by the time limit", r.message
    assert sum(r.tour is not None for r in runs) >= 2, [r.message for r in runs]
    assert statistics.median(net) <= limit_bound(limit), net
    assert "HiGHS" not in capfd.readouterr().out


def test_a_limit_too_short_for_any_tour_says_so(solver, large):
    """A limit that has passed before the first tour: ``timeout`` without a tour, at once."""
    sol = solver.solve(large["217vm1084"], Budget(time_limit=1e-7), 0)
    assert sol.status is Status.TIMEOUT and sol.tour is None
    assert sol.message == "no tour by the time limit"
    assert sol.wall_s < 0.05
