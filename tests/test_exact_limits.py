"""Issue 21, defect 6 (exact's share): a 1 s limit on the largest GTSPLIB instance is kept,
its set-up (start tour, model) included, and HiGHS prints nothing to stdout."""
import statistics

import pytest

from gtspbench.gtsplib import read_gtsplib
from gtspbench.machine import run_queue_wait
from gtspbench.solver_api import Budget
from solvers.exact.solver import ExactSolver


@pytest.fixture(scope="module")
def largest(shared_gtsplib):
    return read_gtsplib(shared_gtsplib / "217vm1084.gtsp")


def test_exact_keeps_a_1s_limit_on_217vm1084(largest, capfd):
    solver = ExactSolver(store=None)
    solver.warm_up()
    runs, net = [], []
    for _ in range(3):
        waited = run_queue_wait()
        runs.append(solver.solve(largest, Budget(time_limit=1.0), 0))
        net.append(runs[-1].wall_s - (run_queue_wait() - waited))
    assert all(r.status.has_tour for r in runs), [r.message for r in runs]
    # on the wall clock less the time spent waiting for a core, so a loaded machine does not
    # fail it (before the start-tour search sized its chunks to the deadline: 12.9-14.9 s of
    # wall, 3.7 s of CPU).  The bound is t + 15%: its last LP can end past the deadline
    # (measured 1.00-1.08 s on an idle machine; a median of 1.103 s in a CI run beside a
    # test suite), outside the anytime solvers' t + 5% (an open defect)
    assert statistics.median(net) <= 1.15, net
    assert "HiGHS" not in capfd.readouterr().out
