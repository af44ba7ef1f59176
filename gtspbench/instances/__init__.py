"""Instances: GTSPLIB files (reader, writer, TSPLIB grammar, input limits), cost matrices,
the seeded families and their generators, the committed datasets and named collections.

May import the top-level core modules (:mod:`gtspbench.errors`, :mod:`gtspbench.instance`,
:mod:`gtspbench.paths`) and nothing else of gtspbench.  This file imports nothing: it is on
the solve path of every solver that reads instances (see :mod:`gtspbench.fingerprint`).
"""
