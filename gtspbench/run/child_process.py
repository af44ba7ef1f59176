"""Programs a solver starts (LKH's child, an external ``command`` solver) die with it.

Each child runs in a process group of its own and asks Linux to SIGKILL it when the worker
that started it dies (``PR_SET_PDEATHSIG``), however the worker dies; at its deadline, and on
every way out of :func:`run_child`, the whole group is killed, and so is every process that
left the group (:mod:`gtspbench.run.orphans`), so nothing a solver started outlives the run or
competes with the next timed one.  Its output is read as it comes and only its last
:data:`TAIL_BYTES` are kept: a grandchild holding the pipes open cannot make the run wait,
nor a flood of output fill the harness's memory.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import select
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from gtspbench.run.orphans import adopting, children, kill_adopted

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


def kill_group(process: subprocess.Popen[bytes]) -> None:
    """SIGKILL ``process`` and everything in its process group; reap it."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):  # a process in uninterruptible sleep
        process.wait(timeout=5)


TAIL_BYTES = 64 << 10  # of each stream: enough for an error's last lines, never a flood
_DRAIN_S = 1.0  # reading what is left in the pipes once every writer is dead
_ONE_RUN = threading.Lock()  # the orphans adopted during a run are that run's: one at a time


@dataclass
class ChildResult:
    returncode: int | None  # None: killed at the deadline
    stdout: str  # the last TAIL_BYTES of each
    stderr: str
    wall_s: float

    @property
    def timed_out(self) -> bool:
        return self.returncode is None


class _Output:
    """The program's stdout and stderr, read as they come; the last :data:`TAIL_BYTES` of each
    kept.  ``poll`` rather than ``select``: a worker's descriptors may pass FD_SETSIZE."""

    def __init__(self, process: subprocess.Popen[bytes], pidfd: int | None) -> None:
        assert process.stdout is not None and process.stderr is not None
        self.out, self.err = process.stdout.fileno(), process.stderr.fileno()
        self.tails = {self.out: bytearray(), self.err: bytearray()}
        self.done: set[int] = set()  # pipes at end of file
        self.poller = select.poll()
        for fd in (self.out, self.err) + (() if pidfd is None else (pidfd,)):
            self.poller.register(fd, select.POLLIN)

    @property
    def open(self) -> bool:
        return len(self.done) < len(self.tails)

    def read(self, wait: float | None) -> None:
        """Read what the pipes hold within ``wait`` seconds (None: until something happens)."""
        ms = None if wait is None else max(wait, 0.0) * 1000
        for fd, _ in self.poller.poll(ms):
            if fd in self.tails and fd not in self.done:
                chunk = os.read(fd, 1 << 16)
                tail = self.tails[fd]
                tail += chunk
                del tail[:-TAIL_BYTES]
                if not chunk:
                    self.poller.unregister(fd)
                    self.done.add(fd)

    def text(self, fd: int) -> str:
        return self.tails[fd].decode(errors="replace")


def _pidfd(pid: int) -> int | None:
    """A descriptor that becomes readable when ``pid`` exits (Linux 5.3), or None."""
    try:
        return os.pidfd_open(pid)
    except (AttributeError, OSError):
        return None


def _has_exited(process: subprocess.Popen[bytes]) -> bool:
    """Whether ``process`` exited, leaving it unreaped where the system allows: a zombie's
    pid cannot be reused, so killing its group afterwards cannot hit someone else's."""
    if hasattr(os, "waitid"):
        try:
            return os.waitid(os.P_PID, process.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
        except ChildProcessError:
            return True
    return process.poll() is not None


def _read_until_exit(
    process: subprocess.Popen[bytes], output: _Output, pidfd: int | None, deadline: float | None
) -> bool:
    """Read the output until ``process`` exits (True) or ``deadline`` passes (False)."""
    while not _has_exited(process):
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            return False
        step = 0.01 if pidfd is None else None  # without a pidfd, look again every 10 ms
        output.read(step if left is None else left if step is None else min(step, left))
    return True


def run_child(argv: Sequence[str], timeout: float | None, cwd: str | Path | None = None) -> ChildResult:
    """Run ``argv`` in its own process group, reading its output; when it exits, or after
    ``timeout`` seconds, kill the group and every process that left it, and reap them all."""
    with _ONE_RUN, adopting():
        before = children()
        start = time.perf_counter()
        parent = os.getpid()
        process = subprocess.Popen(
            list(argv),
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
            preexec_fn=lambda: die_with_parent(parent),
        )
        pidfd = _pidfd(process.pid)
        output = _Output(process, pidfd)
        deadline = None if timeout is None else time.monotonic() + timeout
        exited = False
        try:
            exited = _read_until_exit(process, output, pidfd, deadline)
        finally:
            kill_group(process)
            kill_adopted(before)
            if pidfd is not None:  # readable from now on: no longer a reason to wake
                output.poller.unregister(pidfd)
                os.close(pidfd)
            drained = time.monotonic() + _DRAIN_S  # every writer is dead: end of file comes
            while output.open and time.monotonic() < drained:
                output.read(drained - time.monotonic())
            for stream in (process.stdout, process.stderr):
                if stream is not None:
                    stream.close()
        return ChildResult(
            process.returncode if exited else None,
            output.text(output.out),
            output.text(output.err),
            time.perf_counter() - start,
        )
