"""gtspbench: a benchmark harness for Generalized TSP solvers.

The Python API (:mod:`gtspbench.api`) is re-exported here and loaded on first use (PEP 562),
for two reasons: ``import gtspbench`` stays fast, and this file, which every solver's solve
path includes (it is the parent package of the core modules a solver imports), imports
nothing: :mod:`gtspbench.fingerprint` follows import statements, and the API's modules
(reports, studies, the store) must not enter the code hash of every solver.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__all__ = [
    "Reference",
    "SolveResult",
    "evaluate",
    "load_family",
    "load_instance",
    "read_gtsplib",
    "reference",
    "runs",
    "solve",
]

if TYPE_CHECKING:
    from gtspbench.api import (
        Reference,
        SolveResult,
        evaluate,
        load_family,
        load_instance,
        read_gtsplib,
        reference,
        runs,
        solve,
    )


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module("gtspbench.api"), name)
    raise AttributeError(f"module 'gtspbench' has no attribute {name!r}")
