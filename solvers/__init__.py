"""GTSP solvers behind one interface (:class:`gtspbench.solver_api.Solver`), found by name in
:mod:`gtspbench.registry`."""
