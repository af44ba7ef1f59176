"""The command solver finds its program through an environment variable and reads GLNS's
output file; a study skips running a row whose program is absent, with a notice, and still
reports that row's stored runs."""
import sys
from pathlib import Path

import pytest

from gtspbench.config import build_config, embedded_config, load_yaml
from gtspbench.errors import UnavailableError
from gtspbench.gtsplib import read_gtsplib
from gtspbench.solver_api import Budget
from solvers.command import CommandSolver

DATA = Path(__file__).parent / "data" / "gtsplib"

# a stand-in for GLNS: writes the clusters' first vertices in GLNS's output format
FAKE_GLNS = """#!{python}
import sys
from gtspbench.gtsplib import read_gtsplib
inst = read_gtsplib(sys.argv[1])
out = next(a.split("=", 1)[1] for a in sys.argv if a.startswith("-output="))
tour = ", ".join(str(int(c[0]) + 1) for c in inst.clusters)
open(out, "w").write("Problem Instance : x\\nTour Cost        : 1\\nTour             : [" + tour + "]")
"""
RUN = "$FAKE_GLNS {instance} -mode=default -max_time={time_limit} -seed={seed} -output={tour}"


def test_the_program_comes_from_the_environment_and_glns_output_is_read(tmp_path, monkeypatch):
    program = tmp_path / "glns"
    program.write_text(FAKE_GLNS.format(python=sys.executable))
    program.chmod(0o755)
    monkeypatch.setenv("FAKE_GLNS", str(program))
    monkeypatch.setenv("PYTHONPATH", str(Path(__file__).resolve().parents[1]))
    inst = read_gtsplib(next(DATA.glob("*.gtsp")))
    sol = CommandSolver(run=RUN).solve(inst, Budget(time_limit=30), 1)
    assert sol.status.has_tour, sol.message
    assert sorted(inst.cluster_of[list(sol.tour)]) == list(range(inst.m))


@pytest.mark.parametrize("value", [None, "/nonexistent/glns"])
def test_an_absent_program_is_unavailable(value, monkeypatch):
    if value is None:
        monkeypatch.delenv("FAKE_GLNS", raising=False)
    else:
        monkeypatch.setenv("FAKE_GLNS", value)
    with pytest.raises(UnavailableError, match="FAKE_GLNS|not found"):
        CommandSolver(run=RUN)


def test_the_study_skips_absent_programs_with_a_notice(monkeypatch, capsys):
    for name in ("GLNS_CPP", "GLNS_JL", "GLKH_RUN"):
        monkeypatch.delenv(name, raising=False)
    data = load_yaml(embedded_config("glns-compare"))
    data.pop("gtsplib")  # one small committed instance instead: the solvers are the point
    data.update(families=["n20-m4"], instances="0")
    config = build_config(data)
    assert [s.label for s in config.sweep.solvers] == ["alns", "memetic"]
    assert [s.label for s in config.unavailable_specs] == ["glns-cpp", "glns-jl", "glkh"]
    assert "notice" not in capsys.readouterr().err  # the sweep, not the parser, says it
    notices = config.skip_notices()
    assert len(notices) == 3 and all("notice: skipping" in line and "is not set" in line
                                     for line in notices)


def test_a_study_reports_the_stored_rows_of_a_program_absent_here(monkeypatch, capsys):
    from gtspbench.studies import load_study

    monkeypatch.delenv("GLNS_CPP", raising=False)
    assert ("glns-cpp", "t=360s") in load_study("glns-compare").pairs
    assert "skipping" not in capsys.readouterr().err  # reported, not skipped


# burns 0.3 s of its own CPU (and with "child", of a child it waits for), writes a tour of
# the three-vertex instance, and with "hang" then waits to be killed
BURNER = """#!{python}
import subprocess, sys, time
if "child" in sys.argv:
    subprocess.run([sys.executable, sys.argv[0], "burn"], check=True)
else:
    start = time.process_time()
    while time.process_time() - start < 0.3:
        pass
if "burn" in sys.argv:
    sys.exit(0)
open(sys.argv[1], "w").write("1\\n2\\n3\\n")
if "hang" in sys.argv:
    time.sleep(60)
"""


@pytest.mark.parametrize("mode", ["self", "child", "hang"])
def test_the_cpu_of_the_program_and_of_the_children_it_waited_for_is_counted(tmp_path, mode):
    import numpy as np

    from gtspbench.instance import Instance
    from gtspbench.solver_api import Status

    program = tmp_path / "burner"
    program.write_text(BURNER.format(python=sys.executable))
    program.chmod(0o755)
    inst = Instance("three", np.arange(3), np.ones((3, 3)) - np.eye(3))
    # "hang" is killed at 2 s: time enough to burn 0.3 s of CPU on a loaded machine
    solver = CommandSolver(run=f"{program} {{tour}} {mode}", tolerance=0.0, startup=0.0)
    sol = solver.solve(inst, Budget(time_limit=2.0 if mode == "hang" else 30.0), 0)
    assert sol.status is (Status.TIMEOUT if mode == "hang" else Status.OK), sol.message
    # Python's start-up (twice with a child) and the harness's own work on top of the burn
    assert 0.29 <= sol.cpu_s <= 0.3 + 1.0, sol.cpu_s
