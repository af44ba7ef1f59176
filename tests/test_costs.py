"""solvers/costs.py: the compact matrix of the numba searches."""
import numpy as np

from solvers.costs import INT32_MAX, compact_costs


def test_compact_costs_are_int32_exactly_when_every_cost_is_an_integer_that_fits():
    integral = np.array([[0.0, 3.0], [7.0, 0.0]])
    assert compact_costs(integral).dtype == np.int32
    assert np.array_equal(compact_costs(integral), integral)
    assert compact_costs(integral + 0.5).dtype == np.float64
    assert compact_costs(np.array([[0.0, INT32_MAX + 1.0], [1.0, 0.0]])).dtype == np.float64
