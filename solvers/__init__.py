"""GTSP solvers behind one interface (:class:`gtspbench.solver_api.Solver`), found by name in
:mod:`gtspbench.registry`."""

from solvers.numba_cache import configure as _configure_numba_cache

_configure_numba_cache()  # before any kernel is decorated: see solvers/numba_cache.py
