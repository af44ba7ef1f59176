"""What a stored run's metadata says about how its tour came about, so that tables can mark
and figures draw hollow the runs whose tour is only a solver's construction (no search ran, or
none improved on it) and the runs that stopped on the solver's own rule before their limit.

The solvers say so in different words: lkh's ``method`` "insertion only: ...", ortools'
``routing_status`` "not started: ...", pyvrp's empty ``runs`` with ``skipped_runs``; memetic
offers its cheapest-insertion tour first, so a ``trajectory`` (:mod:`solvers.anytime`) of that
one tour with ``generations`` 0 means its local search never bettered it in time.  An alns run
is never marked: its first offered tour is already the result of its first search iteration.
The functions take the decoded metadata (:func:`gtspbench.store.decoded_mapping`).
"""

from __future__ import annotations

from typing import Any

OWN_STOP_SKIP = ("time_limit",)  # ``stopped_by`` values that are the limit, not an own rule


def construction_only(meta: dict[str, Any]) -> bool:
    """True when the run's tour is its solver's construction tour, not the result of a search."""
    if str(meta.get("method", "")).startswith("insertion only"):
        return True
    if str(meta.get("routing_status", "")).startswith("not started"):
        return True
    if meta.get("runs") == [] and int(meta.get("skipped_runs") or 0) > 0:
        return True
    trajectory = meta.get("trajectory")
    first_only = isinstance(trajectory, list) and len(trajectory) == 1
    return first_only and meta.get("generations") == 0


def own_stop(meta: dict[str, Any]) -> bool:
    """True when the solver ended before its limit by its own rule (converged, idle, trials)."""
    stopped_by = meta.get("stopped_by")
    if stopped_by is not None:
        return str(stopped_by) not in OWN_STOP_SKIP
    return meta.get("stopped_at_deadline") is False
