"""Issue 31, part 7: SIGTERM or SIGINT at any moment of a sweep -- loading, warm-up, solving,
storing -- ends it promptly, keeps its stored runs, leaves no worker process and exits 143
(SIGTERM) or 130 (SIGINT) with one line.  (A SIGTERM once hung a sweep for ever: raised
inside a lock of its thread pool; see gtspbench.run.stopping.)

Each phase is known from what the sweep leaves, not from a clock: the signal handler being
installed (/proc), the phase files of ``stop_solvers.Phased``, the rows in the store."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from helpers import TESTS_DIR, marked_processes, wait_for

TESTS = TESTS_DIR
REPO = TESTS.parent
PATIENCE_S = 120  # to reach a phase, on a loaded 2-core machine
PROMPT_S = 20  # from the signal to the exit: "a few seconds", with a loaded machine's margin


def _catches_sigterm(pid: int) -> bool:
    """The CLI installed its handler: the command has begun (it is loading)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt"))
    return bool(int(mask, 16) & (1 << (signal.SIGTERM - 1)))


def _rows(store: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


SWEEPS = {  # phase -> the sweep's arguments
    "loading": ["--config", "bench", "--solvers", "stop_solvers:Phased:slow_warm_up=1"],
    "warm-up": ["--family", "n20-m4", "--instances", "0-3", "--solvers", "stop_solvers:Phased:slow_warm_up=1"],
    "solving": ["--family", "n20-m4", "--instances", "0-3", "--solvers", "stop_solvers:Phased:slow_from=2"],
    "storing": [
        "--family",
        "n20-m4",
        "--instances",
        "0-29",
        "--seeds",
        "0,1,2,3,4,5,6,7",
        "--solvers",
        "stop_solvers:Phased",
        "--workers",
        "2",
    ],
}


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("phase", list(SWEEPS))
def test_a_signal_in_any_phase_stops_the_sweep_promptly_keeping_its_runs(phase, sig, tmp_path):
    marker, phases, store = uuid.uuid4().hex, tmp_path / "phases", tmp_path / "s.sqlite"
    phases.mkdir()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)]),
        "GTSPBENCH_STOP_DIR": str(phases),
        "GTSPBENCH_STOP_MARKER": marker,
    }
    proc = subprocess.Popen(
        [sys.executable, "-m", "gtspbench.cli", "run", *SWEEPS[phase], "--store", str(store), "--no-progress"],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        reached = {
            "loading": lambda: _catches_sigterm(proc.pid),
            "warm-up": lambda: (phases / "warm-up").exists(),
            "solving": lambda: (phases / "solve-n20-m4-002").exists(),
            "storing": lambda: _rows(store) >= 3,
        }[phase]
        assert wait_for(lambda: reached() or proc.poll() is not None, PATIENCE_S), f"{phase} never came"
        assert proc.poll() is None, f"the sweep ended before {phase}: {proc.communicate()}"
        if phase == "loading":
            assert not (phases / "warm-up").exists()
        stored = _rows(store)
        proc.send_signal(sig)
        sent = time.monotonic()
        try:
            _out, err = proc.communicate(timeout=PROMPT_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{phase}: the sweep did not stop within {PROMPT_S} s of {sig.name}")
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 128 + sig, (proc.returncode, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "stored runs are kept" in lines[0] and "Traceback" not in err, err
    assert wait_for(lambda: not marked_processes(marker), 10), f"left processes {marked_processes(marker)}"
    assert _rows(store) >= stored  # nothing stored was lost
    if phase == "solving":  # the two quick runs are stored; the one solving is not
        assert _rows(store) == 2
    if store.exists():
        conn = sqlite3.connect(store)
        assert conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)
        conn.close()
    print(f"{phase} {sig.name}: stopped {took:.2f} s after the signal")
