"""Running solvers: sweep configs, the runner, worker processes and their backends, child
processes and scratch folders, stopping on signals, the machine and software a run ran on,
single solves, tours made elsewhere, the equivalence probe and a store's status.

May import the top-level core modules, :mod:`gtspbench.instances` and
:mod:`gtspbench.identity`.  Imports nothing itself.
"""
