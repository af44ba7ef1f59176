"""Issue 21, defect 2: a sweep or worker killed while LKH's child solves leaves no process and
no temp folder behind (SIGTERM, SIGINT and SIGKILL of the sweep; SIGKILL of the worker).

``GTSPBENCH_KILL_REPEATS=10`` repeats each kind ten times (the issue's measurement)."""

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from helpers import wait_for

from gtspbench.run.scratch import remove_orphaned_scratch, remove_scratch_of, scratch_dir

REPEATS = int(os.environ.get("GTSPBENCH_KILL_REPEATS", "1"))
# a time-limited LKH run that would take its whole 30 s: enough trials never to finish early
LKH = "lkh:runs=1000:max_trials=1000000"


def _marked(marker: str) -> dict[int, str]:
    """pid -> command line of the processes whose environment carries ``marker``."""
    found = {}
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and marker.encode() in (entry / "environ").read_bytes():
                found[int(entry.name)] = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            pass
    return found


def _folders(root: Path) -> list[str]:
    return sorted(p.name for p in root.iterdir() if p.name.startswith("gtspbench-"))


@pytest.fixture
def sweep_env(tmp_path, gtsplib_path):
    lib, scratch = tmp_path / "lib", tmp_path / "tmp"
    lib.mkdir()
    scratch.mkdir()
    (lib / "20kroA100.gtsp").write_bytes((gtsplib_path / "20kroA100.gtsp").read_bytes())
    return lib, scratch


def _start_and_wait_for_lkh(lib: Path, scratch: Path, store: Path, marker: str):
    env = {**os.environ, "GTSPBENCH_GTSPLIB": str(lib), "TMPDIR": str(scratch), "GTSPBENCH_KILL_MARKER": marker}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gtspbench.cli",
            "run",
            "--family",
            "gtsplib",
            "--solvers",
            LKH,
            "--time-limit",
            "30",
            "--store",
            str(store),
            "--no-progress",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    started = wait_for(lambda: any("elkai_child.py" in c for c in _marked(marker).values()) and _folders(scratch), 120)
    if not started:
        proc.kill()
        pytest.fail(f"LKH's child never started: {proc.communicate()[1][-2000:]}")
    time.sleep(0.3)  # inside the solve
    return proc


@pytest.mark.parametrize("kind", ["sweep-SIGTERM", "sweep-SIGINT", "sweep-SIGKILL", "worker-SIGKILL"])
def test_a_killed_sweep_leaves_no_process_and_no_temp_folder(kind, sweep_env, tmp_path):
    lib, scratch = sweep_env
    target, sig = kind.split("-")
    for attempt in range(REPEATS):
        marker = uuid.uuid4().hex
        proc = _start_and_wait_for_lkh(lib, scratch, tmp_path / f"s{attempt}.sqlite", marker)
        if target == "sweep":
            proc.send_signal(getattr(signal, sig))
        else:
            worker = next(pid for pid, cmd in _marked(marker).items() if "worker_main" in cmd)
            os.kill(worker, signal.SIGKILL)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            pytest.fail(f"{kind}: the sweep did not end")
        assert wait_for(lambda m=marker: not _marked(m), 10), f"{kind}: left {_marked(marker)}"
        if kind == "sweep-SIGKILL":  # nobody was left to clean: the next start does
            remove_orphaned_scratch(scratch)
        assert _folders(scratch) == [], f"{kind} (attempt {attempt}): temp folders left"
        if target == "worker":  # the sweep went on: the run is a killed row
            assert proc.returncode == 0


def test_scratch_folders_of_live_processes_are_kept(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    with scratch_dir("lkh") as mine:
        dead = tmp_path / "gtspbench-lkh-999999999-abc"
        dead.mkdir()
        other = tmp_path / "unrelated-999999999-abc"
        other.mkdir()
        assert remove_orphaned_scratch(tmp_path) == 1
        assert mine.is_dir() and other.is_dir() and not dead.exists()
    assert not mine.exists()
    again = tmp_path / f"gtspbench-lkh-{os.getpid()}-x"
    again.mkdir()
    assert remove_scratch_of(os.getpid(), tmp_path) == 1 and not again.exists()
