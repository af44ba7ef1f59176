"""elkai's LKH in child processes forked from one that has imported it:
``python solvers/lkh/elkai_child.py PARENT_PID`` (run as a script, so that it imports elkai
and, of the harness, only :mod:`gtspbench.run.child_process`, to die with the process that started
it).

Why children: elkai's LKH keeps INITIAL_TOUR_FILE from one call to the next (its
ReadParameters resets every other parameter), so a process that once continued a run from a
tour could not solve anything else cleanly; and a call inside the harness's process cannot
be stopped, while a child can be killed at a wall-clock deadline.

Why forked from a "zygote": starting Python and importing elkai costs about 60 ms of CPU
(mostly the site and harness imports), once per child, and a timed solve kills its child; at
limits of 20 ms that start-up, running beside the next solves, delayed them by up to 5 ms.  A
fork of the zygote costs about a millisecond.

Protocol.  The zygote's stdin is a Unix socket to the parent: it sends ``b"R"`` once elkai is
imported, then, for each message carrying a socket (SCM_RIGHTS), forks a child that serves
that socket and answers with the child's pid (4 bytes, little-endian).  It exits when the
parent closes the socket (or dies: PR_SET_PDEATHSIG), and its children die with it.  It
reaps its children itself (SIGCHLD ignored), so the parent kills a child with SIGKILL and
never waits.  A child reads pickled ``(parameter_text, problem_text, dimension, timed)``
requests and writes pickled ``("tour", [1-based nodes] or None, cpu_s)`` or
``("error", message, cpu_s)`` replies, one per request, until its socket closes; ``cpu_s`` is
the child's own CPU time since its fork (the worker's clocks cannot see a process it did not
fork).  LKH's own messages go to stderr.
"""

from __future__ import annotations

import os
import pickle
import signal
import socket
import sys

READY = b"R"
PID_BYTES = 4


def tiny_problem(dimension: int) -> str:
    """A complete graph LKH solves in its ascent, of a size other than ``dimension``."""
    k = 3 if dimension != 3 else 4
    rows = "\n".join(" ".join("0" if i == j else "1" for j in range(k)) for i in range(k))
    return (
        f"TYPE : TSP\nDIMENSION : {k}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
        f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{rows}\nEOF\n"
    )


def solve(solve_problem, params: str, problem: str, dimension: int, timed: bool) -> list[int] | None:
    """elkai's tour (1-based), or None if LKH recorded none for this problem.

    elkai returns the tour it recorded last, which is the previous problem's when LKH records
    none; that happens only when a time limit (``timed``) stops it before its first trial,
    and solving a tiny problem first then makes it visible as a tour of the wrong length.
    (The tiny problem would read a kept INITIAL_TOUR_FILE and fail loudly.)  LKH's errors
    come as TypeError.
    """
    if timed:
        solve_problem("PROBLEM_FILE = :stdin:\n", tiny_problem(dimension))
    tour = solve_problem(params, problem)
    return tour if len(tour) == dimension else None


def own_cpu_seconds() -> float:
    """User + system CPU of this process (a forked child's counters start at zero)."""
    t = os.times()
    return t.user + t.system


def serve(solve_problem, requests, replies) -> None:
    """Answer requests until ``requests`` ends."""
    while True:
        try:
            params, problem, dimension, timed = pickle.load(requests)
        except EOFError:
            return
        try:
            reply: tuple[str, object] = ("tour", solve(solve_problem, params, problem, dimension, timed))
        except TypeError as exc:
            reply = ("error", f"LKH: {exc}")
        pickle.dump((*reply, own_cpu_seconds()), replies)
        replies.flush()


def fork_children(control: socket.socket, solve_problem, die_with_parent) -> None:
    """The zygote's loop: one child per socket received, until the parent closes ``control``."""
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the kernel reaps the killed children
    zygote = os.getpid()
    while True:
        message, fds, _, _ = socket.recv_fds(control, 1, 1)
        if not message or not fds:
            return
        pid = os.fork()
        if pid == 0:
            control.close()
            signal.signal(signal.SIGCHLD, signal.SIG_DFL)
            die_with_parent(zygote)
            with socket.socket(fileno=fds[0]) as conn, conn.makefile("rb") as requests, conn.makefile("wb") as replies:
                serve(solve_problem, requests, replies)
            os._exit(0)
        os.close(fds[0])
        control.sendall(pid.to_bytes(PID_BYTES, "little"))


def main() -> None:
    from gtspbench.run.child_process import die_with_parent

    die_with_parent(int(sys.argv[1]))
    os.dup2(2, 1)  # LKH prints to stdout: keep it on stderr
    from elkai import _elkai

    control = socket.socket(fileno=0)
    try:
        control.sendall(READY)
        fork_children(control, _elkai.solve_problem, die_with_parent)
    except (BrokenPipeError, ConnectionResetError):  # the parent is gone: so are we
        pass


if __name__ == "__main__":
    main()
