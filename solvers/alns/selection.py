"""Random choices biased by rank: GLNS's power-law selection of the k-th smallest value.

All randomness comes from one NumPy ``Generator`` (PCG64, :func:`make_rng`) that the search
passes to every kernel that draws, so a run is a function of its seed and its iteration
count, whatever the Python loop around it does.  A numba kernel calls the generator directly
(about 4 ns a draw); numba's legacy ``np.random`` functions look up a thread-local state on
every draw and took about twice as long.
"""

from __future__ import annotations

import numpy as np

from solvers.kernels.jit import allocation_free


def make_rng(seed: int) -> np.random.Generator:
    """The generator of one search."""
    return np.random.Generator(np.random.PCG64(seed))


@allocation_free(inline=True)
def below(rng: np.random.Generator, n: int) -> int:
    """A uniform integer in 0..n-1, as floor(U n): for the n of a search (at most a few
    thousand) its bias is below n / 2^53, and numba's ``Generator.integers`` costs about 15
    times as much."""
    return int(rng.random() * n)


@allocation_free(inline=True)
def select_rank(rng: np.random.Generator, num: int, power: float) -> int:
    """A rank in 1..num from a geometric law of ratio 2^-|power|: power > 0 favours rank num
    (the largest), power < 0 rank 1 (the smallest); each step away halves (power 1) the odds."""
    base = 0.5 ** abs(power)
    r = (1.0 - base**num) / (1.0 - base) * rng.random()
    weight = 1.0
    for k in range(1, num + 1):
        if r < weight:
            return num - k + 1 if power >= 0 else k
        r -= weight
        weight *= base
    return num if power >= 0 else 1


@allocation_free(inline=True)
def random_index_of(rng: np.random.Generator, values: np.ndarray, n: int, target: float) -> int:
    """A uniformly random index i < n with values[i] == target (ties are broken at random)."""
    count = 0
    for i in range(n):
        if values[i] == target:
            count += 1
    pick = below(rng, count)
    for i in range(n):
        if values[i] == target:
            if pick == 0:
                return i
            pick -= 1
    return -1


@allocation_free
def kth_smallest(a: np.ndarray, n: int, k: int) -> float:
    """The k-th smallest (0-based) of ``a[:n]`` by quickselect; reorders ``a[:n]``."""
    lo, hi = 0, n - 1
    while lo < hi:
        pivot = a[(lo + hi) // 2]
        i, j = lo, hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while a[j] > pivot:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            return a[k]
    return a[k]


@allocation_free(inline=True)
def extreme(values: np.ndarray, n: int, largest: bool) -> float:
    """The largest (or smallest) of ``values[:n]``, by a loop (a slice's ``max()`` would
    be a view, and an allocation-free kernel takes none it does not need)."""
    best = values[0]
    for i in range(1, n):
        x = values[i]
        if (x > best) if largest else (x < best):
            best = x
    return best


@allocation_free
def pdf_select(rng: np.random.Generator, values: np.ndarray, n: int, power: float, scratch: np.ndarray) -> int:
    """Index into ``values[:n]`` of a value drawn by rank: power 0 uniform, |power| > 9 the
    extreme itself (max for positive, min for negative), otherwise :func:`select_rank`.
    ``scratch`` (length >= n) holds the copy that quickselect reorders."""
    if power == 0.0:
        return below(rng, n)
    if power > 9.0:
        return random_index_of(rng, values, n, extreme(values, n, True))
    if power < -9.0:
        return random_index_of(rng, values, n, extreme(values, n, False))
    k = select_rank(rng, n, power)
    if k == 1:
        return random_index_of(rng, values, n, extreme(values, n, False))
    if k == n:
        return random_index_of(rng, values, n, extreme(values, n, True))
    for i in range(n):
        scratch[i] = values[i]
    return random_index_of(rng, values, n, kth_smallest(scratch, n, k - 1))


@allocation_free(inline=True)
def roulette(rng: np.random.Generator, weights: np.ndarray, lo: int, hi: int) -> int:
    """Index in [lo, hi) drawn with probability proportional to ``weights``."""
    total = 0.0
    for i in range(lo, hi):
        total += weights[i]
    if total <= 0.0:
        return lo + below(rng, hi - lo)
    r = rng.random() * total
    for i in range(lo, hi):
        if r < weights[i]:
            return i
        r -= weights[i]
    return lo
