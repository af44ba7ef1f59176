"""What machine a run ran on: every stored row says so, so mixed-machine tables can be flagged.

Each row also carries a single-thread speed score of its machine from a fixed calibration
workload (``calibration_s``: seconds of a pure-Python nearest-neighbour tour of 400 fixed
points, in CPU time, the fastest of 7 runs, so that machine load hardly counts), so times from different
machines can be expressed in one normalised unit, as the DIMACS implementation challenges
normalise by a CPU benchmark score.  ``speed_score`` is REFERENCE_CALIBRATION_S / calibration_s:
1.0 on the machine that set the reference, 2.0 on one twice as fast.
"""

from __future__ import annotations

import functools
import os
import platform
import socket
import time

CALIBRATION_POINTS = 400
CALIBRATION_RUNS = 7
# calibration_s measured on the 2-core build machine of gtspbench (the study's machine)
REFERENCE_CALIBRATION_S = 0.0060


def _nearest_neighbour_tour(points: list[tuple[float, float]]) -> float:
    """Length of the nearest-neighbour tour from point 0 (pure Python: one core, no BLAS)."""
    left = list(range(1, len(points)))
    x, y = points[0]
    total = 0.0
    while left:
        best_j, best_d = 0, float("inf")
        for j, k in enumerate(left):
            px, py = points[k]
            d = (px - x) * (px - x) + (py - y) * (py - y)
            if d < best_d:
                best_j, best_d = j, d
        k = left.pop(best_j)
        total += best_d**0.5
        x, y = points[k]
    return total


def calibration_seconds(runs: int = CALIBRATION_RUNS) -> float:
    """The fastest of ``runs`` timings of the fixed workload (seconds)."""
    state, points = 12345, []
    for _ in range(CALIBRATION_POINTS):  # a fixed linear congruential sequence
        state = (1103515245 * state + 12345) % 2**31
        a = state / 2**31
        state = (1103515245 * state + 12345) % 2**31
        points.append((a, state / 2**31))
    best = float("inf")
    for _ in range(runs):
        start = time.thread_time()  # CPU time: a run preempted by other work is not slower
        _nearest_neighbour_tour(points)
        best = min(best, time.thread_time() - start)
    return best


@functools.lru_cache(maxsize=1)
def machine_info() -> dict[str, str]:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    seconds = calibration_seconds()
    return {
        "host": socket.gethostname(),
        "cpu": cpu,
        "cores": str(os.cpu_count()),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "calibration_s": f"{seconds:.6f}",
        "speed_score": f"{REFERENCE_CALIBRATION_S / seconds:.3f}",
    }


def run_queue_wait() -> float:
    """Seconds this thread has spent runnable but waiting for a core (Linux schedstat; 0.0
    where the kernel does not report it): the part of a wall time that is machine load."""
    try:
        with open("/proc/thread-self/schedstat") as fh:
            return int(fh.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return 0.0
