"""Float costs to the integers LKH works with, with a bound that keeps them exact inside LKH.

Every integer cost handed to LKH is kept at or below ``2 * M``, for two reasons:

- LKH stores ``PRECISION * c + pi_i + pi_j`` in a C ``int``; GLKH's ``M = INT_MAX // (4 *
  PRECISION)`` keeps that under ``INT_MAX / 2`` and leaves the other half for the ``pi``;
- elkai's LKH reads the weights as 32-bit floats: integers of 2^24 and more are rounded
  (measured: on an ATSP with weights 2^24 + 1 + r, LKH's own tour cost disagrees with the
  matrix's; below 2^24 it agrees), so ``2 M < 2^24``.

The second bound is the tighter one for PRECISION <= 64: ``M = 2^23 - 1``.  Integral costs
(GTSPLIB) are passed exactly when they fit; otherwise (the paper's families have float
Euclidean costs) they are multiplied by ``scale`` and rounded, so each arc is off by at most
``0.5 / scale``.  The tour returned is re-costed in float64 by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

INT_MAX = 2**31 - 1
FLOAT32_EXACT = 2**24  # integers below this survive elkai's float parsing


def big_m(precision: int) -> int:
    """M for a PRECISION: half of the largest integer cost LKH may be given."""
    return min(INT_MAX // (4 * precision), FLOAT32_EXACT // 2 - 1)


@dataclass(frozen=True)
class IntegerScaling:
    """``weights = rint(scale * costs)``, chosen so that ``arcs`` arcs sum below ``bound``;
    ``precision`` is the LKH PRECISION the bound was computed for."""

    scale: float
    bound: int
    precision: int
    exact: bool
    max_cost: float

    @property
    def arc_error(self) -> float:
        """Largest rounding error of one arc, in cost units (0 when exact)."""
        return 0.0 if self.exact else 0.5 / self.scale

    @property
    def relative_arc_error(self) -> float:
        """:attr:`arc_error` relative to the largest arc cost: the relative precision."""
        return self.arc_error / self.max_cost if self.max_cost > 0 else 0.0

    def weights(self, costs: np.ndarray) -> np.ndarray:
        """The integer costs (int64) LKH sees."""
        if self.exact:
            return costs.astype(np.int64)
        return np.rint(costs * self.scale).astype(np.int64)

    def metadata(self) -> dict[str, float | int | bool]:
        return {
            "scale": self.scale,
            "precision": self.precision,
            "exact_costs": self.exact,
            "arc_error": self.arc_error,
            "relative_arc_error": self.relative_arc_error,
        }


def choose_scaling(costs: np.ndarray, arcs: int, precision: int) -> IntegerScaling:
    """The scaling under which any ``arcs`` arcs cost less than ``big_m(precision)`` in total:
    exact for integral costs that fit, else scaled to use the whole range."""
    if precision < 1:
        raise ValueError(f"PRECISION must be a positive integer, got {precision}")
    bound = big_m(precision)
    max_cost = float(costs.max()) if costs.size else 0.0
    need = arcs * max_cost
    if max_cost == 0.0 or (need < bound and np.array_equal(costs, np.rint(costs))):
        return IntegerScaling(1.0, bound, precision, True, max_cost)
    # rounding adds at most 0.5 per arc: keep arcs * (scale * max_cost + 0.5) < bound
    scale = (bound - arcs) / need
    return IntegerScaling(scale, bound, precision, False, max_cost)
