"""Programs a solver starts (LKH's child, an external ``command`` solver) die with it.

Each child runs in a process group of its own and asks Linux to SIGKILL it when the worker
that started it dies (``PR_SET_PDEATHSIG``), however the worker dies; at its deadline, and on
every way out of :func:`run_child`, the whole group is killed, so nothing a solver started
outlives the run or competes with the next timed one.
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int | None = None, oom_first: bool = False) -> None:
    """In a child (forked, or a Python program at its start): be killed when the parent goes
    (Linux; elsewhere nothing).  With ``parent_pid``, exit at once if the parent died before
    the request took effect; with ``oom_first``, be the process Linux kills when memory runs
    out (not the sweep holding the store).

    A Python child should call this itself rather than be started with ``preexec_fn``: that
    forces a full fork of the parent (about 20 ms for a worker with torch loaded, holding the
    GIL), where Popen otherwise uses vfork (under 1 ms)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
            if oom_first:
                with open("/proc/self/oom_score_adj", "w") as fh:
                    fh.write("1000")
        except (OSError, AttributeError):
            pass
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)


def kill_group(process: subprocess.Popen) -> None:
    """SIGKILL ``process`` and everything in its process group; reap it."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        process.wait(timeout=5)
    except subprocess.TimeoutExpired:  # pragma: no cover - a process in uninterruptible sleep
        pass


@dataclass
class ChildResult:
    returncode: int | None  # None: killed at the deadline
    stdout: str
    stderr: str
    wall_s: float

    @property
    def timed_out(self) -> bool:
        return self.returncode is None


def run_child(argv: Sequence[str], timeout: float | None, cwd: str | Path | None = None,
              stdin: str | None = None) -> ChildResult:
    """Run ``argv`` in its own process group; kill the group after ``timeout`` seconds."""
    start = time.perf_counter()
    parent = os.getpid()
    process = subprocess.Popen(list(argv), cwd=cwd, stdin=subprocess.PIPE if stdin else
                               subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True,
                               preexec_fn=lambda: die_with_parent(parent))
    try:
        out, err = process.communicate(stdin, timeout=timeout)
        return ChildResult(process.returncode, out, err, time.perf_counter() - start)
    except subprocess.TimeoutExpired:
        kill_group(process)
        out, err = process.communicate()
        return ChildResult(None, out or "", err or "", time.perf_counter() - start)
    finally:
        kill_group(process)  # a grandchild may still hold the group
