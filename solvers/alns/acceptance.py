"""GLNS's acceptance rule: simulated annealing plus a small chance of taking any trial.

A trial starts at T0 = 0.05 cost / ln 2 (a tour 5% worse is accepted with probability 1/2) and
cools geometrically to about 0.0005 cost after ``num_iterations``; warm restarts start at
the temperature reached half-way.
"""

from __future__ import annotations

import math

import numpy as np

from solvers.kernels.jit import allocation_free

INV_LN2 = 1.0 / math.log(2.0)


@allocation_free(inline=True)
def accept(rng: np.random.Generator, trial: float, current: float, temperature: float, prob_accept: float) -> bool:
    """Take a trial no worse than the current tour; a worse one with probability
    ``prob_accept``, or else ``exp(-(trial - current) / T)``."""
    if trial <= current:
        return True
    if rng.random() < prob_accept:
        return True
    if temperature <= 0.0:
        return False
    return rng.random() < math.exp((current - trial) / temperature)


@allocation_free
def schedule(
    best: float, lowest: float, accept_percentage: float, num_iterations: float, warm: bool
) -> tuple[float, float]:
    """(initial temperature, cooling rate per iteration) of a trial starting from ``best``;
    ``lowest`` is the best cost over all trials so far."""
    if best <= 0.0:
        return 0.0, 1.0
    temperature = INV_LN2 * accept_percentage * best
    cooling = ((0.0005 * lowest) / (accept_percentage * best)) ** (1.0 / num_iterations)
    if warm:
        temperature *= cooling ** (num_iterations / 2.0)
    return temperature, cooling
