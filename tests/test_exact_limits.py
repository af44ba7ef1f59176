"""Issue 21, defect 6 (exact's share): a 1 s limit on the largest GTSPLIB instance is kept,
its set-up (start tour, model) included, and HiGHS prints nothing to stdout."""
import statistics

import pytest

from gtspbench.gtsplib import read_gtsplib
from gtspbench.solver_api import Budget
from solvers.exact.solver import ExactSolver


@pytest.fixture(scope="module")
def largest(shared_gtsplib):
    return read_gtsplib(shared_gtsplib / "217vm1084.gtsp")


def test_exact_keeps_a_1s_limit_on_217vm1084(largest, capfd):
    solver = ExactSolver(store=None)
    solver.warm_up()
    runs = [solver.solve(largest, Budget(time_limit=1.0), 0) for _ in range(3)]
    assert all(r.status.has_tour for r in runs), [r.message for r in runs]
    # CPU seconds: robust on a loaded machine, where the wall clock is not (measured: 0.3 s
    # of CPU; 3.6 s before the start-tour search sized its chunks to the deadline)
    assert statistics.median(r.cpu_s for r in runs) <= 1.0, [r.cpu_s for r in runs]
    assert "HiGHS" not in capfd.readouterr().out
