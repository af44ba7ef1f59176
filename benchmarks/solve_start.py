"""How long a one-shot ``gtspbench solve`` takes to start solving, first and later times.

Each repeat runs ``gtspbench solve FILE --solver S --json`` as a user would and notes when
its JSON line arrives.  The solve itself started ``harness_wall_s`` before that (the worker's
solve start to its result in the parent, on the same monotonic clock), so

    start = (result arrives - command starts) - harness_wall_s

is everything before the solve: the interpreter, imports, the worker's start, numba loading
its compiled kernels.  The first repeat runs with an empty numba cache of its own
(``GTSPBENCH_NUMBA_CACHE`` in a temporary folder: compilation included); the later ones reuse
that cache, as every solve after the first does.  Time-sensitive: run it on an idle machine.

    .venv/bin/python benchmarks/solve_start.py
    .venv/bin/python benchmarks/solve_start.py --instance 89pcb442 --solver alns --repeats 5
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gtspbench.paths import gtsplib_dir


def timed_solve(command: list[str], env: dict[str, str]) -> tuple[float, float, float]:
    """(start, solve, exit) seconds of one command: before the solve, the solve itself, and
    from its result to the process's exit."""
    began = time.monotonic()
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    assert proc.stdout is not None
    line = proc.stdout.readline()
    arrived = time.monotonic()
    proc.wait()
    ended = time.monotonic()
    doc = json.loads(line)
    if doc["status"] != "ok":
        raise SystemExit(f"{' '.join(command)}: {doc['status']} {doc.get('message', '')}")
    solve = doc["metadata"]["harness_wall_s"]
    return arrived - began - solve, solve, ended - arrived


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instance", default="20kroA100", help="a GTSPLIB name")
    ap.add_argument("--solver", default="alns")
    ap.add_argument("--repeats", type=int, default=4, help="the first with an empty cache")
    args = ap.parse_args()
    gtspbench = str(Path(sys.executable).with_name("gtspbench"))
    command = [gtspbench, "solve", str(gtsplib_dir() / f"{args.instance}.gtsp"), "--solver", args.solver, "--json"]
    with tempfile.TemporaryDirectory(prefix="gtspbench-numba-") as cache:
        env = {**os.environ, "GTSPBENCH_NUMBA_CACHE": cache}
        print(f"{'repeat':>6} {'cache':>6} {'start s':>8} {'solve s':>8} {'exit s':>7}")
        for repeat in range(args.repeats):
            start, solve, exit_s = timed_solve(command, env)
            print(f"{repeat + 1:>6} {'empty' if repeat == 0 else 'warm':>6} {start:8.3f} {solve:8.3f} {exit_s:7.3f}")


if __name__ == "__main__":
    main()
