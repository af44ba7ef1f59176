"""The MMFL paper: its result cells read from its LaTeX source, the paper's table layout, and
CLAIMS.md (each cell beside ours).

May import everything below it: the core modules, :mod:`gtspbench.instances`,
:mod:`gtspbench.identity`, :mod:`gtspbench.run` and :mod:`gtspbench.analysis`.  Imports
nothing itself.
"""
