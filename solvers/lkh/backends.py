"""Where LKH runs: in-process through elkai (LKH-3.0.8 compiled into the package), or a user's
own LKH executable through the parameter/problem/tour files of its command line.

Both take a parameter mapping without PROBLEM_FILE (the backend adds its own) and a TSPLIB
problem text, and return the tour as 0-based nodes, or None when LKH produced no tour (its
time limit ran out before the first trial, or the call was killed at its wall-clock limit).
LKH measures TIME_LIMIT in CPU seconds of its
process, not wall-clock seconds (measured: TIME_LIMIT = 2 in a process starved of CPU took
2.5 s of CPU and 18 s of wall time).
"""

from __future__ import annotations

import importlib.util
import os
import pickle
import select
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Mapping
from contextlib import AbstractContextManager, contextmanager, nullcontext
from typing import Protocol

from gtspbench import registry
from gtspbench.errors import ConfigError
from gtspbench.run.child_process import kill_group, run_child
from gtspbench.run.scratch import scratch_dir
from solvers.lkh import elkai_child
from solvers.lkh.lkh_text import parameter_text, read_tour_section

ENV_EXECUTABLE = "LKH_EXECUTABLE"


class LKHRunner(Protocol):
    def run(
        self, params: Mapping[str, object], problem: str, dimension: int, wall_limit: float | None
    ) -> list[int] | None:
        """Solve ``problem`` (``dimension`` nodes); None if LKH found no tour in time.

        A backend that can stop a call kills it after ``wall_limit`` seconds (None: no
        limit) and returns None; the in-process one cannot, and relies on TIME_LIMIT.
        """


class LKHBackend(LKHRunner, Protocol):
    name: str

    def isolated(self) -> AbstractContextManager[LKHRunner]:
        """A backend for a run of calls that may use INITIAL_TOUR_FILE and be killed."""


def _timed(params: Mapping[str, object]) -> bool:
    return "TIME_LIMIT" in params or "TOTAL_TIME_LIMIT" in params


class ElkaiBackend:
    """LKH-3.0.8 inside this process via ``elkai._elkai.solve_problem(params, problem)``.

    elkai needs ``PROBLEM_FILE = :stdin:`` as a placeholder and returns the best tour as
    1-based nodes, starting at node 1, in the tour's direction (see
    :func:`solvers.lkh.elkai_child.solve` for how a missing tour is detected).  It holds the
    GIL while LKH runs and cannot be interrupted, so a wall-clock limit is only approximated
    by LKH's CPU-time TIME_LIMIT; and its LKH keeps INITIAL_TOUR_FILE for every later call,
    so calls that need one, or a wall-clock limit, go to :meth:`isolated`.
    """

    name = "elkai"

    def __init__(self) -> None:
        try:
            from elkai import _elkai
        except ImportError as exc:  # pragma: no cover - elkai is a dependency of the project
            raise ConfigError(f"lkh backend 'elkai' is not available: {exc}") from exc
        self._solve = _elkai.solve_problem
        self._zygote: ElkaiZygote | None = None
        self._zygote_lock = threading.Lock()

    def run(
        self, params: Mapping[str, object], problem: str, dimension: int, wall_limit: float | None
    ) -> list[int] | None:
        if "INITIAL_TOUR_FILE" in params:
            raise ValueError(
                "in-process elkai would keep INITIAL_TOUR_FILE for every later call: use ElkaiBackend.isolated()"
            )
        try:
            tour = elkai_child.solve(
                self._solve, parameter_text({"PROBLEM_FILE": ":stdin:", **params}), problem, dimension, _timed(params)
            )
        except TypeError as exc:  # elkai reports LKH's own errors (eprintf) as TypeError
            raise RuntimeError(f"LKH: {exc}") from exc
        return None if tour is None else [v - 1 for v in tour]

    @contextmanager
    def isolated(self) -> Iterator[ElkaiProcess]:
        child = ElkaiProcess(self.zygote())
        try:
            yield child
        finally:
            child.close()

    def zygote(self) -> ElkaiZygote:
        """The process that forks this backend's children (started on first use, and kept:
        it dies with this process).  Start it from a thread that lives as long as the
        process: its death signal fires when the starting *thread* ends."""
        with self._zygote_lock:
            if self._zygote is None or not self._zygote.alive():
                self._zygote = ElkaiZygote()
            return self._zygote


class ElkaiZygote:
    """A child process that imported elkai and forks the processes that run LKH
    (:mod:`solvers.lkh.elkai_child`): a fork costs about a millisecond where a fresh Python
    with elkai costs about 60 ms of CPU.

    It runs in a process group of its own and is SIGKILLed by Linux when the worker that
    started it dies (PR_SET_PDEATHSIG), and its children when it dies: a worker killed at its
    hard limit, or a sweep killed by any signal, leaves no LKH running."""

    def __init__(self) -> None:
        self.control, theirs = socket.socketpair()
        # it asks for its death signal itself: a preexec_fn would force a full fork of this
        # process (about 20 ms with torch loaded, holding the GIL) instead of vfork
        self.proc = subprocess.Popen(
            [sys.executable, elkai_child.__file__, str(os.getpid())], stdin=theirs.fileno(), start_new_session=True
        )
        theirs.close()
        self.ready = False  # it has imported elkai (its first message)
        self.lock = threading.Lock()  # one fork request at a time

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait_ready(self, deadline: float | None) -> bool:
        """Whether elkai is imported, waiting for it until ``deadline`` (time.monotonic())."""
        if not self.ready:
            if not _readable(self.control, deadline):
                return False
            if self.control.recv(1) != elkai_child.READY:
                raise RuntimeError(f"elkai's zygote process died while importing elkai (exit code {self.proc.wait()})")
            self.ready = True
        return True

    def fork(self) -> tuple[int, socket.socket]:
        """A new child: its pid and the socket it serves (waits for the import)."""
        self.wait_ready(None)
        ours, theirs = socket.socketpair()
        try:
            with self.lock:
                socket.send_fds(self.control, [b"f"], [theirs.fileno()])
                pid = self.control.recv(elkai_child.PID_BYTES, socket.MSG_WAITALL)
        except OSError as exc:
            ours.close()
            raise RuntimeError(f"elkai's zygote process is gone: {exc}") from None
        finally:
            theirs.close()
        if len(pid) != elkai_child.PID_BYTES:
            ours.close()
            raise RuntimeError(f"elkai's zygote process died (exit code {self.proc.wait()})")
        return int.from_bytes(pid, "little"), ours

    def close(self) -> None:
        """Stop it (its children die with it)."""
        self.control.close()
        kill_group(self.proc)


def _readable(sock: socket.socket | int, deadline: float | None) -> bool:
    left = None if deadline is None else max(0.0, deadline - time.monotonic())
    return bool(select.select([sock], [], [], left)[0])


def proc_cpu_seconds(pid: int, parent: int) -> float | None:
    """User + system CPU of process ``pid`` since its start, from /proc (Linux); None if it
    cannot be read or is not ``parent``'s child (gone, its pid taken by another process)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
        fields = stat[stat.rindex(b")") + 2 :].split()  # after "pid (comm) ": field 3 on
        if int(fields[1]) != parent:  # field 4: ppid
            return None
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # fields 14, 15
    except (OSError, ValueError, IndexError):
        return None


class ElkaiProcess:
    """elkai in a child process forked from ``zygote`` on the first call (or by
    :meth:`start` ahead of it): a call is killed at its wall-clock limit, and the LKH state
    dies with the child.  Killing it is a SIGKILL and nothing more: the zygote reaps it, so a
    solve at its deadline does not wait the 1-16 ms that a process takes to exit.

    ``cpu_s`` sums the CPU its children used: the worker's clocks never see them (the zygote
    forks and reaps them).  A reply carries the child's CPU since its fork, and :meth:`close`
    reads /proc just before the kill; only what a child used beyond the last reading is
    added, so a child serving several calls counts once."""

    name = "elkai"

    def __init__(self, zygote: ElkaiZygote) -> None:
        self.zygote = zygote
        self.pid: int | None = None
        self.pidfd: int | None = None  # Linux: signals reach this child even if its pid is reused
        self.conn: socket.socket | None = None
        self.requested = False  # a problem was sent: the child's LKH state is used
        self.cpu_s = 0.0  # CPU seconds of every child it forked, as far as they were read
        self._counted = 0.0  # of the current child's CPU since its fork, what cpu_s holds

    def run(
        self, params: Mapping[str, object], problem: str, dimension: int, wall_limit: float | None
    ) -> list[int] | None:
        # the limit counts from here: forking the child and sending the problem take time too
        deadline = None if wall_limit is None else time.monotonic() + wall_limit
        text = parameter_text({"PROBLEM_FILE": ":stdin:", **params})
        if self.conn is None:
            if not self.zygote.wait_ready(deadline):  # still importing elkai: nothing sent
                return None
            self.start()
        assert self.conn is not None  # start() connects it
        try:
            self.conn.sendall(pickle.dumps((text, problem, dimension, _timed(params))))
            self.requested = True
            if not _readable(self.conn, deadline):  # past its limit: kill it
                self.close()
                return None
            with self.conn.makefile("rb") as replies:
                kind, value, cpu = pickle.load(replies)
            self._count(cpu)
        except (EOFError, OSError):
            self.close()
            raise RuntimeError("elkai's child process died") from None
        except BaseException:  # interrupted (KeyboardInterrupt, SystemExit): no LKH left behind
            self.close()
            raise
        if kind == "error":
            raise RuntimeError(value)
        return None if value is None else [v - 1 for v in value]

    def start(self) -> None:
        """Fork the child now (run() does on its first call; a caller may start it ahead)."""
        self.pid, self.conn = self.zygote.fork()
        self._counted = 0.0
        try:
            self.pidfd = os.pidfd_open(self.pid)
        except (AttributeError, OSError):  # not Linux 5.3+, or it died already
            self.pidfd = None

    def alive(self) -> bool:
        """Whether the child was forked and still serves: an idle child never writes, so a
        readable socket means it closed (the child died)."""
        return self.conn is not None and not _readable(self.conn, time.monotonic())

    def _count(self, child_cpu: float | None) -> None:
        """Add what the current child used beyond what was counted (``child_cpu``: its CPU
        seconds since its fork, None if unknown)."""
        if child_cpu is not None and child_cpu > self._counted:
            self.cpu_s += child_cpu - self._counted
            self._counted = child_cpu

    def _live_cpu(self, pid: int | None, pidfd: int | None) -> float | None:
        """The child's CPU from /proc; None where its pidfd says it exited by then (its pid
        may have named another process at the reading)."""
        zygote = getattr(self.zygote, "proc", None)
        if pid is None or zygote is None:
            return None
        cpu = proc_cpu_seconds(pid, zygote.pid)
        if cpu is not None and pidfd is not None and _readable(pidfd, time.monotonic()):
            return None  # it exited: the reading may be of another process
        return cpu

    def close(self) -> None:
        """Count the child's CPU, then SIGKILL it (if forked) without waiting for its exit."""
        self.requested = False
        if self.conn is not None:
            pid, pidfd, conn = self.pid, self.pidfd, self.conn
            self.pid = self.pidfd = self.conn = None
            self._count(self._live_cpu(pid, pidfd))
            try:
                if pidfd is not None:
                    signal.pidfd_send_signal(pidfd, signal.SIGKILL)
                elif pid is not None:
                    os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            finally:
                if pidfd is not None:
                    os.close(pidfd)
                conn.close()


def find_executable(path: str | None = None) -> str | None:
    """The LKH executable: ``path``, else $LKH_EXECUTABLE, else ``LKH`` on the PATH."""
    for candidate in (path, os.environ.get(ENV_EXECUTABLE), "LKH"):
        if candidate:
            found = shutil.which(candidate)
            if found:
                return found
    return None


class ExecutableBackend:
    """A user's LKH executable (LKH-2 or LKH-3) run as ``LKH PARAMETER_FILE`` on the same
    transformed problem; GLKH's own program, which reads GTSP files, is not driven this way.

    The problem, parameter and tour files live in a scratch folder of this process
    (:mod:`gtspbench.run.scratch`).  A wall-clock limit kills the process group (LKH's own
    TIME_LIMIT is CPU time), and LKH dies with its worker; LKH writes TOUR_FILE after each run
    that improves, so a killed process leaves the best tour of its finished runs, or none.
    Every call is a process of its own, so nothing carries over from one to the next.
    """

    name = "executable"

    def __init__(self, executable: str | None = None) -> None:
        found = find_executable(executable)
        if found is None:
            raise ConfigError(
                f"lkh backend 'executable': no LKH executable found (give executable=PATH or set ${ENV_EXECUTABLE})"
            )
        self.executable = found

    def run(
        self, params: Mapping[str, object], problem: str, dimension: int, wall_limit: float | None
    ) -> list[int] | None:
        with scratch_dir("lkh") as d:
            (d / "problem.tsp").write_text(problem)
            all_params = {"PROBLEM_FILE": d / "problem.tsp", **params, "TOUR_FILE": d / "best.tour"}
            (d / "run.par").write_text(parameter_text(all_params))
            done = run_child([self.executable, str(d / "run.par")], wall_limit, cwd=d)
            proc = None if done.timed_out else done
            if proc is not None and proc.returncode != 0:
                tail = (proc.stdout + proc.stderr).strip().splitlines()[-3:]
                raise RuntimeError(f"{self.executable} exited with {proc.returncode}: " + " | ".join(tail))
            tour_file = d / "best.tour"
            if not tour_file.exists():
                return None
            try:
                return read_tour_section(tour_file.read_text(), dimension)
            except ValueError:
                if proc is None:  # killed while writing it
                    return None
                raise

    def isolated(self) -> AbstractContextManager[ExecutableBackend]:
        return nullcontext(self)


def make_backend(name: str, executable: str | None = None) -> LKHBackend:
    if name == "elkai":
        if executable is not None:
            raise ConfigError("lkh: executable= needs backend='executable'")
        if importlib.util.find_spec("elkai") is None:  # imported by the child process only
            raise registry.missing_dependency("lkh", "elkai")
        return ElkaiBackend()
    if name == "executable":
        return ExecutableBackend(executable)
    raise ConfigError(f"lkh: unknown backend {name!r}; choose 'elkai' or 'executable'")
