"""The command solver finds its program through an environment variable and reads GLNS's
output file; a study skips running a row whose program is absent, with a notice, and still
reports that row's stored runs.  A hostile program (tests/hostile_program.py) cannot outlive
its run, hold it open, flood the store or make the harness read a link, FIFO or huge file."""

import sys
from pathlib import Path

import pytest
from helpers import REPO_ROOT, TESTS_DIR

from gtspbench.errors import UnavailableError
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.run.config import build_config, embedded_config, load_yaml
from gtspbench.solver_api import Budget
from solvers.command import CommandSolver

DATA = TESTS_DIR / "data" / "gtsplib"

# a stand-in for GLNS: writes the clusters' first vertices in GLNS's output format
FAKE_GLNS = """#!{python}
import sys
from gtspbench.instances.gtsplib import read_gtsplib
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
    monkeypatch.setenv("PYTHONPATH", str(REPO_ROOT))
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
    with pytest.raises(UnavailableError, match=r"FAKE_GLNS|not found"):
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
    assert len(notices) == 3 and all("notice: skipping" in line and "is not set" in line for line in notices)


def test_a_study_reports_the_stored_rows_of_a_program_absent_here(monkeypatch, capsys):
    from gtspbench.publish.studies import load_study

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


# --- hostile programs (issue 31): nothing escapes the run, nothing floods the harness -----

HOSTILE = TESTS_DIR / "hostile_program.py"


def _three():
    import numpy as np

    from gtspbench.instance import Instance

    return Instance("three", np.arange(3), np.ones((3, 3)) - np.eye(3))


def _hostile(mode: str, info: Path | None = None, **options) -> CommandSolver:
    run = f"{sys.executable} {HOSTILE} {mode} {{tour}}" + (f" {info}" if info else "")
    return CommandSolver(run=run, tolerance=0.0, startup=0.0, **options)


def _running(pid: int, program: bytes = b"hostile_program") -> bool:
    """Whether ``pid`` runs ``program``, alive (not a zombie, not a reused pid)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return stat.rpartition(")")[2].split()[0] not in ("Z", "X") and program in cmdline


@pytest.fixture(scope="module")
def worker():
    from gtspbench.run.execution import Isolation, WorkerProcess

    # the hard limit is time_limit + 30 s: a run that waits on the grandchild would reach it
    with WorkerProcess(Isolation(factor=1.0, margin_s=30.0)) as process:
        yield process


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc and a subreaper")
@pytest.mark.parametrize("mode", ["escape", "escape-hang"])
def test_a_grandchild_that_left_the_group_is_killed_and_its_cpu_counted(worker, tmp_path, mode):
    from gtspbench.run.execution import Task
    from gtspbench.solver_api import Status

    info = tmp_path / "grandchild"
    solver = _hostile(mode, info)
    limit = 3.0
    out = worker.run(Task(0, CommandSolver, tuple(solver.options.items()), _three(), 0, Budget(time_limit=limit)))
    sol = out.solution
    pid, folder = info.read_text().split()
    assert sol.status is (Status.OK if mode == "escape" else Status.TIMEOUT), sol.message
    # it ends when the program does, or at its own kill time (the limit): far from the hard
    # limit of limit + 30 s where a run waiting on the grandchild's stdout would end
    assert sol.wall_s < limit + 10.0, sol.wall_s
    assert not _running(int(pid)), "the grandchild outlived the run"
    worker_pid = out.worker.rsplit(" ", 1)[1]
    assert Path(folder).name.startswith(f"gtspbench-command-{worker_pid}-")
    assert not Path(folder).exists(), "the scratch folder outlived the run"
    # the grandchild's 0.3 s of CPU was reaped here, so it is counted; the program only waits
    assert sol.cpu_s >= 0.29, sol.cpu_s


@pytest.mark.parametrize(
    "mode, why",
    [
        ("symlink", "solution.tour is a symbolic link"),
        ("fifo", "solution.tour is a FIFO"),
        ("directory", "solution.tour is a directory"),
        ("big", "solution.tour is larger than 1048768 bytes"),
    ],
)
def test_a_tour_path_that_is_not_a_small_regular_file_fails_in_one_line(mode, why):
    from gtspbench.solver_api import Status

    sol = _hostile(mode).solve(_three(), Budget(time_limit=30.0), 0)
    assert sol.status is Status.FAILED and why in sol.message, sol.message
    assert len(sol.message.splitlines()) == 1
    assert sol.wall_s < 15.0, sol.wall_s  # a FIFO is not waited on: a writer never comes


def test_a_flood_of_stderr_becomes_a_capped_message(worker):
    from gtspbench.run.execution import MESSAGE_BYTES, Task
    from gtspbench.solver_api import Status

    solver = _hostile("stderr")
    sol = worker.run(
        Task(0, CommandSolver, tuple(solver.options.items()), _three(), 0, Budget(time_limit=30.0))
    ).solution
    assert sol.status is Status.FAILED and "exited with status 1" in sol.message
    head, note = sol.message.rsplit(" ... ", 1)
    assert len(head.encode()) <= MESSAGE_BYTES and note.startswith("[truncated, ")
    # the stderr tail kept (64 KiB) was longer than the cap: the note gives its full length
    assert int(note.removeprefix("[truncated, ").removesuffix(" bytes]")) > MESSAGE_BYTES


def test_a_short_message_is_kept_whole_and_a_long_one_is_cut_on_a_character():
    from gtspbench.run.execution import capped_message

    assert capped_message("short") == "short"
    text = "é" * 3000  # 6000 bytes: the cut falls inside a character, which is dropped
    capped = capped_message(text, 4095)
    assert capped == "é" * 2047 + " ... [truncated, 6000 bytes]"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc and a subreaper")
def test_adopted_orphans_die_with_their_descendants_and_older_children_are_left_alone(tmp_path):
    import subprocess
    import time

    from gtspbench.run.orphans import adopting, children, kill_adopted

    older = subprocess.Popen(["sleep", "60"])
    try:
        with adopting():
            before = children()
            assert older.pid in before
            # leaves a session of its own behind: a shell (its pid in a) with a sleep (in b)
            subprocess.run(
                ["sh", "-c", "setsid sh -c 'sleep 60 & echo $! > b.part; mv b.part b; sleep 60' & echo $! > a"],
                cwd=tmp_path,
                check=True,
            )
            for _ in range(1000):
                if (tmp_path / "b").exists():
                    break
                time.sleep(0.01)
            left = {int((tmp_path / name).read_text()) for name in ("a", "b")}
            assert all(_running(pid, b"") for pid in left)
            killed = kill_adopted(before)
        assert left <= killed and not any(_running(pid, b"") for pid in left)
        assert older.poll() is None and older.pid not in killed
        assert children() <= before  # and nothing new is left to reap
    finally:
        older.kill()
        older.wait()
