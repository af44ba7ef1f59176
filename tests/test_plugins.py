"""Solvers from outside gtspbench: a module:Class spec, an external command, an entry point."""

import sys
import textwrap
import time

import pytest
from helpers import needs

from gtspbench import registry
from gtspbench.errors import ConfigError
from gtspbench.instances.collections import load_collection
from gtspbench.instances.families import generate
from gtspbench.paths import REPO_ROOT
from gtspbench.run.runner import SolverSpec, Sweep, run_sweep
from gtspbench.solver_api import Budget, SolverKind, Status
from gtspbench.store import Store
from solvers.command import CommandSolver

FIRST_VERTEX = f"python3 {REPO_ROOT / 'examples' / 'first_vertex.py'} {{instance}} {{tour}}"


def _sweep_statuses(tmp_path, spec: str, instances: str = "0-2") -> list[str]:
    sweep = Sweep(load_collection("n20-m4", instances), [SolverSpec.parse(spec)])
    with Store(tmp_path / "s.sqlite") as store:
        run_sweep(sweep, store, progress=False)
        runs = store.runs()
    assert (runs["cost"].isna() | (runs["cost"] > 0)).all()
    return list(runs["status"])


def test_a_module_class_spec_runs_through_a_real_sweep(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO_ROOT)
    assert _sweep_statuses(tmp_path, "examples.nearest_neighbour:NearestNeighbour") == ["ok"] * 3


def test_the_example_program_runs_as_a_command_solver_through_a_real_sweep(tmp_path):
    assert _sweep_statuses(tmp_path, f"command:run={FIRST_VERTEX}") == ["ok"] * 3


def test_bad_specs_fail_when_built_with_one_reason():
    with pytest.raises(ConfigError, match="no module 'no_such_pkg'"):
        SolverSpec.parse("no_such_pkg.fast:Fast").build()
    with pytest.raises(ConfigError, match="is not a gtspbench Solver subclass"):
        SolverSpec.parse("gtspbench.errors:ConfigError").build()
    with pytest.raises(ConfigError, match="must name \\{tour\\}"):
        CommandSolver(run="true {instance}")
    with pytest.raises(ConfigError, match="unknown placeholder \\{out\\}"):
        CommandSolver(run="true {out} {tour}")


@pytest.mark.parametrize(
    "program, reason",
    [
        ("true {tour}", "wrote no tour file"),
        ("sh -c 'echo 1 x > $0' {tour}", "line 1: 'x' is not a vertex id"),
        ("sh -c 'echo 99 > $0' {tour}", "vertex 99 is not in 1..21"),
        ("sh -c 'echo oops >&2; exit 3' {tour}", "exited with status 3: oops"),
    ],
)
def test_a_bad_program_is_a_failed_run_that_says_why(program, reason):
    sol = CommandSolver(run=program).solve(generate("n20-m4", 0), Budget(time_limit=5))
    assert sol.status is Status.FAILED and reason in sol.message, sol.message


def test_a_program_past_its_limit_is_killed_with_its_children(tmp_path):
    marker = tmp_path / "child.pid"
    program = f"sh -c 'sleep 30 & echo $! > {marker}; wait' {{tour}}"
    start = time.perf_counter()
    sol = CommandSolver(run=program).solve(generate("n20-m4", 0), Budget(time_limit=0.3))
    assert sol.status is Status.TIMEOUT and sol.tour is None
    assert time.perf_counter() - start < 5
    pid = int(marker.read_text())
    deadline = time.time() + 5
    while time.time() < deadline and _alive(pid):
        time.sleep(0.05)
    assert not _alive(pid), "the program's child outlived the solve"


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_the_fingerprint_follows_the_script_it_runs(tmp_path):
    script = tmp_path / "solver.py"
    script.write_text("print(1)\n")
    before = CommandSolver(run=f"python3 {script} {{tour}}").fingerprint()
    script.write_text("print(2)\n")
    assert CommandSolver(run=f"python3 {script} {{tour}}").fingerprint() != before


def test_an_installed_entry_point_adds_a_solver_name(tmp_path, monkeypatch):
    """A package's entry point, found by importlib.metadata as pip would install it."""
    (tmp_path / "toy_gtsp.py").write_text(
        textwrap.dedent("""
        from gtspbench.solver_api import Solver, SolverOutput

        class Toy(Solver):
            name = "toy"

            def _solve(self, instance, budget, seed):
                return SolverOutput([int(c[0]) for c in instance.clusters])
    """)
    )
    dist = tmp_path / "toy_gtsp-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-gtsp\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[{registry.GROUP}]\ntoy = toy_gtsp:Toy\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    registry._entry_points.cache_clear()
    try:
        assert "toy" in registry.names()
        sol = registry.get("toy").solve(generate("n20-m4", 1), Budget())
        assert sol.status is Status.OK and sol.cost > 0
    finally:
        sys.modules.pop("toy_gtsp", None)
        monkeypatch.undo()
        registry._entry_points.cache_clear()
    assert "toy" not in registry.names()


def test_available_skips_a_solver_whose_extra_is_missing_with_a_notice(capsys, monkeypatch):
    from gtspbench.run.config import available_solvers
    from gtspbench.solver_api import Solver

    class NeedsALibrary(Solver):
        name = "needs-a-library"

        def __init__(self, **options):
            raise registry.missing_dependency(self.name, "torch")

        def _solve(self, instance, budget, seed):  # pragma: no cover - never built
            raise AssertionError

    monkeypatch.setitem(registry._registered, NeedsALibrary.name, NeedsALibrary)
    names = [spec.name for spec in available_solvers()]
    assert "needs-a-library" not in names and "insertion" in names and "command" not in names
    notice = capsys.readouterr().err
    assert "solver 'needs-a-library' is missing torch: pip install 'gtspbench[mmfl]'; left out" in notice


@needs("highspy")
def test_each_row_stores_its_solvers_kind_from_the_class_not_its_name(tmp_path):
    assert registry.kind_of("exact") is SolverKind.EXACT
    assert registry.kind_of("command") is SolverKind.EXTERNAL
    assert registry.kind_of("external") is SolverKind.EXTERNAL  # tours scored from files
    assert registry.kind_of("insertion") is SolverKind.ANYTIME
    assert registry.kind_of("no-such-solver") is None
    sweep = Sweep(load_collection("n20-m4", "0"), [SolverSpec.parse(f"command:run={FIRST_VERTEX}")])
    with Store(tmp_path / "s.sqlite") as store:
        run_sweep(sweep, store, progress=False)
        assert store.runs()["solver_kind"].tolist() == ["external"]
