"""The MMFL paper: its result cells read from its LaTeX source, the paper's table layout,
CLAIMS.md (each cell beside ours) and the time-to-quality sentences on the paper's MMFL.

May import everything below it: the core modules, :mod:`gtspbench.instances`,
:mod:`gtspbench.identity`, :mod:`gtspbench.run` and :mod:`gtspbench.analysis`.  Imports
nothing itself.
"""
