"""elkai's LKH in a child process: ``python solvers/lkh/elkai_child.py PARENT_PID`` (run as a
script, so that the child imports elkai and, of the harness, only
:mod:`gtspbench.child_process`, to die with the process that started it).

Why a child: elkai's LKH keeps INITIAL_TOUR_FILE from one call to the next (its
ReadParameters resets every other parameter), so a process that once continued a run from a
tour could not solve anything else cleanly; and a call inside the harness's process cannot
be stopped, while a child can be killed at a wall-clock deadline.

Protocol, over the pipe that was this process's stdout (LKH's own messages go to stderr):
the child first writes ``("ready", None)`` once elkai is imported (about 0.1 s); the parent
writes pickled ``(parameter_text, problem_text, dimension, timed)`` requests and reads pickled
``("tour", [1-based nodes])`` or ``("error", message)`` replies, one per request, until it
closes stdin.
"""
from __future__ import annotations

import os
import pickle
import sys


def tiny_problem(dimension: int) -> str:
    """A complete graph LKH solves in its ascent, of a size other than ``dimension``."""
    k = 3 if dimension != 3 else 4
    rows = "\n".join(" ".join("0" if i == j else "1" for j in range(k)) for i in range(k))
    return (f"TYPE : TSP\nDIMENSION : {k}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
            f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{rows}\nEOF\n")


def solve(solve_problem, params: str, problem: str, dimension: int,
          timed: bool) -> list[int] | None:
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


def serve(requests, replies) -> None:
    from elkai import _elkai

    pickle.dump(("ready", None), replies)
    replies.flush()
    while True:
        try:
            params, problem, dimension, timed = pickle.load(requests)
        except EOFError:
            return
        try:
            reply = ("tour", solve(_elkai.solve_problem, params, problem, dimension, timed))
        except TypeError as exc:
            reply = ("error", f"LKH: {exc}")
        pickle.dump(reply, replies)
        replies.flush()


def main() -> None:
    from gtspbench.child_process import die_with_parent

    die_with_parent(int(sys.argv[1]))
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # LKH prints to stdout: keep it off the reply pipe
    serve(sys.stdin.buffer, replies)


if __name__ == "__main__":
    main()
