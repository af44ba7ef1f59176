import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import REPO_ROOT

from gtspbench.errors import ConfigError
from gtspbench.instances.collections import load_collection
from gtspbench.run.runner import BudgetSpec, SolverSpec, Sweep, run_sweep
from gtspbench.store import Store

REPO = REPO_ROOT

# A sweep in a child process whose solver sleeps a little per run, so it can be killed mid-way.
SWEEP_SCRIPT = textwrap.dedent("""
    import sys, time
    from gtspbench.instances.collections import load_collection
    from gtspbench.run.runner import SolverSpec, Sweep, run_sweep
    from gtspbench.store import Store
    from gtspbench import registry
    from solvers.insertion import InsertionSolver

    @registry.register
    class SlowInsertion(InsertionSolver):
        name = "slow-insertion"
        def _solve(self, instance, budget, seed):
            time.sleep(0.02)
            return super()._solve(instance, budget, seed)

    instances = load_collection("n20-m4") + load_collection("small")
    sweep = Sweep(instances, [SolverSpec("slow-insertion")], seeds=[0, 1])
    with Store(sys.argv[1]) as store:
        run_sweep(sweep, store, progress=False)
""")


def _count(path: Path) -> int:
    with Store(path) as store:
        return len(store.runs())


def test_a_killed_sweep_resumes_with_every_run_exactly_once(tmp_path):
    store_path = tmp_path / "runs.sqlite"
    proc = subprocess.Popen([sys.executable, "-c", SWEEP_SCRIPT, str(store_path)], cwd=REPO)
    while proc.poll() is None and (not store_path.exists() or _count(store_path) < 20):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = _count(store_path)
    assert 20 <= killed_at < 120, "the sweep must have been killed mid-way"
    subprocess.run([sys.executable, "-c", SWEEP_SCRIPT, str(store_path)], cwd=REPO, check=True)
    with Store(store_path) as store:
        runs = store.runs()
    assert len(runs) == 120
    assert not runs.duplicated(["family", "instance", "solver", "seed", "budget"]).any()
    assert set(runs["status"]) == {"ok"}


def test_rerun_skips_what_is_stored(tmp_path):
    sweep = Sweep(load_collection("n20-m4", "0-4"), [SolverSpec("insertion")], budgets=[BudgetSpec(work_limit=1)])
    with Store(tmp_path / "s.sqlite") as store:
        first = run_sweep(sweep, store, progress=False)
        second = run_sweep(sweep, store, progress=False)
        assert (first.done, first.skipped) == (5, 0)
        assert (second.done, second.skipped) == (0, 5)
        runs = store.runs()
    assert list(runs["budget"].unique()) == ["w=1"]
    assert (runs["cost"] > 0).all() and runs["tour"].notna().all()


def test_time_per_cluster_resolves_per_instance():
    inst = load_collection("n50-m10", "0")[0]
    assert BudgetSpec(time_per_cluster=0.05).resolve(inst).time_limit == pytest.approx(0.55)


def test_limit_order_runs_every_solver_at_each_limit_before_the_next(tmp_path):
    from gtspbench.run.config import build_config

    cfg = build_config(
        {
            "families": ["n20-m4"],
            "instances": "0-1",
            "order": "limit",
            "solvers": [
                "insertion",
                "alns",
                {"name": "insertion", "label": "insertion-60s", "budget": {"time_limit": 60}},
            ],
            "budget": [{"time_limit": 1}, {"time_limit": 0.01}],
        }
    )
    order = [(spec.label, budget.label) for spec, _, _, budget in cfg.sweep.tasks()]
    assert (
        order
        == [("insertion", "t=0.01s")] * 2
        + [("alns", "t=0.01s")] * 2
        + [("insertion", "t=1s")] * 2
        + [("alns", "t=1s")] * 2
        + [("insertion-60s", "t=60s")] * 2
    )
    solver_major = [
        spec.label
        for spec, *_ in build_config(
            {
                "families": ["n20-m4"],
                "instances": "0",
                "solvers": ["insertion", "alns"],
                "budget": [{"time_limit": 1}, {"time_limit": 0.01}],
            }
        ).sweep.tasks()
    ]
    assert solver_major == ["insertion", "insertion", "alns", "alns"]
    side_by_side = [
        (inst.name, seed, spec.label)
        for spec, inst, seed, _ in build_config(
            {
                "families": ["n20-m4"],
                "instances": "0-1",
                "seeds": [1, 2],
                "order": "instance",
                "solvers": ["insertion", "alns"],
            }
        ).sweep.tasks()
    ]
    names = sorted({name for name, *_ in side_by_side})
    assert side_by_side == [(name, seed, label) for name in names for seed in (1, 2) for label in ("insertion", "alns")]
    with pytest.raises(ConfigError, match="order must be one of solver, limit, instance"):
        build_config({"families": ["n20-m4"], "order": "budget"})


def test_solver_specs_carry_options():
    spec = SolverSpec.parse("alns:mode=fast:num_iterations=30")
    assert spec.name == "alns" and spec.options_dict == {"mode": "fast", "num_iterations": 30}
    assert spec.label == "alns:mode=fast:num_iterations=30"
    assert spec.config_hash() != SolverSpec.parse("alns").config_hash()


def test_unknown_or_mistyped_options_fail_when_the_solver_is_built():
    with pytest.raises(ConfigError, match="unknown option 'foo'"):
        SolverSpec.parse("insertion:foo=3").build()
    with pytest.raises(ConfigError, match="alns: unknown mode 'quick'"):
        SolverSpec.parse("alns:mode=quick").build()
    with pytest.raises(ConfigError, match="control character"):
        SolverSpec("insertion", (("note", "5\nOUTPUT_TOUR_FILE = /tmp/x_$.tour"),)).build()


def test_pool_of_workers_gives_the_serial_results(tmp_path):
    sweep = Sweep(load_collection("uniform", "0-3"), [SolverSpec("insertion")])
    with Store(tmp_path / "a.sqlite") as a, Store(tmp_path / "b.sqlite") as b:
        run_sweep(sweep, a, workers=1, progress=False)
        run_sweep(sweep, b, workers=2, progress=False)
        ra = a.runs().sort_values("instance").reset_index(drop=True)
        rb = b.runs().sort_values("instance").reset_index(drop=True)
    assert list(ra["tour"]) == list(rb["tour"]) and list(ra["cost"]) == list(rb["cost"])
