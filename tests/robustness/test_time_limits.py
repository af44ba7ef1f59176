"""Limit-keeping of the anytime solvers at tight wall-clock limits, and their trajectories.

The bound is the issue's: a timed solve ends by t + max(1 ms, 5% of t), its first tour built
inside t.  On a loaded machine the scheduler alone overruns a tight limit (a process waits
10-30 ms for a core at a load of 8 on 2 cores), so the time this thread spent runnable but
waiting for a core (the kernel's /proc/thread-self/schedstat) is taken off each solve's wall
time, and the median of repeated solves must meet the bound.
"""

import itertools
import statistics

import pytest

from gtspbench.analysis.time_to_quality import limit_bound as bound
from gtspbench.instances.families import generate
from gtspbench.registry import get
from gtspbench.run.machine import run_queue_wait
from gtspbench.solver_api import Budget, Status

ANYTIME = ["insertion", "lkh", "alns", "memetic", "pyvrp", "ortools"]
REPEATS = 5


@pytest.fixture(scope="module")
def solvers():
    built = {}
    for name in ANYTIME:
        solver = get(name)
        solver.warm_up()
        built[name] = solver
    return built


@pytest.mark.parametrize("name", ANYTIME)
@pytest.mark.parametrize("limit", [0.005, 0.02])
def test_tight_limits_end_within_the_bound(solvers, name, limit):
    inst = generate("n100-m20", 0)
    net = []
    for _ in range(REPEATS):
        waited = run_queue_wait()
        sol = solvers[name].solve(inst, Budget(time_limit=limit), 0)
        waited = run_queue_wait() - waited
        assert sol.status in (Status.OK, Status.TIMEOUT), sol.message
        net.append(sol.wall_s - waited)
    assert statistics.median(net) <= bound(limit), (name, net)


def test_lkh_has_a_tour_at_10_ms_on_n100(solvers):
    """Any of three solves (a solve preempted for 10 ms before its first tour has none)."""
    sols = [solvers["lkh"].solve(generate("n100-m20", 1), Budget(time_limit=0.01), 0) for _ in range(3)]
    assert any(s.status is Status.OK and s.tour is not None for s in sols)


@pytest.mark.parametrize("name", ANYTIME)
def test_the_trajectory_records_every_new_best_up_to_the_answer(solvers, name):
    sol = solvers[name].solve(generate("n100-m20", 2), Budget(time_limit=0.2), 0)
    points = sol.metadata["trajectory"]
    assert points, name
    times, costs = [p[0] for p in points], [p[1] for p in points]
    assert times == sorted(times) and all(0 <= t <= 0.2 for t in times)
    assert all(b < a for a, b in itertools.pairwise(costs))
    assert costs[-1] == pytest.approx(sol.cost, rel=1e-6)


def test_a_tour_found_after_the_limit_does_not_count():
    from solvers.anytime import Incumbent

    best = Incumbent(Budget(time_limit=0.01))
    assert best.offer([0, 1], 5.0)
    assert not best.offer([1, 0], 4.0, at=best.start + 0.02)
    assert best.cost == 5.0 and best.late == 1
    assert best.output().status is Status.OK
    late = Incumbent(Budget(time_limit=0.01))
    late.offer([0, 1], 5.0, at=late.start + 0.02)
    out = late.output()
    assert out.status is Status.TIMEOUT and out.tour is None
