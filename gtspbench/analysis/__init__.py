"""From stored runs to numbers: references and gaps, which runs count, statistics, paired
comparisons, bound gaps, time-to-quality metrics, report tables and their rendering.

May import the core modules, :mod:`gtspbench.instances`, :mod:`gtspbench.identity` and
:mod:`gtspbench.run`.  Imports nothing itself.
"""
